#include "qservo/drivers/modbus_device.hpp"

#include <modbus.h>

#include <array>
#include <cerrno>
#include <cstring>

#include "modbus_link.hpp"
#include "qservo/protocol/register_codec.hpp"

namespace qservo::drivers {

using detail::errno_text;
using detail::set_timeout;
using Clock = std::chrono::steady_clock;

struct ModbusDevice::Context {
  codec::Block cmd{};
  codec::Block fb{};
  std::array<std::uint16_t, codec::kMaxWriteRegisters> tx{};
  std::array<std::uint16_t, codec::kMaxReadRegisters> rx{};
  std::array<std::uint8_t, MODBUS_MAX_ADU_LENGTH> adu{};  // the largest of RTU and TCP
};

Expected<std::unique_ptr<ModbusDevice>> ModbusDevice::create(const DeviceModel& model, const TransportSpec& transport,
                                                             const RegisterMap& registers) {
  if (!detail::backend_for(transport.kind))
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
  std::unique_ptr<ModbusDevice> dev(new ModbusDevice(model, *t, *m, *timing));
  if (auto ok = dev->link_->create(*t, dev->stats_); !ok) return ok.error().within("transport");
  dev->link_->set_gap(timing->gap_s);
  dev->link_->set_timeouts(timing->exchange.response_timeout, timing->exchange.byte_timeout);
  return dev;
}

ModbusDevice::ModbusDevice(const DeviceModel& model, const TransportSpec& transport, const RegisterMap& registers,
                           const LinkTiming& timing)
    : transport_(transport),
      map_(registers),
      axes_(model.axes.size()),
      timing_(timing),
      link_(std::make_unique<detail::ModbusLink>()),
      ctx_(std::make_unique<Context>()) {
  ctx_->cmd = codec::command_block(map_, axes_);
  ctx_->fb = codec::feedback_block(map_, axes_);
}

ModbusDevice::~ModbusDevice() = default;

const std::string& ModbusDevice::endpoint() const noexcept { return link_->endpoint(); }

LinkOutcome ModbusDevice::classify_failure() noexcept {
  last_outcome_ = link_->fail();
  return last_outcome_;
}

bool ModbusDevice::await_reply(std::chrono::steady_clock::time_point deadline) noexcept {
  Context& c = *ctx_;
  // The ADU: header (RTU: unit; TCP: the MBAP header ending in the unit), function, byte
  // count, the registers, and on RTU the CRC (libmodbus has checked it).
  modbus_t* ctx = link_->ctx();
  const auto header = static_cast<std::size_t>(modbus_get_header_length(ctx));
  const std::size_t crc = link_->serial() ? 2u : 0u;
  const int function = map_.fc23 ? 0x17 : 0x03;
  const std::size_t expected = header + 2u + 2u * c.fb.count + crc;
  bool got = false;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::microseconds>(deadline - Clock::now());
    if (left.count() <= 0) break;
    set_timeout(ctx, left, timing_.exchange.byte_timeout);
    const int rc = modbus_receive_confirmation(ctx, c.adu.data());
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
  set_timeout(ctx, timing_.exchange.response_timeout, timing_.exchange.byte_timeout);
  return got;
}

IoResult ModbusDevice::lost(DeviceTime t) noexcept {
  link_->lost(t);
  return IoResult::kLost;
}

Expected<std::uint16_t> ModbusDevice::read_register(std::uint16_t address, const char* name) {
  const std::string what =
      std::string("reading ") + name + " (register " + std::to_string(address) + ") from " + endpoint();
  int e = 0;
  // A few tries: the first request after connecting may meet the late reply to a previous
  // master's request (framing, stale) or a corrupted frame; an exception or a lost link is final.
  for (int attempt = 0; attempt < kConfigureAttempts; ++attempt) {
    link_->begin(transport_.unit_id);
    std::uint16_t v = 0;
    const int rc = modbus_read_registers(link_->ctx(), address, 1, &v);
    link_->end();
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

Expected<DeviceInfo> ModbusDevice::configure(DeviceTime t, const DeviceSettings& settings) {
  lifecycle_ = Lifecycle::kUnconfigured;
  // Contact is made once, off the cycle: it may wait longer than a cycle does, so a slow
  // drive or a host stall does not fail it; the cycle's timeouts are back when it returns.
  struct Restore {
    ModbusDevice& d;
    ~Restore() { d.link_->set_timeouts(d.timing_.exchange.response_timeout, d.timing_.exchange.byte_timeout); }
  } restore{*this};
  link_->set_timeouts(std::max<std::chrono::microseconds>(kConfigureTimeout, timing_.exchange.response_timeout),
                      timing_.exchange.byte_timeout);
  if (auto c = link_->connect(); !c) {
    (void)lost(t);
    return c.error();
  }
  auto version = read_register(map_.map_version, "map_version");
  if (!version) return version.error();
  if (*version != kGenericMapVersion)
    return fail_at("map_version",
                   endpoint() + " reports register map version " + std::to_string(*version) +
                       ", the device file's map is version " + std::to_string(kGenericMapVersion),
                   ErrorKind::kMismatch);
  auto axes = read_register(map_.axis_count, "axis_count");
  if (!axes) return axes.error();
  if (*axes != axes_)
    return fail_at(
        "axis_count",
        endpoint() + " reports " + std::to_string(*axes) + " axes, the device file has " + std::to_string(axes_),
        ErrorKind::kMismatch);
  link_->begin(transport_.unit_id);
  const int rc = modbus_write_register(link_->ctx(), map_.watchdog_ms, settings.watchdog_ms);
  link_->end();
  if (rc != 1) {
    const int e = errno;
    const LinkOutcome o = classify_failure();
    if (o == LinkOutcome::kException)
      return fail("the device refused watchdog_ms = " + std::to_string(settings.watchdog_ms) + ": " + errno_text(e));
    return fail("no valid answer to writing watchdog_ms to " + endpoint() + ": " + errno_text(e),
                ErrorKind::kUnreachable);
  }
  stats_.record(LinkOutcome::kOk);
  lifecycle_ = Lifecycle::kInactive;
  return DeviceInfo{axes_, *version};
}

IoResult ModbusDevice::activate(DeviceTime) {
  if (lifecycle_ == Lifecycle::kUnconfigured || !link_->connected()) return IoResult::kLost;
  lifecycle_ = Lifecycle::kActive;
  link_->mark_dirty();
  return IoResult::kOk;
}

IoResult ModbusDevice::deactivate(DeviceTime t) {
  if (lifecycle_ == Lifecycle::kUnconfigured || !link_->connected()) return IoResult::kLost;
  lifecycle_ = Lifecycle::kInactive;
  link_->begin(transport_.unit_id);
  const int rc = modbus_write_register(link_->ctx(), map_.control, 0);
  link_->end();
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
  if (!link_->connected()) {
    if (!link_->retry_due(t)) return IoResult::kLost;
    if (link_->open().step != LinkStep::kOk) return lost(t);
  }
  Context& c = *ctx_;
  const codec::RegisterImage tx{std::span<std::uint16_t>(c.tx.data(), c.cmd.count), c.cmd.start};
  (void)codec::encode_command(map_, axes_, command, tx);  // fits: create() checked the blocks
  link_->begin(transport_.unit_id);
  modbus_t* ctx = link_->ctx();
  const Clock::time_point start = Clock::now();
  int rc = -1;
  if (map_.fc23) {
    rc = modbus_write_and_read_registers(ctx, c.cmd.start, c.cmd.count, c.tx.data(), c.fb.start, c.fb.count,
                                         c.rx.data());
  } else {
    set_timeout(ctx, timing_.exchange.response_timeout, timing_.exchange.byte_timeout);
    rc = modbus_write_registers(ctx, c.cmd.start, c.cmd.count, c.tx.data());
    if (rc == c.cmd.count) {
      stats_.record(LinkOutcome::kOk);
      link_->end();  // the read waits its gap on a serial line
      link_->begin(transport_.unit_id);
      set_timeout(ctx, timing_.read.response_timeout, timing_.read.byte_timeout);
      rc = modbus_read_registers(ctx, c.fb.start, c.fb.count, c.rx.data());
    } else {
      rc = -1;
    }
  }
  link_->end();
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
    link_->mark_dirty();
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
