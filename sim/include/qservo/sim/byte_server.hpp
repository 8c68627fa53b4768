#pragma once
// The simulated gimbal or head on a real wire: a pseudo-terminal (SimpleBGC, Pelco-D, MAVLink
// over serial) or a UDP socket (MAVLink), in front of a ByteDevice (byte_device.hpp) that
// speaks the protocol. The dynamics run in real time on their own thread, as ModbusServer's do.
//
// Conventions:
//  - The wire is shared by every byte protocol: the endpoint, the wire timing and the reply
//    faults live here; what a frame means lives in the device. One backend per wire (pty, UDP),
//    chosen once at create(): no branch per wire in the exchange.
//  - One lock guards the device: the dynamics thread advances it every millisecond (sending
//    what it emits), the I/O thread hands it the bytes that arrive (sending its replies).
//  - Pty: created raw, LINK symlinked to its slave side (a stale symlink replaced, anything else
//    refused), removed on destruction. Wire timing (on unless turned off): a reply leaves no
//    earlier than its bytes take on the line at the option's baud (10 bits a byte, 8N1) after
//    the request's last byte, and frames queue behind each other as on one line.
//  - UDP: bound to HOST:PORT (127.0.0.1 by default; port 0 picks a free one). Replies and
//    unsolicited frames go to the address the last datagram came from; before any datagram
//    arrives the device's unsolicited frames are not sent (no peer known).
//  - Reply faults act on whole frames (ByteReplies): dropped (withheld), delayed, corrupted
//    (the last byte, a checksum in every protocol served here, flipped); "stop answering"
//    silences the device from then on (nothing is executed or sent); "close" hangs the pty up
//    once (the host sees the link drop) or, on UDP, discards one second of traffic.
//  - Fault injection times count from the start of serve().
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "qservo/base/expected.hpp"
#include "qservo/device/device.hpp"
#include "qservo/sim/byte_device.hpp"
#include "qservo/sim/fault_plan.hpp"

namespace qservo::sim {

/// The two wires a byte protocol is served over.
enum class ByteWire : std::uint8_t {
  kPty = 0,  ///< a pseudo-terminal reached through a symlink
  kUdp = 1,  ///< a UDP socket on HOST:PORT
};

struct ByteServerOptions {
  ByteWire wire = ByteWire::kPty;
  std::string link;                ///< pty: path of the symlink to create
  std::string host = "127.0.0.1";  ///< UDP: IPv4 address to bind
  std::uint16_t port = 0;          ///< UDP: port; 0 picks a free one
  std::uint32_t baud = 115200;     ///< pty: the line's rate for wire timing (8N1)
  bool wire_timing = true;         ///< pty: emulate the time frames take on the line
  FaultPlan faults{};              ///< reply faults (the device has the timed ones)
};

class ByteServer {
 public:
  /// Opens the endpoint (creates the pty and the link, or binds the socket). Errors say what
  /// failed.
  [[nodiscard]] static Expected<std::unique_ptr<ByteServer>> create(std::unique_ptr<ByteDevice> device,
                                                                    const ByteServerOptions& options);
  ~ByteServer();
  ByteServer(const ByteServer&) = delete;
  ByteServer& operator=(const ByteServer&) = delete;

  /// "pty:LINK" or "udp:HOST:PORT" (the bound port).
  [[nodiscard]] std::string endpoint() const;
  /// The pty's slave device (/dev/pts/N); empty on UDP.
  [[nodiscard]] std::string pty_name() const;
  /// The bound UDP port; 0 on a pty.
  [[nodiscard]] std::uint16_t port() const;

  /// Serves until `stop` becomes true (checked at least every 50 ms).
  void serve(const std::atomic<bool>& stop);

  /// The device's current feedback (thread-safe), for tests and logs.
  [[nodiscard]] DeviceFeedback feedback() const;

  struct Impl;

 private:
  explicit ByteServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace qservo::sim
