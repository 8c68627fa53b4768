#include "qservo/drivers/modbus_device.hpp"

#include <arpa/inet.h>
#include <modbus.h>
#include <netdb.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <time.h>

#include <array>
#include <cerrno>
#include <cstring>

#include "modbus_link.hpp"
#include "qservo/protocol/register_codec.hpp"

namespace qservo::drivers {

using detail::backend_for;
using detail::errno_text;
using detail::link_error;
using detail::numeric_ipv4;
using detail::set_timeout;
using Clock = std::chrono::steady_clock;

struct ModbusDevice::Context {
  modbus_t* ctx = nullptr;
  codec::Block cmd{};
  codec::Block fb{};
  std::array<std::uint16_t, codec::kMaxWriteRegisters> tx{};
  std::array<std::uint16_t, codec::kMaxReadRegisters> rx{};
  std::array<std::uint8_t, MODBUS_MAX_ADU_LENGTH> adu{};  // the largest of RTU and TCP
  Clock::time_point line_free_at{};
  ~Context() {
    if (ctx) {
      modbus_close(ctx);
      modbus_free(ctx);
    }
  }
};

Expected<std::unique_ptr<ModbusDevice>> ModbusDevice::create(const DeviceModel& model, const TransportSpec& transport,
                                                             const RegisterMap& registers) {
  const detail::ModbusBackend* backend = backend_for(transport.kind);
  if (!backend)
    return fail_at("transport.kind",
                   std::string("the Modbus driver does not speak '") + to_string(transport.kind) + "'");
  auto t = validate(transport);
  if (!t) return t.error().within("transport");
  if (model.axes.empty() || model.axes.size() > kMaxDeviceAxes)
    return fail_at("axes", "the Modbus driver supports 1.." + std::to_string(kMaxDeviceAxes) + " axes");
  auto m = validate(registers, model.axes.size());
  if (!m) return m.error().within("registers");
  auto timing = link_timing(*m, model.axes.size(), *t, model.rate_hz);
  if (!timing) return timing.error();
  std::string address;
  if (transport.kind == TransportKind::kModbusTcp) {
    auto a = numeric_ipv4(t->host);
    if (!a) return a.error().within("transport");
    address = *a;
  }
  std::unique_ptr<ModbusDevice> dev(new ModbusDevice(model, *t, *m, *timing));
  dev->backend_ = backend;
  dev->ctx_->ctx = backend->make(*t, address);
  if (!dev->ctx_->ctx) return fail("cannot create a Modbus context: " + errno_text(errno));
  modbus_set_slave(dev->ctx_->ctx, t->unit_id);
  modbus_set_error_recovery(dev->ctx_->ctx, MODBUS_ERROR_RECOVERY_NONE);
  set_timeout(dev->ctx_->ctx, timing->exchange.response_timeout, timing->exchange.byte_timeout);
  dev->endpoint_ = backend->describe(*t);
  return dev;
}

ModbusDevice::ModbusDevice(const DeviceModel& model, const TransportSpec& transport, const RegisterMap& registers,
                           const LinkTiming& timing)
    : backend_(nullptr),
      transport_(transport),
      map_(registers),
      axes_(model.axes.size()),
      timing_(timing),
      ctx_(std::make_unique<Context>()) {
  ctx_->cmd = codec::command_block(map_, axes_);
  ctx_->fb = codec::feedback_block(map_, axes_);
}

ModbusDevice::~ModbusDevice() = default;

LinkAttempt ModbusDevice::open_link() noexcept {
  if (connected_) return {};
  if (modbus_connect(ctx_->ctx) != 0) {
    stats_.connect_failed();
    return {LinkStep::kConnect, errno};
  }
  if (const LinkAttempt a = backend_->after_connect(ctx_->ctx, transport_); a.step != LinkStep::kOk) {
    modbus_close(ctx_->ctx);
    stats_.connect_failed();
    return a;
  }
  connected_ = true;
  dirty_ = true;  // whatever a previous connection left in the buffers is not ours
  stats_.connected();
  backoff_ = kInitialBackoff;
  ctx_->line_free_at = Clock::now();
  return {};
}

Expected<bool> ModbusDevice::connect() {
  const LinkAttempt a = open_link();
  if (a.step != LinkStep::kOk) return link_error(a, endpoint_, transport_);
  return true;
}

void ModbusDevice::disconnect() noexcept {
  if (connected_) modbus_close(ctx_->ctx);
  connected_ = false;
}

void ModbusDevice::flush() noexcept {
  modbus_flush(ctx_->ctx);
  stats_.flushed();
  dirty_ = false;
}

void ModbusDevice::keep_silence() const noexcept {
  if (!backend_->serial) return;
  const auto target = ctx_->line_free_at;
  if (Clock::now() >= target) return;
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(target.time_since_epoch()).count();
  const timespec ts{static_cast<time_t>(ns / 1000000000), static_cast<long>(ns % 1000000000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

LinkOutcome ModbusDevice::classify_failure() noexcept {
  const int e = errno;
  LinkOutcome o = LinkOutcome::kFraming;
  if (e == ETIMEDOUT) {
    o = LinkOutcome::kTimeout;
  } else if (e == EMBBADCRC) {
    o = LinkOutcome::kCrc;
  } else if (e > MODBUS_ENOBASE && e < MODBUS_ENOBASE + MODBUS_EXCEPTION_MAX) {
    stats_.record_exception(e - MODBUS_ENOBASE);
    last_outcome_ = LinkOutcome::kException;
    dirty_ = true;
    return LinkOutcome::kException;
  } else if (e == ECONNRESET || e == EPIPE || e == EBADF || e == ENOTCONN || e == ECONNREFUSED || e == EIO ||
             e == ECONNABORTED || e == ENXIO) {
    o = LinkOutcome::kDisconnect;
    disconnect();
  }
  stats_.record(o);
  last_outcome_ = o;
  dirty_ = true;
  return o;
}

bool ModbusDevice::await_reply(std::chrono::steady_clock::time_point deadline) noexcept {
  Context& c = *ctx_;
  // The ADU: header (RTU: unit; TCP: the MBAP header ending in the unit), function, byte
  // count, the registers, and on RTU the CRC (libmodbus has checked it).
  const auto header = static_cast<std::size_t>(modbus_get_header_length(c.ctx));
  const std::size_t crc = backend_->serial ? 2u : 0u;
  const int function = map_.fc23 ? 0x17 : 0x03;
  const std::size_t expected = header + 2u + 2u * c.fb.count + crc;
  bool got = false;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::microseconds>(deadline - Clock::now());
    if (left.count() <= 0) break;
    set_timeout(c.ctx, left, timing_.exchange.byte_timeout);
    const int rc = modbus_receive_confirmation(c.ctx, c.adu.data());
    if (rc < 0) {
      (void)classify_failure();
      break;
    }
    if (static_cast<std::size_t>(rc) != expected || c.adu[header] != function || c.adu[header + 1] != 2 * c.fb.count) {
      stats_.record(LinkOutcome::kFraming);  // another unit's frame, or not a reply to this request
      continue;
    }
    for (std::size_t i = 0; i < c.fb.count; ++i)  // registers are big-endian on the wire
      c.rx[i] = static_cast<std::uint16_t>((c.adu[header + 2 + 2 * i] << 8) | c.adu[header + 3 + 2 * i]);
    got = true;
    break;
  }
  set_timeout(c.ctx, timing_.exchange.response_timeout, timing_.exchange.byte_timeout);
  return got;
}

IoResult ModbusDevice::lost(DeviceTime t) noexcept {
  next_attempt_ = t + backoff_;
  backoff_ = std::min<std::chrono::nanoseconds>(backoff_ * 2, kMaxBackoff);
  return IoResult::kLost;
}

Expected<std::uint16_t> ModbusDevice::read_register(std::uint16_t address, const char* name) {
  const std::string what =
      std::string("reading ") + name + " (register " + std::to_string(address) + ") from " + endpoint_;
  int e = 0;
  // A few tries: the first request after connecting may meet the late reply to a previous
  // master's request (framing, stale) or a corrupted frame; an exception or a lost link is final.
  for (int attempt = 0; attempt < kConfigureAttempts; ++attempt) {
    if (dirty_) flush();
    keep_silence();
    std::uint16_t v = 0;
    const int rc = modbus_read_registers(ctx_->ctx, address, 1, &v);
    mark_line_busy();
    if (rc == 1) {
      stats_.record(LinkOutcome::kOk);
      return v;
    }
    e = errno;
    const LinkOutcome o = classify_failure();
    if (o == LinkOutcome::kException)
      return fail_at(name, "the device refused " + what + ": " + errno_text(e) + "; is this the right register map?",
                     ErrorKind::kMismatch);
    if (o == LinkOutcome::kDisconnect) break;
  }
  return fail("no valid answer to " + what + ": " + errno_text(e), ErrorKind::kUnreachable);
}

void ModbusDevice::mark_line_busy() noexcept {
  if (backend_->serial)
    ctx_->line_free_at = Clock::now() + std::chrono::nanoseconds(static_cast<long long>(timing_.gap_s * 1e9));
}

Expected<DeviceInfo> ModbusDevice::configure(DeviceTime t, const DeviceSettings& settings) {
  lifecycle_ = Lifecycle::kUnconfigured;
  // Contact is made once, off the cycle: it may wait longer than a cycle does, so a slow
  // drive or a host stall does not fail it; the cycle's timeouts are back when it returns.
  struct Restore {
    ModbusDevice& d;
    ~Restore() { set_timeout(d.ctx_->ctx, d.timing_.exchange.response_timeout, d.timing_.exchange.byte_timeout); }
  } restore{*this};
  set_timeout(ctx_->ctx, std::max<std::chrono::microseconds>(kConfigureTimeout, timing_.exchange.response_timeout),
              timing_.exchange.byte_timeout);
  if (auto c = connect(); !c) {
    (void)lost(t);
    return c.error();
  }
  auto version = read_register(map_.map_version, "map_version");
  if (!version) return version.error();
  if (*version != kGenericMapVersion)
    return fail_at("map_version",
                   endpoint_ + " reports register map version " + std::to_string(*version) +
                       ", the device file's map is version " + std::to_string(kGenericMapVersion),
                   ErrorKind::kMismatch);
  auto axes = read_register(map_.axis_count, "axis_count");
  if (!axes) return axes.error();
  if (*axes != axes_)
    return fail_at(
        "axis_count",
        endpoint_ + " reports " + std::to_string(*axes) + " axes, the device file has " + std::to_string(axes_),
        ErrorKind::kMismatch);
  keep_silence();
  const int rc = modbus_write_register(ctx_->ctx, map_.watchdog_ms, settings.watchdog_ms);
  mark_line_busy();
  if (rc != 1) {
    const int e = errno;
    const LinkOutcome o = classify_failure();
    if (o == LinkOutcome::kException)
      return fail("the device refused watchdog_ms = " + std::to_string(settings.watchdog_ms) + ": " + errno_text(e));
    return fail("no valid answer to writing watchdog_ms to " + endpoint_ + ": " + errno_text(e),
                ErrorKind::kUnreachable);
  }
  stats_.record(LinkOutcome::kOk);
  lifecycle_ = Lifecycle::kInactive;
  return DeviceInfo{axes_, *version};
}

IoResult ModbusDevice::activate(DeviceTime) {
  if (lifecycle_ == Lifecycle::kUnconfigured || !connected_) return IoResult::kLost;
  lifecycle_ = Lifecycle::kActive;
  dirty_ = true;
  return IoResult::kOk;
}

IoResult ModbusDevice::deactivate(DeviceTime t) {
  if (lifecycle_ == Lifecycle::kUnconfigured || !connected_) return IoResult::kLost;
  lifecycle_ = Lifecycle::kInactive;
  if (dirty_) flush();
  keep_silence();
  const int rc = modbus_write_register(ctx_->ctx, map_.control, 0);
  mark_line_busy();
  if (rc == 1) {
    stats_.record(LinkOutcome::kOk);
    return IoResult::kOk;
  }
  if (classify_failure() == LinkOutcome::kDisconnect) return lost(t);
  return IoResult::kMissed;
}

IoResult ModbusDevice::exchange(DeviceTime t, const DeviceCommand& command, DeviceFeedback& feedback) noexcept {
  if (lifecycle_ != Lifecycle::kActive) return IoResult::kLost;
  stats_.cycle();
  if (!connected_) {
    if (t < next_attempt_) return IoResult::kLost;
    if (open_link().step != LinkStep::kOk) return lost(t);
  }
  Context& c = *ctx_;
  const codec::RegisterImage tx{std::span<std::uint16_t>(c.tx.data(), c.cmd.count), c.cmd.start};
  (void)codec::encode_command(map_, axes_, command, tx);  // fits: create() checked the blocks
  if (dirty_) flush();
  keep_silence();
  const Clock::time_point start = Clock::now();
  int rc = -1;
  if (map_.fc23) {
    rc = modbus_write_and_read_registers(c.ctx, c.cmd.start, c.cmd.count, c.tx.data(), c.fb.start, c.fb.count,
                                         c.rx.data());
  } else {
    set_timeout(c.ctx, timing_.exchange.response_timeout, timing_.exchange.byte_timeout);
    rc = modbus_write_registers(c.ctx, c.cmd.start, c.cmd.count, c.tx.data());
    if (rc == c.cmd.count) {
      stats_.record(LinkOutcome::kOk);
      if (backend_->serial) {
        mark_line_busy();
        keep_silence();
      }
      set_timeout(c.ctx, timing_.read.response_timeout, timing_.read.byte_timeout);
      rc = modbus_read_registers(c.ctx, c.fb.start, c.fb.count, c.rx.data());
    } else {
      rc = -1;
    }
  }
  mark_line_busy();
  const Clock::time_point deadline = start + std::chrono::microseconds(timing_.exchange.response_timeout);
  if (rc != c.fb.count) {
    if (rc >= 0) errno = EMBBADDATA;  // a reply of the wrong size
    const LinkOutcome o = classify_failure();
    if (o == LinkOutcome::kDisconnect) return lost(t);
    // A well-formed reply to an earlier request (on TCP its transaction id gives it away) is
    // often just ahead of this one's, as when a drive's replies queued behind a host stall:
    // listen on for this request's reply within its timeout, rather than reading each next
    // reply one request late for good.
    if (o != LinkOutcome::kFraming || !await_reply(deadline)) return IoResult::kMissed;
  }
  DeviceFeedback fb;
  const codec::ConstRegisterImage rx{std::span<const std::uint16_t>(c.rx.data(), c.fb.count), c.fb.start};
  (void)codec::decode_state(map_, axes_, rx, fb);
  while (fb.heartbeat_echo != command.heartbeat) {
    // A well-formed reply to an earlier request (RTU has no transaction id): never trust it.
    stats_.record(LinkOutcome::kStaleEcho);
    last_outcome_ = LinkOutcome::kStaleEcho;
    dirty_ = true;
    // The reply to this request is usually right behind it (the stale one was late by less
    // than a cycle): wait for it within this request's timeout, rather than sending the next
    // request into its path and staying one reply behind for good.
    if (!await_reply(deadline)) return IoResult::kMissed;
    (void)codec::decode_state(map_, axes_, rx, fb);
  }
  stats_.record(LinkOutcome::kOk);
  stats_.round_trip(Clock::now() - start);
  last_outcome_ = LinkOutcome::kOk;
  feedback = fb;
  last_ = fb;
  const DriveState s = fb.state();
  return s == DriveState::kFault || s == DriveState::kQuickStop ? IoResult::kHold : IoResult::kOk;
}

}  // namespace qservo::drivers
