#pragma once
// What answers a Modbus request on the simulated wire: a "register device", one or several
// Modbus units with their registers over simulated dynamics. The wire (ModbusServer: TCP with
// MBAP framing, RTU on a pty, wire timing, reply faults) is shared; each register layout is one
// implementation of this interface: GenericMapDevice (the register map `generic` or an inline
// map, one unit) and Cia402Line (CiA 402 drives, one unit per axis).
//
// Conventions:
//  - Times are DeviceTime on the server's clock (time since serve() started), or the caller's
//    simulated clock in tests: a device is steppable and never reads a clock itself.
//  - Not thread-safe: the server calls every method under its one lock.
//  - Unit 0 is the RTU broadcast: every unit executes the request and none answers. The wire
//    decides which units reach the device (serves()): RTU ignores the others silently, TCP
//    answers them with exception 0x0B.
//  - execute() and advance() are noexcept and allocation-free: they run on every request.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

#include "qservo/device/device.hpp"
#include "qservo/sim/modbus_request.hpp"

namespace qservo::sim {

/// What a device does with a request.
enum class AnswerKind : std::uint8_t {
  kReply = 0,     ///< `size` bytes of reply PDU (a normal reply or an exception) were rendered
  kNoAnswer = 1,  ///< executed (or not) without reply: a broadcast
};

struct Answer {
  AnswerKind kind = AnswerKind::kNoAnswer;
  std::size_t size = 0;                                ///< kReply: PDU bytes in the output buffer
  ModbusException exception = ModbusException::kNone;  ///< the exception rendered, for the log
};

class RegisterDevice {
 public:
  virtual ~RegisterDevice() = default;
  RegisterDevice() = default;
  RegisterDevice(const RegisterDevice&) = delete;
  RegisterDevice& operator=(const RegisterDevice&) = delete;

  /// Whether `unit` (1..247) is a unit of this device.
  [[nodiscard]] virtual bool serves(std::uint8_t unit) const noexcept = 0;
  /// The device's only unit, when it has exactly one: what a TCP request to 0xFF ("no unit",
  /// the Modbus TCP convention for a directly connected device) addresses.
  [[nodiscard]] virtual std::optional<std::uint8_t> sole_unit() const noexcept = 0;
  /// Advances to t, executes one request PDU for `unit` (served, or 0 = broadcast) and renders
  /// its reply PDU (normal or exception) into `reply` (kMaxPduBytes suffice).
  [[nodiscard]] virtual Answer execute(std::uint8_t unit, std::span<const std::uint8_t> pdu, DeviceTime t,
                                       std::span<std::uint8_t> reply) noexcept = 0;
  /// Advances the dynamics (and the timed faults of its plan) to t.
  virtual void advance(DeviceTime t) noexcept = 0;
  /// Logs what changed since the last call (state changes, faults); the dynamics thread calls
  /// it every millisecond.
  virtual void report() = 0;
  /// The last heartbeat the device received, where its map has one (generic): the server's
  /// log names a corrupted reply by it, so a test can match the master's view to the wire's.
  [[nodiscard]] virtual std::optional<std::uint16_t> heartbeat() const noexcept { return std::nullopt; }
  /// The axes' feedback in device angles, for tests and logs.
  [[nodiscard]] virtual DeviceFeedback feedback() const noexcept = 0;
};

}  // namespace qservo::sim
