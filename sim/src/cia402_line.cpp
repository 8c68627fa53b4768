#include "qservo/sim/cia402_line.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "qservo/base/units.hpp"
#include "qservo/protocol/register_codec.hpp"
#include "qservo/sim/drive.hpp"  // kLimitTolerance: the same travel tolerance as the generic drive

namespace qservo::sim {
namespace {
using cia402::State;

// Below this speed an axis is at rest (the fault reaction ends, target reached) [rad/s]
// (10 mdeg/s, as the generic drive's moving bit).
constexpr double kRestSpeed = 0.01 * kRadPerDeg;
// Target reached within one count, and never finer than 1 mdeg [rad].
constexpr double kMinTargetWindow = 0.001 * kRadPerDeg;

std::int32_t saturate(double v) noexcept {
  const double r = std::round(v);
  if (!(r > static_cast<double>(std::numeric_limits<std::int32_t>::min())))
    return std::numeric_limits<std::int32_t>::min();
  if (!(r < static_cast<double>(std::numeric_limits<std::int32_t>::max())))
    return std::numeric_limits<std::int32_t>::max();
  return static_cast<std::int32_t>(r);
}

bool is_read(const ModbusRequest& r) noexcept { return r.read.count > 0; }

}  // namespace

const char* to_string(Cia402Error e) noexcept {
  switch (e) {
    case Cia402Error::kNone: return "no error";
    case Cia402Error::kDriveFault: return "drive fault (injected over-current)";
    case Cia402Error::kFollowingError: return "following error";
    case Cia402Error::kTravelLimit: return "travel limit";
  }
  return "unknown error";
}

Expected<std::unique_ptr<Cia402Line>> Cia402Line::create(const DeviceModel& model, const SimParams& params,
                                                         const cia402::Profile& profile, const FaultPlan& faults,
                                                         DeviceTime start) {
  const std::size_t n = model.axes.size();
  if (n == 0 || n > kMaxDeviceAxes)
    return fail_at("axes", "the simulated line supports 1.." + std::to_string(kMaxDeviceAxes) + " drives");
  auto p = validate(params, model);
  if (!p) return p.error();
  auto f = validate(faults);
  if (!f) return f.error();
  auto layout = cia402::layout(profile, n);
  if (!layout) return layout.error().within("registers");
  bool fault_unit_found = faults.fault_unit == 0;
  for (const cia402::DriveAxis& d : profile.drives)
    fault_unit_found = fault_unit_found || d.unit_id == faults.fault_unit;
  if (!fault_unit_found)
    return fail_at("fault_unit", "unit " + std::to_string(faults.fault_unit) + " is not one of the line's drives");

  std::unique_ptr<Cia402Line> line(new Cia402Line());
  line->profile_ = profile;
  line->following_window_rad_ = p->following_error_deg * kRadPerDeg;
  line->step_ = std::chrono::duration_cast<DeviceTime>(p->step);
  line->now_ = start;
  line->injector_ = FaultInjector(*f);

  // The address table: every object's registers, and the read span's gaps.
  const cia402::ObjectMap& o = profile.objects;
  struct Placed {
    std::optional<std::uint16_t> address;
    Slot slot;
    std::uint8_t width;
  };
  const std::array<Placed, 10> objects{{
      {o.controlword, Slot::kControlword, 1},
      {o.modes_of_operation, Slot::kModes, 1},
      {o.target_position, Slot::kTargetPosition, 2},
      {o.velocity_offset, Slot::kVelocityOffset, 2},
      {o.interpolation_period, Slot::kInterpolationPeriod, 1},
      {o.statusword, Slot::kStatusword, 1},
      {o.error_code, Slot::kErrorCode, 1},
      {o.modes_of_operation_display, Slot::kModesDisplay, 1},
      {o.position_actual, Slot::kPositionActual, 2},
      {o.velocity_actual, Slot::kVelocityActual, 2},
  }};
  std::uint32_t lo = layout->read.start;
  std::uint32_t hi = layout->read.end();
  for (const Placed& pl : objects)
    if (pl.address) {
      lo = std::min<std::uint32_t>(lo, *pl.address);
      hi = std::max<std::uint32_t>(hi, std::uint32_t{*pl.address} + pl.width);
    }
  line->first_ = lo;
  line->cells_.assign(hi - lo, Cell{});
  for (std::uint32_t a = layout->read.start; a < layout->read.end(); ++a) line->cells_[a - lo] = Cell{Slot::kGap, 0};
  for (const Placed& pl : objects)
    if (pl.address)
      for (std::uint8_t w = 0; w < pl.width; ++w) line->cells_[*pl.address + w - lo] = Cell{pl.slot, w};

  line->units_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    Unit& u = line->units_[i];
    const AxisSpec& a = model.axes[i];
    u.cfg = profile.drives[i];
    u.name = a.name;
    u.dyn = AxisDynamics(a, *p, p->start_rad[i]);
    u.travel = Travel{a.min_rad, a.max_rad, a.continuous};
    // The target starts at the measured position, so enabling before the first write holds.
    u.target = cia402::to_counts(p->start_rad[i], u.cfg.counts_per_deg);
    line->update_feedback(u);
  }
  return line;
}

std::optional<std::size_t> Cia402Line::index_of(std::uint8_t unit) const noexcept {
  for (std::size_t i = 0; i < units_.size(); ++i)
    if (units_[i].cfg.unit_id == unit) return i;
  return std::nullopt;
}

std::optional<std::uint8_t> Cia402Line::sole_unit() const noexcept {
  if (units_.size() == 1) return units_[0].cfg.unit_id;
  return std::nullopt;
}

const Cia402Line::Cell* Cia402Line::cell(std::uint32_t address) const noexcept {
  if (address < first_ || address - first_ >= cells_.size()) return nullptr;
  return &cells_[address - first_];
}

ModbusException Cia402Line::check(const ModbusRequest& r) const noexcept {
  for (std::uint32_t a = r.read.start; a < r.read.end(); ++a) {
    const Cell* c = cell(a);
    if (!c || c->slot == Slot::kNone) return ModbusException::kIllegalDataAddress;
  }
  for (std::uint32_t a = r.write.start; a < r.write.end(); ++a) {
    const Cell* c = cell(a);
    if (!c) return ModbusException::kIllegalDataAddress;
    switch (c->slot) {
      case Slot::kControlword:
      case Slot::kModes:
      case Slot::kTargetPosition:
      case Slot::kVelocityOffset:
      case Slot::kInterpolationPeriod: break;
      default: return ModbusException::kIllegalDataAddress;  // read-only, a gap or nothing
    }
  }
  return ModbusException::kNone;
}

void Cia402Line::write(Unit& u, const ModbusRequest& r) noexcept {
  const WordOrder order = profile_.word_order;
  // Words of a 32-bit object land one by one (a host may write either half alone); the
  // controlword acts once per request, after every register of it is in place, so an FC16 that
  // writes the target and the controlword together moves toward the new target.
  std::optional<std::uint16_t> controlword;
  for (std::uint32_t i = 0; i < r.write.count; ++i) {
    const Cell& c = *cell(r.write.start + i);
    const std::uint16_t v = r.value(i);
    const auto set_word = [&](std::int32_t& object) {
      codec::WordPair w = codec::split_i32(object, order);
      (c.word == 0 ? w.first : w.second) = v;
      object = codec::join_i32(w, order);
    };
    switch (c.slot) {
      case Slot::kControlword: controlword = v; break;
      case Slot::kModes:
        u.modes = v;
        u.display = v;  // the mode switches at once: no drive here refuses CSP
        break;
      case Slot::kTargetPosition:
        if (c.word == 0) {  // once per 32-bit write: when the target came, and the interval
          if (u.target_at.count() >= 0) u.sync_period = now_ - u.target_at;
          u.target_at = now_;
        }
        set_word(u.target);
        break;
      case Slot::kVelocityOffset: set_word(u.vel_offset); break;
      case Slot::kInterpolationPeriod: u.interpolation_period = v; break;
      default: break;  // check() refused the rest
    }
  }
  if (controlword) {
    const State before = u.machine.state();
    u.machine.command(*controlword);
    if (u.machine.state() != before) {
      // A fault reset clears the latched code; leaving the power stage off loses the braking.
      if (before == State::kFault) u.error_code = 0;
      change(u, before);
    }
  }
  update_feedback(u);
}

std::uint16_t Cia402Line::read(const Unit& u, std::uint32_t address) const noexcept {
  const Cell& c = *cell(address);
  const auto word_of = [&](std::int32_t object) {
    const codec::WordPair w = codec::split_i32(object, profile_.word_order);
    return c.word == 0 ? w.first : w.second;
  };
  switch (c.slot) {
    case Slot::kNone:
    case Slot::kGap: return 0;
    case Slot::kControlword: return u.machine.last_controlword();
    case Slot::kModes: return u.modes;
    case Slot::kTargetPosition: return word_of(u.target);
    case Slot::kVelocityOffset: return word_of(u.vel_offset);
    case Slot::kInterpolationPeriod: return u.interpolation_period;
    case Slot::kStatusword: return statusword(static_cast<std::size_t>(&u - units_.data()));
    case Slot::kErrorCode: return u.error_code;
    case Slot::kModesDisplay: return u.display;
    case Slot::kPositionActual: return word_of(u.position_fb);
    case Slot::kVelocityActual: return word_of(u.velocity_fb);
  }
  return 0;
}

Answer Cia402Line::execute(std::uint8_t unit, std::span<const std::uint8_t> pdu, DeviceTime t,
                           std::span<std::uint8_t> reply) noexcept {
  const ParsedRequest p = parse_request(pdu);
  ModbusException ex = p.error;
  if (ex == ModbusException::kNone) ex = check(p.request);
  advance(t);
  const std::optional<std::size_t> at = unit == 0 ? std::nullopt : index_of(unit);
  if (unit != 0 && !at) {  // the wire routes only served units here; never answer for another
    ex = ModbusException::kGatewayTargetFailed;
  } else if (ex == ModbusException::kNone) {
    if (unit == 0)
      for (Unit& u : units_) write(u, p.request);
    else
      write(units_[*at], p.request);
  }
  if (unit == 0) return Answer{AnswerKind::kNoAnswer, 0, ex};
  if (ex != ModbusException::kNone)
    return Answer{AnswerKind::kReply, render_exception(p.request.function, ex, reply), ex};
  std::array<std::uint16_t, codec::kMaxReadRegisters> values{};
  const Unit& u = units_[*at];
  if (is_read(p.request))
    for (std::uint32_t i = 0; i < p.request.read.count; ++i) values[i] = read(u, p.request.read.start + i);
  return Answer{AnswerKind::kReply,
                render_reply(p.request, std::span<const std::uint16_t>(values.data(), p.request.read.count), reply),
                ModbusException::kNone};
}

void Cia402Line::advance(DeviceTime t) noexcept { injector_.advance_target(*this, t); }

void Cia402Line::advance_to(DeviceTime t) noexcept {
  if (step_.count() <= 0) return;
  const double dt = std::chrono::duration<double>(step_).count();
  while (now_ + step_ <= t) {
    now_ += step_;
    for (Unit& u : units_) step(u, dt);
  }
}

bool Cia402Line::powered(const Unit& u) noexcept {
  if (u.machine.state() == State::kFaultReactionActive) return u.reaction_powered;
  return u.machine.powered();
}

void Cia402Line::change(Unit& u, State from) noexcept {
  const Cia402Transition tr{u.cfg.unit_id, static_cast<std::uint8_t>(&u - units_.data()), from, u.machine.state(),
                            u.error_code};
  if (ring_count_ == ring_.size()) {
    ++dropped_;  // keep the oldest: the log shows the sequence's start in order
    return;
  }
  ring_[(ring_head_ + ring_count_) % ring_.size()] = tr;
  ++ring_count_;
}

void Cia402Line::trip(Unit& u, Cia402Error e) noexcept {
  if (cia402::is_fault(u.machine.state())) return;  // the first cause is the one worth reporting
  const State before = u.machine.state();
  u.reaction_powered = powered(u);
  u.error_code = static_cast<std::uint16_t>(e);
  u.machine.fault();
  change(u, before);
}

void Cia402Line::raise_drive_fault(std::uint8_t unit) noexcept {
  for (Unit& u : units_)
    if (unit == 0 || u.cfg.unit_id == unit) {
      trip(u, Cia402Error::kDriveFault);
      update_feedback(u);
    }
}

void Cia402Line::step(Unit& u, double dt) noexcept {
  const State s = u.machine.state();
  const bool csp = s == State::kOperationEnabled && static_cast<std::int16_t>(u.display) == cia402::kModeCsp;
  const double target_rad = cia402::from_counts(u.target, u.cfg.counts_per_deg);
  const double vel_rad_s = static_cast<double>(u.vel_offset) / u.cfg.velocity_counts_per_dps * kRadPerDeg;
  const Travel& tr = u.travel;
  // A target beyond a travel limit is refused as a drive's software limit does: stop and
  // report, rather than silently clamping what the host asked for. Half a count of slack: a
  // target exactly at a limit arrives rounded to the count grid.
  const double half_count = 0.5 / std::abs(u.cfg.counts_per_deg) * kRadPerDeg;
  if (csp && !tr.continuous && (target_rad < tr.min_rad - half_count || target_rad > tr.max_rad + half_count))
    trip(u, Cia402Error::kTravelLimit);

  AxisMode mode = AxisMode::kOff;
  if (powered(u)) mode = u.machine.state() == State::kOperationEnabled && csp ? AxisMode::kFollow : AxisMode::kStop;
  // CSP: the drive interpolates between the host's cyclic targets, carrying the last one along
  // its velocity offset for one interpolation period (0x60C2 when written, else the interval
  // it measured between targets, at most kMaxCspInterpolation); then it holds the last target.
  double target = target_rad;
  if (csp && u.target_at.count() >= 0) {
    const DeviceTime window = std::min<DeviceTime>(
        u.interpolation_period > 0 ? std::chrono::milliseconds(u.interpolation_period) : u.sync_period,
        kMaxCspInterpolation);
    target += vel_rad_s * std::chrono::duration<double>(std::min(now_ - u.target_at, window)).count();
  }
  double target_vel = vel_rad_s;
  if (!tr.continuous && (target <= tr.min_rad || target >= tr.max_rad)) {
    target = std::clamp(target, tr.min_rad, tr.max_rad);
    target_vel = 0.0;
  }
  u.dyn.step(mode, target, target_vel, dt);
  if (!tr.continuous &&
      (u.dyn.position_rad() < tr.min_rad - kLimitTolerance || u.dyn.position_rad() > tr.max_rad + kLimitTolerance))
    trip(u, Cia402Error::kTravelLimit);
  if (powered(u) && following_window_rad_ > 0.0 && std::abs(u.dyn.following_error_rad()) > following_window_rad_)
    trip(u, Cia402Error::kFollowingError);
  // The fault reaction ends once the axis is at rest (transition 14); the power stage goes off.
  if (u.machine.state() == State::kFaultReactionActive &&
      (!u.reaction_powered || (u.dyn.demand_vel_rad_s() == 0.0 && std::abs(u.dyn.velocity_rad_s()) < kRestSpeed))) {
    u.machine.reaction_done();
    u.reaction_powered = false;
    change(u, State::kFaultReactionActive);
  }
  update_feedback(u);
}

void Cia402Line::update_feedback(Unit& u) noexcept {
  if (frozen_) return;
  u.position_fb = cia402::to_counts(u.dyn.position_rad(), u.cfg.counts_per_deg);
  u.velocity_fb = saturate(u.dyn.velocity_rad_s() * kDegPerRad * u.cfg.velocity_counts_per_dps);
}

bool Cia402Line::at_target(const Unit& u) const noexcept {
  if (u.machine.state() != State::kOperationEnabled) return false;
  const double window = std::max(kMinTargetWindow, 1.0 / std::abs(u.cfg.counts_per_deg) * kRadPerDeg);
  const double target = cia402::from_counts(u.target, u.cfg.counts_per_deg);
  return std::abs(u.dyn.position_rad() - target) <= window && std::abs(u.dyn.velocity_rad_s()) < kRestSpeed;
}

std::uint16_t Cia402Line::statusword(std::size_t axis) const noexcept {
  const Unit& u = units_[axis];
  std::uint16_t sw = cia402::state_bits(u.machine.state());
  if (at_target(u)) sw |= cia402::kSwTargetReached;
  if (cia402::is_fault(u.machine.state()) && u.error_code == static_cast<std::uint16_t>(Cia402Error::kFollowingError))
    sw |= cia402::kSwFollowingError;
  return sw;
}

DeviceFeedback Cia402Line::feedback() const noexcept {
  DeviceFeedback fb;
  fb.axis_count = static_cast<std::uint16_t>(units_.size());
  for (std::size_t i = 0; i < units_.size(); ++i) {
    const Unit& u = units_[i];
    fb.position_rad[i] = cia402::from_counts(u.position_fb, u.cfg.counts_per_deg);
    fb.velocity_rad_s[i] = static_cast<double>(u.velocity_fb) / u.cfg.velocity_counts_per_dps * kRadPerDeg;
    if (u.error_code != 0 && fb.detail.unit == 0) {
      fb.fault = FaultCode::kDriveFault;
      fb.detail.axis = static_cast<std::int8_t>(i);
      fb.detail.unit = u.cfg.unit_id;
      fb.detail.code = u.error_code;
    }
  }
  return fb;
}

std::size_t Cia402Line::take_transitions(std::span<Cia402Transition> out) noexcept {
  std::size_t n = 0;
  while (ring_count_ > 0 && n < out.size()) {
    out[n++] = ring_[ring_head_];
    ring_head_ = (ring_head_ + 1) % ring_.size();
    --ring_count_;
  }
  return n;
}

void Cia402Line::report() {
  std::array<Cia402Transition, 32> batch{};
  for (std::size_t n = take_transitions(batch); n > 0; n = take_transitions(batch))
    for (std::size_t i = 0; i < n; ++i) {
      const Cia402Transition& t = batch[i];
      const std::string& name = units_[t.axis].name;
      if (t.to == State::kFaultReactionActive)
        spdlog::warn("unit {} ({}): {} -> {}: error 0x{:04X} ({})", t.unit, name, cia402::to_string(t.from),
                     cia402::to_string(t.to), t.error_code, to_string(static_cast<Cia402Error>(t.error_code)));
      else
        spdlog::info("unit {} ({}): {} -> {}", t.unit, name, cia402::to_string(t.from), cia402::to_string(t.to));
    }
  if (dropped_ != logged_dropped_) {
    spdlog::warn("{} drive state changes not logged (too many at once)", dropped_ - logged_dropped_);
    logged_dropped_ = dropped_;
  }
  if (frozen_ && !logged_frozen_) spdlog::warn("fault injection: feedback frozen");
  logged_frozen_ = frozen_;
}

}  // namespace qservo::sim
