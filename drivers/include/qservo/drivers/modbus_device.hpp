#pragma once
// drivers::ModbusDevice: the Device port over Modbus TCP or Modbus RTU (libmodbus 3.1.6), for
// the register map `generic` or an inline map from the device file.
//
// Conventions (docs/reference/modbus-and-serial.md has the libmodbus facts behind each one):
//  - One round trip per cycle: FC23 (write the command block, read the feedback block), or
//    FC16 then FC03 when the map says the drive has no FC23. 32-bit values are packed by the
//    register codec, never by libmodbus's helpers.
//  - Everything that can be checked before contact is checked by create(): the transport and
//    map rules, blocks that fit one request, and a rate_hz at or below the wire limit (the
//    error gives the limit). Timeouts come from link_timing.hpp: the response timeout from the
//    period and the request's time on the wire, the byte timeout from the character time.
//  - libmodbus's error recovery stays NONE (its LINK mode retries forever and both modes sleep
//    a whole timeout inside the call): the driver owns recovery. After any error the input is
//    flushed before the next request, so a late reply cannot pass for the next one.
//  - A reply is accepted only when its heartbeat echo equals the heartbeat of the command just
//    sent; anything else is stale (a late reply to an earlier request) and counted, never used.
//    The caller must change the heartbeat every cycle for this check to see staleness. On RTU,
//    after a stale reply the driver keeps listening, within the request's timeout, for the
//    reply that answers it (so one late reply costs one cycle, not every cycle after it).
//  - On RTU the master keeps the 3.5-character silence itself (libmodbus does not): a request
//    never starts earlier than one gap after the previous reply ended.
//  - A lost connection (TCP reset or close, a hung-up serial port) makes exchange() return
//    kLost. While lost, exchange() tries to reconnect at most once per backoff interval on the
//    caller's clock (kInitialBackoff doubling to kMaxBackoff, reset by a success); each attempt
//    is bounded by the response timeout. configure() also reconnects, at once, and waits up to
//    kConfigureTimeout per request (it runs off the cycle).
//  - RTU: the port is opened exclusively (TIOCEXCL: a second opener gets EBUSY, unless root;
//    plus an advisory flock that also holds against root and lock-aware tools) and, when the
//    transport asks for it, put in RS-485 mode (TIOCSRS485; a port without it, such as a pty,
//    is refused at configure()).
//  - Every outcome is counted (link_stats.hpp) without locks or allocation; link_counters()
//    returns a snapshot and may be called from any thread.
//  - exchange(), activate() and the counters are noexcept and allocation-free after create().
//  - One ModbusDevice per thread: a libmodbus context is not thread-safe.
#include <chrono>
#include <memory>
#include <string>

#include "qservo/base/expected.hpp"
#include "qservo/device/device.hpp"
#include "qservo/device/device_model.hpp"
#include "qservo/device/link_stats.hpp"
#include "qservo/drivers/link_timing.hpp"
#include "qservo/protocol/transport.hpp"

namespace qservo::drivers {

namespace detail {
class ModbusLink;  // modbus_link.hpp: the wire part shared with the CiA 402 driver
}  // namespace detail

inline constexpr std::chrono::milliseconds kInitialBackoff{50};
inline constexpr std::chrono::milliseconds kMaxBackoff{2000};
/// Response timeout of configure()'s requests (contact is made off the cycle).
inline constexpr std::chrono::microseconds kConfigureTimeout{500000};
/// Tries per configure() request before the device counts as unreachable.
inline constexpr int kConfigureAttempts = 3;

/// A connection attempt: the step that failed (kOk: none) and its errno.
enum class LinkStep : std::uint8_t { kOk, kConnect, kLock, kExclusive, kRs485 };
struct LinkAttempt {
  LinkStep step = LinkStep::kOk;
  int error = 0;
};

class ModbusDevice final : public DeviceAdapter {
 public:
  /// Checks everything that needs no contact; the error (kInvalid) names the field.
  [[nodiscard]] static Expected<std::unique_ptr<ModbusDevice>> create(const DeviceModel& model,
                                                                      const TransportSpec& transport,
                                                                      const RegisterMap& registers);
  ~ModbusDevice() override;

  /// Connects (if not connected), reads map_version and axis_count, writes watchdog_ms.
  /// kUnreachable: cannot open or no answer; kMismatch: wrong map version or axis count, or the
  /// device refuses the map's registers; kInvalid: a setting the port or device refuses.
  [[nodiscard]] Expected<DeviceInfo> configure(DeviceTime t, const DeviceSettings& settings) override;
  [[nodiscard]] IoResult activate(DeviceTime t) override;
  /// Writes control = 0 (power stage off) and stops the cyclic exchange.
  [[nodiscard]] IoResult deactivate(DeviceTime t) override;
  [[nodiscard]] IoResult exchange(DeviceTime t, const DeviceCommand& command,
                                  DeviceFeedback& feedback) noexcept override;
  [[nodiscard]] std::size_t axis_count() const noexcept override { return axes_; }

  /// The timing derived from the period and the wire.
  [[nodiscard]] const LinkTiming& timing() const noexcept { return timing_; }
  /// "tcp:HOST:PORT" or "rtu:DEVICE".
  [[nodiscard]] const std::string& endpoint() const noexcept;
  /// The last outcome of a request (for messages).
  [[nodiscard]] LinkOutcome last_outcome() const noexcept { return last_outcome_; }
  /// The status word (and the rest) of the last accepted reply.
  [[nodiscard]] const DeviceFeedback& last_feedback() const noexcept { return last_; }

 private:
  ModbusDevice(const DeviceModel& model, const TransportSpec& transport, const RegisterMap& registers,
               const LinkTiming& timing);

  /// Classifies errno after a failed libmodbus call (the link closes itself on a disconnect).
  LinkOutcome classify_failure() noexcept;
  [[nodiscard]] IoResult lost(DeviceTime t) noexcept;
  /// RTU, after a stale reply: reads further replies until one answers this request (true) or
  /// the deadline passes; the registers land in the receive buffer.
  [[nodiscard]] bool await_reply(std::chrono::steady_clock::time_point deadline) noexcept;
  [[nodiscard]] Expected<std::uint16_t> read_register(std::uint16_t address, const char* name);

  TransportSpec transport_;
  RegisterMap map_;
  std::size_t axes_ = 0;
  LinkTiming timing_;
  std::unique_ptr<detail::ModbusLink> link_;  ///< the wire: connection, silence, flush, backoff
  struct Context;
  std::unique_ptr<Context> ctx_;  ///< the cycle's register images
  LinkOutcome last_outcome_ = LinkOutcome::kOk;
  DeviceFeedback last_{};
};

}  // namespace qservo::drivers
