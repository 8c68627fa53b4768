#pragma once
// The host's end of a byte wire, for the drivers whose protocols frame their own bytes
// (SimpleBGC, MAVLink, Pelco-D): a serial device in raw 8N1, or a UDP socket connected to the
// device's address. Modbus has its own (libmodbus, modbus_link.hpp).
//
// Conventions:
//  - Serial: opened non-blocking and exclusive (TIOCEXCL, so a second host on the same port
//    is refused rather than interleaving frames), raw, 8N1, no flow control, at a standard
//    rate; optionally the kernel's RS-485 mode (TIOCSRS485) for adapters that need it.
//  - UDP: a socket connected to HOST:PORT, so only datagrams from the device are received;
//    one datagram per receive(), with the kernel's receive time (SO_TIMESTAMPNS) as arrived().
//  - send(), receive() and discard_input() are noexcept and allocation-free: they run in the
//    cyclic exchange. Deadlines are CLOCK_MONOTONIC (steady_clock).
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "qservo/base/expected.hpp"
#include "qservo/protocol/transport.hpp"

namespace qservo::drivers::detail {

class ByteLink {
 public:
  using Clock = std::chrono::steady_clock;

  /// Opens the transport's serial device (`device` at `baud`, `rs485`) or, for a UDP
  /// transport (`udp`), a socket connected to host:port. Errors (kUnreachable) name the
  /// device or address and say what failed ("/dev/ttyUSB0: busy (another program has it
  /// open)").
  [[nodiscard]] static Expected<std::unique_ptr<ByteLink>> open(const TransportSpec& transport);
  virtual ~ByteLink() = default;
  ByteLink(const ByteLink&) = delete;
  ByteLink& operator=(const ByteLink&) = delete;

  /// Writes every byte (waiting for the kernel to take them, not for the line to drain);
  /// false when the link broke.
  [[nodiscard]] virtual bool send(std::span<const std::uint8_t> bytes) noexcept = 0;
  /// Waits until bytes arrive or the deadline passes and returns how many were read into
  /// `into` (0: the deadline passed), or -1 when the link broke (a hung-up pty, a closed
  /// device). UDP: one datagram.
  [[nodiscard]] virtual std::ptrdiff_t receive(std::span<std::uint8_t> into, Clock::time_point deadline) noexcept = 0;
  /// Drops whatever has arrived and not been read.
  virtual void discard_input() noexcept = 0;
  /// "/dev/ttyUSB0 115200 8N1" or "udp 127.0.0.1:14560", for messages.
  [[nodiscard]] virtual const std::string& name() const noexcept = 0;
  /// The time one byte takes on the line [s] (10 bits at the baud); 0 on UDP.
  [[nodiscard]] virtual double byte_time_s() const noexcept = 0;
  /// When the bytes of the last receive() had arrived: on UDP the kernel's receive time of the
  /// datagram; on a serial line the time they were read (they may have waited in the kernel's
  /// buffer before, so the true arrival is no later). Clock::time_point{} when unknown.
  [[nodiscard]] virtual Clock::time_point arrived() const noexcept { return Clock::time_point{}; }

 protected:
  ByteLink() = default;
};

}  // namespace qservo::drivers::detail
