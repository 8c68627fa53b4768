#include "qservo/drivers/cia402_device.hpp"

#include <modbus.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <thread>

#include "modbus_link.hpp"
#include "qservo/base/units.hpp"
#include "qservo/drivers/link_timing.hpp"

namespace qservo::drivers {
namespace {

using Clock = std::chrono::steady_clock;
using cia402::Command;
using cia402::State;

std::chrono::microseconds us(double s) { return std::chrono::microseconds(std::llround(s * 1e6)); }

// The shortest response timeout a cycle's request gets on TCP: loopback and a LAN answer in
// tens of µs to a few hundred, a loaded host adds its wake-up latency.
constexpr double kMinTcpRequestTimeout_s = 1.0e-3;
// A drive whose statusword changes by this many counts per second or less is at rest (status
// bit4, moving).
constexpr std::int32_t kMovingCountsPerSecond = 1;

}  // namespace

Cia402Device::Cia402Device(const DeviceModel& model, const TransportSpec& transport, const cia402::Profile& profile,
                           const cia402::CycleLayout& layout)
    : n_(model.axes.size()),
      model_(model),
      transport_(transport),
      profile_(profile),
      layout_(layout),
      link_(std::make_unique<detail::ModbusLink>()) {
  for (std::size_t i = 0; i < n_; ++i) {
    drives_[i].axis = profile.drives[i];
    drives_[i].sequencer = cia402::Sequencer(profile.state_timeout);
  }
}

Cia402Device::~Cia402Device() = default;

const std::string& Cia402Device::endpoint() const noexcept { return link_->endpoint(); }

Expected<std::unique_ptr<Cia402Device>> Cia402Device::create(const DeviceModel& model, const TransportSpec& transport,
                                                             const cia402::Profile& profile) {
  if (transport.kind != TransportKind::kModbusTcp && transport.kind != TransportKind::kModbusRtu)
    return fail_at("transport.kind", "the cia402 profile needs a Modbus transport (modbus_tcp or modbus_rtu)");
  if (model.axes.empty() || model.axes.size() > kMaxDeviceAxes)
    return fail_at("axes", "the CiA 402 driver supports 1.." + std::to_string(kMaxDeviceAxes) + " axes");
  auto t = validate(transport);
  if (!t) return t.error().within("transport");
  auto l = cia402::layout(profile, model.axes.size());
  if (!l) return cia402::in_device_file(l.error());
  if (!(model.rate_hz > 0.0) || !std::isfinite(model.rate_hz)) return fail_at("rate_hz", "must be positive");
  auto rate = cia402::check_rate(*l, model.axes.size(), *t, model.rate_hz);
  if (!rate) return rate.error();
  std::unique_ptr<Cia402Device> dev(new Cia402Device(model, *t, profile, *l));
  if (auto ok = dev->link_->create(*t, dev->stats_); !ok) return ok.error().within("transport");

  const double period = 1.0 / model.rate_hz;
  const double budget = kPeriodBudget * period;
  if (t->kind == TransportKind::kModbusRtu) {
    const codec::CharFormat f = codec::char_format(*t);
    const double gap = codec::inter_frame_gap_s(f);
    dev->link_->set_gap(gap);
    // A request's floor: due after request + gap + reply (the cycle's requests alike, on
    // average) and the drive's turnaround; arm() gives it the budget the others leave.
    const codec::WireCycle c = cia402::drive_cycle(*l, f);
    const double due = c.time_s / static_cast<double>(l->transactions()) + kTurnaround;
    dev->request_timeout_ = us(due);
    dev->byte_timeout_ = us(std::max(kMinByteTimeout, kByteTimeoutChars * codec::frame_time_s(1, f)));
  } else {
    dev->request_timeout_ = us(kMinTcpRequestTimeout_s);
    dev->byte_timeout_ = std::chrono::microseconds(0);
  }
  dev->budget_ = std::chrono::nanoseconds(std::llround(budget * 1e9));
  dev->timeouts_for_cycle();
  return dev;
}

void Cia402Device::timeouts_for_cycle() noexcept { link_->set_timeouts(request_timeout_, byte_timeout_); }

void Cia402Device::arm() noexcept {
  if (lifecycle_ != Lifecycle::kActive) return;  // contact: timeouts_for_contact() holds
  const int after = std::max(0, --requests_left_);
  const auto left =
      std::chrono::duration_cast<std::chrono::microseconds>(deadline_ - Clock::now()) - after * request_timeout_;
  link_->set_timeouts(std::max(request_timeout_, left), byte_timeout_);
}

void Cia402Device::timeouts_for_contact() noexcept {
  link_->set_timeouts(std::max<std::chrono::microseconds>(kConfigureTimeout, request_timeout_), byte_timeout_);
}

IoResult Cia402Device::lost(DeviceTime t) noexcept {
  link_->lost(t);
  return IoResult::kLost;
}

Expected<bool> Cia402Device::read_registers(std::uint8_t unit, std::uint16_t address, std::span<std::uint16_t> into,
                                            const char* name, const char* axis) {
  const int count = static_cast<int>(into.size());
  int e = 0;
  for (int attempt = 0; attempt < kConfigureAttempts; ++attempt) {
    link_->begin(unit);
    const int rc = modbus_read_registers(link_->ctx(), address, count, into.data());
    link_->end();
    if (rc == count) {
      link_->ok();
      return true;
    }
    e = errno;
    const LinkOutcome o = link_->fail();
    if (o == LinkOutcome::kException)
      return fail(std::string("unit ") + std::to_string(unit) + " (axis " + axis + ") at " + link_->endpoint() +
                      " refused reading " + name + " (register " + std::to_string(address) +
                      "): " + detail::errno_text(e) + "; check the device file's objects against the drive's manual",
                  ErrorKind::kMismatch);
    if (o == LinkOutcome::kDisconnect) break;
  }
  return fail(std::string("unit ") + std::to_string(unit) + " (axis " + axis + ") at " + link_->endpoint() +
                  " gave no valid answer reading " + name + " (register " + std::to_string(address) +
                  "): " + detail::errno_text(e) + "; check its unit id, wiring and baud",
              ErrorKind::kUnreachable);
}

Expected<std::uint16_t> Cia402Device::read_one(std::uint8_t unit, std::uint16_t address, const char* name,
                                               const char* axis) {
  std::uint16_t v = 0;
  if (auto ok = read_registers(unit, address, std::span<std::uint16_t>(&v, 1), name, axis); !ok) return ok.error();
  return v;
}

Expected<bool> Cia402Device::write_one(std::uint8_t unit, std::uint16_t address, std::uint16_t value, const char* name,
                                       const char* axis) {
  int e = 0;
  for (int attempt = 0; attempt < kConfigureAttempts; ++attempt) {
    link_->begin(unit);
    const int rc = modbus_write_register(link_->ctx(), address, value);
    link_->end();
    if (rc == 1) {
      link_->ok();
      return true;
    }
    e = errno;
    const LinkOutcome o = link_->fail();
    if (o == LinkOutcome::kException)
      return fail(std::string("unit ") + std::to_string(unit) + " (axis " + axis + ") refused writing " + name + " = " +
                      std::to_string(value) + " (register " + std::to_string(address) + "): " + detail::errno_text(e),
                  ErrorKind::kMismatch);
    if (o == LinkOutcome::kDisconnect) break;
  }
  return fail(std::string("unit ") + std::to_string(unit) + " (axis " + axis + ") at " + link_->endpoint() +
                  " gave no valid answer writing " + name + " (register " + std::to_string(address) +
                  "): " + detail::errno_text(e),
              ErrorKind::kUnreachable);
}

Expected<DeviceInfo> Cia402Device::configure(DeviceTime t, const DeviceSettings&) {
  lifecycle_ = Lifecycle::kUnconfigured;
  struct Restore {
    Cia402Device& d;
    ~Restore() { d.timeouts_for_cycle(); }
  } restore{*this};
  timeouts_for_contact();
  if (auto c = link_->connect(); !c) {
    (void)lost(t);
    return c.error();
  }
  const cia402::ObjectMap& o = profile_.objects;
  for (std::size_t i = 0; i < n_; ++i) {
    Drive& d = drives_[i];
    const std::uint8_t unit = d.axis.unit_id;
    const char* axis = model_.axes[i].name.c_str();
    auto sw = read_one(unit, o.statusword, "statusword", axis);
    if (!sw) return sw.error();
    if (auto w = write_one(unit, o.modes_of_operation, static_cast<std::uint16_t>(cia402::kModeCsp),
                           "modes_of_operation", axis);
        !w)
      return w.error();
    // The drive takes the mode when it can (some only between states): read it back until it
    // shows, within the state timeout.
    const auto until = Clock::now() + profile_.state_timeout;
    std::int16_t shown = 0;
    for (;;) {
      auto m = read_one(unit, o.modes_of_operation_display, "modes_of_operation_display", axis);
      if (!m) return m.error();
      shown = static_cast<std::int16_t>(*m);
      if (shown == cia402::kModeCsp || Clock::now() > until) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (shown != cia402::kModeCsp)
      return fail_at("registers.mode",
                     std::string("unit ") + std::to_string(unit) + " (axis " + axis + ") shows mode of operation " +
                         std::to_string(shown) +
                         " after 8 (cyclic synchronous position) was written: does it support CSP?",
                     ErrorKind::kMismatch);
    if (o.interpolation_period) {
      const auto ms = static_cast<std::uint16_t>(std::clamp(std::lround(1000.0 / model_.rate_hz), 1L, 255L));
      if (auto w = write_one(unit, *o.interpolation_period, ms, "interpolation_period", axis); !w) return w.error();
    }
    d.statusword = *sw;
    d.controlword_known = false;
    d.primed = false;
    d.error_read = false;
    d.sequencer.begin(cia402::Goal::kShutdown, t);
    if (read_span(d) != Io::kOk)
      return fail(std::string("unit ") + std::to_string(unit) + " (axis " + axis +
                      ") gave no valid answer reading its position",
                  ErrorKind::kUnreachable);
  }
  timed_out_ = false;
  reset_seen_ = false;
  lifecycle_ = Lifecycle::kInactive;
  DeviceInfo info;
  info.axis_count = n_;
  info.map_version = 0;
  // Three confirmed steps per drive, the drives stepped together.
  info.enable_time = 3 * profile_.state_timeout;
  return info;
}

IoResult Cia402Device::activate(DeviceTime t) {
  if (lifecycle_ == Lifecycle::kUnconfigured || !link_->connected()) return IoResult::kLost;
  lifecycle_ = Lifecycle::kActive;
  last_t_ = t;
  return IoResult::kOk;
}

IoResult Cia402Device::deactivate(DeviceTime t) {
  if (lifecycle_ == Lifecycle::kUnconfigured || !link_->connected()) return IoResult::kLost;
  lifecycle_ = Lifecycle::kInactive;
  IoResult r = IoResult::kOk;
  for (std::size_t i = 0; i < n_; ++i) {
    const Io io = write_controlword(drives_[i], cia402::word(Command::kShutdown));
    if (io == Io::kLost) return lost(t);
    if (io == Io::kMissed) r = IoResult::kMissed;
  }
  return r;
}

bool Cia402Device::await_reply(std::uint8_t unit, const Reply& want) noexcept {
  // The ADU: header (RTU: the unit; TCP: the MBAP header ending in the unit), function, then a
  // read's byte count and registers or a write's address and value (or quantity), and on RTU
  // the CRC (libmodbus has checked it).
  modbus_t* ctx = link_->ctx();
  const auto header = static_cast<std::size_t>(modbus_get_header_length(ctx));
  const std::size_t body = want.registers > 0 ? 1u + 2u * want.registers : 4u;
  const std::size_t expected = header + 1u + body + (link_->serial() ? 2u : 0u);
  const std::uint16_t tid = link_->transaction();
  bool got = false;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::microseconds>(deadline_ - Clock::now());
    if (left.count() <= 0) break;
    link_->set_timeouts(left, byte_timeout_);
    const int rc = modbus_receive_confirmation(ctx, adu_.data());
    if (rc < 0) {
      (void)link_->fail();
      break;
    }
    const bool ours = static_cast<std::size_t>(rc) == expected && adu_[header - 1] == unit &&
                      adu_[header] == want.function &&
                      (want.registers == 0 || adu_[header + 1] == 2 * want.registers) &&
                      (link_->serial() || ((adu_[0] << 8) | adu_[1]) == tid);
    if (!ours) {
      link_->stale();  // a reply to an earlier request (or another unit's): counted, never used
      continue;
    }
    for (std::size_t i = 0; i < want.registers; ++i)  // registers are big-endian on the wire
      want.into[i] = static_cast<std::uint16_t>((adu_[header + 2 + 2 * i] << 8) | adu_[header + 3 + 2 * i]);
    got = true;
    break;
  }
  return got;
}

template <typename Call>
Cia402Device::Io Cia402Device::request(std::uint8_t unit, const Reply& want, Call&& call) noexcept {
  arm();
  link_->begin(unit);
  const int rc = call(link_->ctx());
  link_->end();
  if (rc == (want.registers > 0 ? want.registers : want.written)) {
    link_->ok();
    return Io::kOk;
  }
  if (rc >= 0) errno = EMBBADDATA;  // a reply of the wrong size
  const LinkOutcome o = link_->fail();
  if (o == LinkOutcome::kDisconnect) return Io::kLost;
  // A well-formed reply to an earlier request (late, after a stall of either host) is usually
  // just ahead of this one's: listen on for this request's own reply within the cycle's
  // budget, rather than read each next reply one request late for the rest of the cycle.
  if (o == LinkOutcome::kFraming && await_reply(unit, want)) {
    link_->ok();
    return Io::kOk;
  }
  return Io::kMissed;
}

Cia402Device::Io Cia402Device::write_controlword(Drive& d, std::uint16_t cw) noexcept {
  const Io io = request(d.axis.unit_id, Reply{0x06, 0, nullptr, 1},
                        [&](modbus_t* ctx) { return modbus_write_register(ctx, profile_.objects.controlword, cw); });
  d.controlword_known = io == Io::kOk;  // after a failure it may or may not have arrived
  if (io == Io::kOk) d.controlword = cw;
  return io;
}

namespace {
// The statusword and the actual values out of a read span (registers from `first`).
struct Span {
  const std::uint16_t* regs;
  std::uint16_t first;
  [[nodiscard]] std::uint16_t at(std::uint16_t a) const noexcept { return regs[a - first]; }
  [[nodiscard]] std::int32_t i32(std::uint16_t a, WordOrder o) const noexcept {
    return codec::join_i32(codec::WordPair{at(a), at(static_cast<std::uint16_t>(a + 1))}, o);
  }
};
}  // namespace

void Cia402Device::take_span(Drive& d) noexcept {
  const Span s{rx_.data(), layout_.read.start};
  const cia402::ObjectMap& o = profile_.objects;
  d.statusword = s.at(o.statusword);
  d.position = s.i32(o.position_actual, profile_.word_order);
  d.velocity = o.velocity_actual ? s.i32(*o.velocity_actual, profile_.word_order) : 0;
}

Cia402Device::Io Cia402Device::read_span(Drive& d) noexcept {
  const Io io = request(d.axis.unit_id, Reply{0x03, layout_.read.count, rx_.data(), 0}, [&](modbus_t* ctx) {
    return modbus_read_registers(ctx, layout_.read.start, layout_.read.count, rx_.data());
  });
  if (io == Io::kOk) take_span(d);
  return io;
}

Cia402Device::Io Cia402Device::write_targets(Drive& d, std::int32_t position, std::int32_t velocity,
                                             bool and_read) noexcept {
  std::array<std::uint16_t, 4> tx{};
  const cia402::ObjectMap& o = profile_.objects;
  auto put = [&](std::uint16_t address, std::int32_t v) {
    const codec::WordPair w = codec::split_i32(v, profile_.word_order);
    tx[static_cast<std::size_t>(address - layout_.write.start)] = w.first;
    tx[static_cast<std::size_t>(address - layout_.write.start + 1)] = w.second;
  };
  put(o.target_position, position);
  if (o.velocity_offset) put(*o.velocity_offset, velocity);
  if (!and_read)
    return request(d.axis.unit_id, Reply{0x10, 0, nullptr, layout_.write.count}, [&](modbus_t* ctx) {
      return modbus_write_registers(ctx, layout_.write.start, layout_.write.count, tx.data());
    });
  const Io io = request(d.axis.unit_id, Reply{0x17, layout_.read.count, rx_.data(), 0}, [&](modbus_t* ctx) {
    return modbus_write_and_read_registers(ctx, layout_.write.start, layout_.write.count, tx.data(), layout_.read.start,
                                           layout_.read.count, rx_.data());
  });
  if (io == Io::kOk) take_span(d);
  return io;
}

Cia402Device::Io Cia402Device::read_error(Drive& d) noexcept {
  std::uint16_t v = 0;
  const Io io = request(d.axis.unit_id, Reply{0x03, 1, &v, 0},
                        [&](modbus_t* ctx) { return modbus_read_registers(ctx, profile_.objects.error_code, 1, &v); });
  if (io != Io::kOk) return io;
  d.error_code = v;
  d.error_read = true;
  return Io::kOk;
}

Cia402Device::Io Cia402Device::reset_fault(Drive& d) noexcept {
  // Bit 7 low, then high: the rising edge is the reset (CiA 402 transition 15).
  const auto low = static_cast<std::uint16_t>(d.controlword & ~cia402::kCwFaultResetBit & 0x000F);
  Io io = write_controlword(d, low);
  if (io != Io::kOk) return io;
  io = write_controlword(d, cia402::word(Command::kFaultReset));
  if (io != Io::kOk) return io;
  d.error_read = false;
  d.error_code = 0;
  return read_span(d);
}

Cia402Device::Io Cia402Device::cycle(std::size_t i, DeviceTime t, const DeviceCommand& c, bool enable) noexcept {
  Drive& d = drives_[i];
  if (cia402::is_fault(cia402::decode_state(d.statusword))) {
    // A faulted drive follows nothing: its write slot reads the error code, once.
    d.primed = false;
    if (!d.error_read) {
      if (const Io io = read_error(d); io != Io::kOk) return io;
    }
    return read_span(d);
  }
  const cia402::Goal goal = enable ? cia402::Goal::kOperationEnabled : cia402::Goal::kShutdown;
  if (d.sequencer.goal() != goal) {
    d.sequencer.begin(goal, t);
    d.primed = false;  // each enable sets target := actual again
  }
  const cia402::Sequencer::Result r = d.sequencer.next(t, d.statusword);
  switch (r.status) {
    case cia402::SequenceStatus::kFault: return read_span(d);
    case cia402::SequenceStatus::kTimedOut:
      if (!timed_out_) {
        timed_out_ = true;
        timeout_detail_ = FaultDetail{static_cast<std::int8_t>(i), d.axis.unit_id, 0, cia402::to_string(r.step),
                                      cia402::to_string(r.reached)};
      }
      return read_span(d);
    case cia402::SequenceStatus::kInProgress:
      if (r.step == Command::kEnableOperation && !d.primed) {
        // Target := actual before the drive follows it, so enabling never moves the axis.
        d.primed = true;
        if (layout_.fc23) return write_targets(d, d.position, 0, true);
        if (const Io io = write_targets(d, d.position, 0, false); io != Io::kOk) return io;
        return read_span(d);
      }
      if (!d.controlword_known || d.controlword != r.controlword) {
        if (const Io io = write_controlword(d, r.controlword); io != Io::kOk) return io;
      }
      return read_span(d);
    case cia402::SequenceStatus::kDone: break;
  }
  if (goal == cia402::Goal::kShutdown) return read_span(d);
  // Operation enabled: stream the setpoint (CSP), with the velocity offset as feedforward.
  const double deg_s = c.velocity_rad_s[i] * kDegPerRad;
  const double v = std::clamp(std::round(deg_s * d.axis.velocity_counts_per_dps), -2147483647.0, 2147483647.0);
  const std::int32_t position = cia402::to_counts(c.position_rad[i], d.axis.counts_per_deg);
  if (layout_.fc23) return write_targets(d, position, static_cast<std::int32_t>(v), true);
  if (const Io io = write_targets(d, position, static_cast<std::int32_t>(v), false); io != Io::kOk) return io;
  return read_span(d);
}

IoResult Cia402Device::exchange(DeviceTime t, const DeviceCommand& command, DeviceFeedback& feedback) noexcept {
  if (lifecycle_ != Lifecycle::kActive) return IoResult::kLost;
  stats_.cycle();
  if (!link_->connected()) {
    if (!link_->retry_due(t)) return IoResult::kLost;
    if (link_->open().step != LinkStep::kOk) return lost(t);
    for (std::size_t i = 0; i < n_; ++i) drives_[i].controlword_known = false;
  }
  const auto start = Clock::now();
  deadline_ = start + budget_;
  requests_left_ = static_cast<int>(n_) * layout_.transactions();
  const bool enable = (command.control & bits(ControlBit::kEnable)) != 0;
  const bool reset = (command.control & bits(ControlBit::kFaultReset)) != 0;
  bool missed = false;
  if (reset && !reset_seen_) {
    timed_out_ = false;
    for (std::size_t i = 0; i < n_; ++i) {
      Drive& d = drives_[i];
      d.sequencer.begin(cia402::Goal::kShutdown, t);
      if (!cia402::is_fault(cia402::decode_state(d.statusword))) continue;
      const Io io = reset_fault(d);
      if (io == Io::kLost) return lost(t);
      missed = missed || io == Io::kMissed;
    }
  } else {
    for (std::size_t i = 0; i < n_; ++i) {
      const Io io = cycle(i, t, command, enable);
      if (io == Io::kLost) return lost(t);
      missed = missed || io == Io::kMissed;
    }
  }
  reset_seen_ = reset;
  if (missed) return IoResult::kMissed;

  const double dt = std::chrono::duration<double>(t - last_t_).count();
  DeviceFeedback fb;
  fb.heartbeat_echo = command.heartbeat;  // every reply this cycle answered its own request
  fb.axis_count = static_cast<std::uint16_t>(n_);
  bool all_enabled = true;
  bool moving = false;
  bool quick_stop = false;
  int faulted = -1;
  for (std::size_t i = 0; i < n_; ++i) {
    const Drive& d = drives_[i];
    const State s = cia402::decode_state(d.statusword);
    all_enabled = all_enabled && s == State::kOperationEnabled;
    quick_stop = quick_stop || s == State::kQuickStopActive;
    if (faulted < 0 && cia402::is_fault(s)) faulted = static_cast<int>(i);
    const double previous = feedback.position_rad[i];
    fb.position_rad[i] = cia402::from_counts(d.position, d.axis.counts_per_deg);
    if (profile_.objects.velocity_actual)
      fb.velocity_rad_s[i] = static_cast<double>(d.velocity) / d.axis.velocity_counts_per_dps * kRadPerDeg;
    else  // no velocity object: the change since the last feedback
      fb.velocity_rad_s[i] = dt > 0.0 ? (fb.position_rad[i] - previous) / dt : 0.0;
    moving = moving || std::abs(d.velocity) > kMovingCountsPerSecond ||
             (!profile_.objects.velocity_actual && fb.velocity_rad_s[i] != 0.0);
  }
  last_t_ = t;
  if (all_enabled) fb.status |= bits(StatusBit::kEnabled);
  if (moving) fb.status |= bits(StatusBit::kMoving);
  if (quick_stop) fb.status |= bits(StatusBit::kQuickStop);
  if (faulted >= 0) {
    const Drive& d = drives_[static_cast<std::size_t>(faulted)];
    fb.status |= bits(StatusBit::kFault);
    fb.fault = FaultCode::kDriveFault;
    fb.detail = FaultDetail{static_cast<std::int8_t>(faulted), d.axis.unit_id, d.error_code, nullptr,
                            cia402::to_string(cia402::decode_state(d.statusword))};
  } else if (timed_out_) {
    fb.status |= bits(StatusBit::kFault);
    fb.fault = FaultCode::kStateTimeout;
    fb.detail = timeout_detail_;
  }
  stats_.round_trip(Clock::now() - start);
  feedback = fb;
  return faulted >= 0 || timed_out_ || quick_stop ? IoResult::kHold : IoResult::kOk;
}

Expected<std::vector<Cia402DriveReport>> Cia402Device::probe() {
  struct Restore {
    Cia402Device& d;
    ~Restore() { d.timeouts_for_cycle(); }
  } restore{*this};
  timeouts_for_contact();
  if (auto c = link_->connect(); !c) return c.error();
  const cia402::ObjectMap& o = profile_.objects;
  std::vector<Cia402DriveReport> out;
  for (std::size_t i = 0; i < n_; ++i) {
    const Drive& d = drives_[i];
    const std::uint8_t unit = d.axis.unit_id;
    const char* axis = model_.axes[i].name.c_str();
    Cia402DriveReport r;
    r.unit = unit;
    auto sw = read_one(unit, o.statusword, "statusword", axis);
    if (!sw) return sw.error();
    r.statusword = *sw;
    r.state = cia402::decode_state(*sw);
    auto mode = read_one(unit, o.modes_of_operation_display, "modes_of_operation_display", axis);
    if (!mode) return mode.error();
    r.mode_display = static_cast<std::int16_t>(*mode);
    // Both halves in one request, so a moving axis cannot tear the value between two reads.
    std::array<std::uint16_t, 2> words{};
    if (auto ok = read_registers(unit, o.position_actual, words, "position_actual", axis); !ok) return ok.error();
    r.position_counts = codec::join_i32(codec::WordPair{words[0], words[1]}, profile_.word_order);
    r.position_deg = static_cast<double>(r.position_counts) / d.axis.counts_per_deg;
    auto err = read_one(unit, o.error_code, "error_code", axis);
    if (!err) return err.error();
    r.error_code = *err;
    out.push_back(r);
  }
  return out;
}

}  // namespace qservo::drivers
