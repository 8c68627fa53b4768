#pragma once
// The wire part the Modbus drivers share (the `generic` map's ModbusDevice and the CiA 402
// line): making a libmodbus context per transport, connecting with exclusive access on a serial
// port, wording a failed connection for the operator, and ModbusLink, the one transaction
// helper: a request to one unit with the line's silence kept, every outcome classified and
// counted, and the input flushed after any error so a late reply never passes for the next.
// Internal to drivers/ (docs/reference/modbus-and-serial.md has the libmodbus facts behind each rule).
#include <modbus.h>

#include <chrono>
#include <cstdint>
#include <string>

#include "qservo/base/expected.hpp"
#include "qservo/device/device.hpp"
#include "qservo/device/link_stats.hpp"
#include "qservo/drivers/modbus_device.hpp"  // LinkStep, LinkAttempt, the backoff
#include "qservo/protocol/transport.hpp"

namespace qservo::drivers {

namespace detail {

[[nodiscard]] std::string errno_text(int e);
void set_timeout(modbus_t* ctx, std::chrono::microseconds response, std::chrono::microseconds byte) noexcept;
/// libmodbus binds with inet_addr: a host name is resolved once, before contact.
[[nodiscard]] Expected<std::string> numeric_ipv4(const std::string& host);
/// What a failed connection attempt says to the operator.
[[nodiscard]] Error link_error(const LinkAttempt& a, const std::string& endpoint, const TransportSpec& t);

/// One row per transport: how to make a context, what to do once connected, whether the line
/// is a serial one that needs the inter-frame silence and carries a CRC.
struct ModbusBackend {
  TransportKind kind;
  const char* scheme;
  bool serial;
  modbus_t* (*make)(const TransportSpec& t, const std::string& address);
  LinkAttempt (*after_connect)(modbus_t*, const TransportSpec&) noexcept;
  std::string (*describe)(const TransportSpec& t);
};
[[nodiscard]] const ModbusBackend* backend_for(TransportKind k) noexcept;

/// One libmodbus context on one transport, shared by the units behind it. Not thread-safe
/// (one per device, used by the control thread). Everything after open() is allocation-free.
class ModbusLink {
 public:
  ModbusLink() = default;
  ~ModbusLink();
  ModbusLink(const ModbusLink&) = delete;
  ModbusLink& operator=(const ModbusLink&) = delete;

  /// Makes the context (resolving a TCP host); the error names the transport field.
  [[nodiscard]] Expected<bool> create(const TransportSpec& t, LinkStats& stats);
  [[nodiscard]] const std::string& endpoint() const noexcept { return endpoint_; }
  [[nodiscard]] bool serial() const noexcept { return backend_->serial; }
  [[nodiscard]] bool connected() const noexcept { return connected_; }
  [[nodiscard]] modbus_t* ctx() const noexcept { return ctx_; }

  /// Connects when not connected (allocation-free; says which step failed).
  [[nodiscard]] LinkAttempt open() noexcept;
  /// open() with the failure worded for the operator.
  [[nodiscard]] Expected<bool> connect();
  void close() noexcept;

  /// Response and byte timeout of the next requests.
  void set_timeouts(std::chrono::microseconds response, std::chrono::microseconds byte) noexcept;
  /// The silence between frames on a serial line [s] (0 on TCP).
  void set_gap(double gap_s) noexcept { gap_ = std::chrono::nanoseconds(static_cast<long long>(gap_s * 1e9)); }

  /// Before a request to `unit`: flushes after an error, waits out the line's silence.
  void begin(std::uint8_t unit) noexcept;
  /// After a request's reply (or its failure): the line carried a frame until now.
  void end() noexcept;
  /// Classifies errno after a failed call, counts it, marks the input dirty, and closes the
  /// link on a disconnect. kException carries the device's exception code in `exception`.
  LinkOutcome fail() noexcept;
  /// Something came that was not ours (a stale reply): flush before the next request.
  void mark_dirty() noexcept { dirty_ = true; }
  /// A well-formed reply that answers an earlier request: counted as stale, flushed after.
  void stale() noexcept {
    stats_->record(LinkOutcome::kStaleEcho);
    dirty_ = true;
  }
  /// The Modbus TCP transaction id of the request begin() last opened: libmodbus numbers a
  /// context's requests 1, 2, ... (wrapping to 0 after 65535) as it builds them.
  [[nodiscard]] std::uint16_t transaction() const noexcept { return transaction_; }
  /// Counts a good reply.
  void ok() noexcept { stats_->record(LinkOutcome::kOk); }
  [[nodiscard]] int last_errno() const noexcept { return last_errno_; }

  /// While lost: whether a reconnect is due at t; lost(t) schedules the next one with backoff.
  [[nodiscard]] bool retry_due(DeviceTime t) const noexcept { return t >= next_attempt_; }
  void lost(DeviceTime t) noexcept;

 private:
  void flush() noexcept;
  void keep_silence() const noexcept;

  const ModbusBackend* backend_ = nullptr;
  TransportSpec transport_;
  std::string endpoint_;
  modbus_t* ctx_ = nullptr;
  LinkStats* stats_ = nullptr;
  bool connected_ = false;
  bool dirty_ = false;
  int last_errno_ = 0;
  std::uint16_t transaction_ = 0;
  std::chrono::nanoseconds gap_{0};
  std::chrono::steady_clock::time_point line_free_at_{};
  DeviceTime next_attempt_{0};
  std::chrono::nanoseconds backoff_{kInitialBackoff};
};

}  // namespace detail
}  // namespace qservo::drivers
