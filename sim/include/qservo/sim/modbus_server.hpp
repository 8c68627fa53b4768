#pragma once
// The simulated device on a real wire: Modbus TCP, or Modbus RTU on a pseudo-terminal, in
// front of a RegisterDevice (register_device.hpp) that answers the requests: the register map
// `generic` over one Drive (GenericMapDevice), or a line of CiA 402 drives, one unit per axis
// (Cia402Line). The dynamics run in real time on their own thread.
//
// Conventions:
//  - The wire is shared by every register device: framing, unit routing, wire timing and the
//    reply faults live here; what a request does lives in the device.
//  - One lock guards the device: the dynamics thread advances it every millisecond; the I/O
//    thread executes requests and renders replies.
//  - TCP: binds HOST (127.0.0.1 by default; port 0 picks a free port), one client at a time;
//    a new connection replaces the old one, so a client that lost its connection can always
//    come back. Requests are routed by the MBAP unit id; a unit the device does not serve gets
//    exception 0x0B (gateway target failed); 0xFF ("no unit" on TCP) addresses a device with
//    one unit. Requests are framed by their MBAP header (frame_tcp in modbus_request.hpp);
//    malformed framing (protocol id not 0, a length field out of 2..254 or disagreeing with the
//    PDU, a request incomplete 500 ms after its first byte) closes the connection unanswered,
//    since no later byte can be trusted to start a request. Pipelined requests are answered in
//    order.
//  - Exception replies are the request's function code | 0x80 and the exception code, also
//    for request codes 0x80..0xFF (reserved for replies: exception 1).
//  - RTU: creates a pty in raw mode and symlinks LINK to its slave side (replacing a stale
//    symlink, refusing to replace anything else); the link is removed on destruction. Frames
//    are cut by frame_rtu (function code and CRC, several units on one line); frames for units
//    not on the line are ignored silently; broadcasts (unit 0) are executed without reply; a
//    bad or torn frame is discarded with everything up to the next 3.5-character silence. Wire
//    timing (wire_timing.hpp) is emulated unless turned off.
//  - Fault injection times count from the start of serve().
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "qservo/base/expected.hpp"
#include "qservo/device/device.hpp"
#include "qservo/device/device_model.hpp"
#include "qservo/protocol/cia402.hpp"
#include "qservo/protocol/register_codec.hpp"
#include "qservo/sim/fault_plan.hpp"
#include "qservo/sim/register_device.hpp"
#include "qservo/sim/sim_params.hpp"

namespace qservo::sim {

/// The two wires the simulated device can be reached over.
enum class Wire : std::uint8_t {
  kTcp = 0,  ///< Modbus TCP on HOST:PORT
  kPty = 1,  ///< Modbus RTU on a pseudo-terminal reached through a symlink
};

struct ServerOptions {
  Wire wire = Wire::kTcp;
  std::string host = "127.0.0.1";         ///< TCP: IPv4 address to bind
  std::uint16_t port = 1502;              ///< TCP: port; 0 picks a free one
  std::string link;                       ///< RTU: path of the symlink to create
  std::uint8_t unit_id = 1;               ///< 1..247 (generic map; a CiA 402 line has its units in the profile)
  RegisterMap registers{};                ///< the map to serve (`generic` by default)
  std::optional<cia402::Profile> cia402;  ///< set: serve a line of CiA 402 drives instead of `registers`
  codec::CharFormat format{};             ///< RTU: baud and character format for wire timing
  bool wire_timing = true;                ///< RTU: emulate the time frames take on the line
  FaultPlan faults{};
};

class ModbusServer {
 public:
  /// Opens the endpoint (binds the port, creates the pty and the link). Errors say what failed.
  /// The device is a GenericMapDevice, or a Cia402Line when options.cia402 is set.
  [[nodiscard]] static Expected<std::unique_ptr<ModbusServer>> create(const DeviceModel& model, const SimParams& params,
                                                                      const ServerOptions& options);
  /// Serves a device made elsewhere (options' unit_id, registers and cia402 are not used; its
  /// reply faults are; its timed faults are the device's own).
  [[nodiscard]] static Expected<std::unique_ptr<ModbusServer>> create(std::unique_ptr<RegisterDevice> device,
                                                                      const ServerOptions& options);
  ~ModbusServer();
  ModbusServer(const ModbusServer&) = delete;
  ModbusServer& operator=(const ModbusServer&) = delete;

  /// "tcp:HOST:PORT" (the bound port) or "pty:LINK".
  [[nodiscard]] std::string endpoint() const;
  /// The pty's slave device (/dev/pts/N); empty on TCP.
  [[nodiscard]] std::string pty_name() const;
  [[nodiscard]] std::uint16_t port() const;

  /// Serves until `stop` becomes true (checked at least every 50 ms).
  void serve(const std::atomic<bool>& stop);

  /// The drives' current feedback (thread-safe), for tests and logs.
  [[nodiscard]] DeviceFeedback feedback() const;

  struct Impl;

 private:
  explicit ModbusServer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace qservo::sim
