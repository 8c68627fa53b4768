#include "qservo/protocol/cia402.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "qservo/base/units.hpp"

namespace qservo::cia402 {
namespace {

// Controlword patterns of CiA 402 (bits 7, 3, 2, 1, 0; x = either). Each is (mask, value).
constexpr bool is_shutdown(std::uint16_t cw) noexcept { return (cw & 0x87) == 0x06; }          // 0xx110
constexpr bool is_switch_on(std::uint16_t cw) noexcept { return (cw & 0x8F) == 0x07; }         // 00111
constexpr bool is_enable_operation(std::uint16_t cw) noexcept { return (cw & 0x8F) == 0x0F; }  // 01111
constexpr bool is_disable_voltage(std::uint16_t cw) noexcept { return (cw & 0x82) == 0x00; }   // 0xx0x
constexpr bool is_quick_stop(std::uint16_t cw) noexcept { return (cw & 0x86) == 0x02; }        // 0x01x

}  // namespace

const char* to_string(Command c) noexcept {
  switch (c) {
    case Command::kDisableVoltage: return "disable voltage";
    case Command::kQuickStop: return "quick stop";
    case Command::kShutdown: return "shutdown";
    case Command::kSwitchOn: return "switch on";
    case Command::kEnableOperation: return "enable operation";
    case Command::kFaultReset: return "fault reset";
  }
  return "unknown";
}

const char* to_string(State s) noexcept {
  switch (s) {
    case State::kNotReadyToSwitchOn: return "not ready to switch on";
    case State::kSwitchOnDisabled: return "switch on disabled";
    case State::kReadyToSwitchOn: return "ready to switch on";
    case State::kSwitchedOn: return "switched on";
    case State::kOperationEnabled: return "operation enabled";
    case State::kQuickStopActive: return "quick stop active";
    case State::kFaultReactionActive: return "fault reaction active";
    case State::kFault: return "fault";
    case State::kUnknown: return "unknown";
  }
  return "unknown";
}

const char* to_string(SequenceStatus s) noexcept {
  switch (s) {
    case SequenceStatus::kDone: return "done";
    case SequenceStatus::kInProgress: return "in progress";
    case SequenceStatus::kTimedOut: return "timed out";
    case SequenceStatus::kFault: return "fault";
  }
  return "unknown";
}

State decode_state(std::uint16_t sw) noexcept {
  switch (sw & 0x4F) {
    case 0x00: return State::kNotReadyToSwitchOn;
    case 0x40: return State::kSwitchOnDisabled;
    case 0x0F: return State::kFaultReactionActive;
    case 0x08: return State::kFault;
    default: break;
  }
  switch (sw & 0x6F) {
    case 0x21: return State::kReadyToSwitchOn;
    case 0x23: return State::kSwitchedOn;
    case 0x27: return State::kOperationEnabled;
    case 0x07: return State::kQuickStopActive;
    default: break;
  }
  return State::kUnknown;
}

std::uint16_t state_bits(State s) noexcept {
  switch (s) {
    case State::kNotReadyToSwitchOn: return 0x0000;
    case State::kSwitchOnDisabled: return 0x0040;
    case State::kReadyToSwitchOn: return 0x0021;
    case State::kSwitchedOn: return 0x0023 | kSwVoltageEnabled;
    case State::kOperationEnabled: return 0x0027 | kSwVoltageEnabled;
    case State::kQuickStopActive: return 0x0007 | kSwVoltageEnabled;
    case State::kFaultReactionActive: return 0x000F | kSwVoltageEnabled;
    case State::kFault: return 0x0008;
    case State::kUnknown: break;
  }
  return 0x0000;
}

State next_state(State s, std::uint16_t cw, std::uint16_t previous) noexcept {
  if (s == State::kFault) {
    // Transition 15: only a rising edge of bit 7 leaves the fault.
    const bool rising = (cw & kCwFaultResetBit) != 0 && (previous & kCwFaultResetBit) == 0;
    return rising ? State::kSwitchOnDisabled : State::kFault;
  }
  // The fault reaction, and the self-test after power-up, end by themselves.
  if (s == State::kFaultReactionActive || s == State::kNotReadyToSwitchOn || s == State::kUnknown) return s;
  if ((cw & kCwFaultResetBit) != 0) return s;  // a fault reset outside fault does nothing
  switch (s) {
    case State::kSwitchOnDisabled: return is_shutdown(cw) ? State::kReadyToSwitchOn : s;  // 2
    case State::kReadyToSwitchOn:
      if (is_disable_voltage(cw) || is_quick_stop(cw)) return State::kSwitchOnDisabled;  // 7
      if (is_switch_on(cw)) return State::kSwitchedOn;                                   // 3
      if (is_enable_operation(cw)) return State::kOperationEnabled;                      // 3 + 4
      return s;
    case State::kSwitchedOn:
      if (is_disable_voltage(cw) || is_quick_stop(cw)) return State::kSwitchOnDisabled;  // 10
      if (is_shutdown(cw)) return State::kReadyToSwitchOn;                               // 6
      if (is_enable_operation(cw)) return State::kOperationEnabled;                      // 4
      return s;
    case State::kOperationEnabled:
      if (is_disable_voltage(cw)) return State::kSwitchOnDisabled;  // 9
      if (is_quick_stop(cw)) return State::kQuickStopActive;        // 11
      if (is_shutdown(cw)) return State::kReadyToSwitchOn;          // 8
      if (is_switch_on(cw)) return State::kSwitchedOn;              // 5 (disable operation)
      return s;
    case State::kQuickStopActive:
      if (is_disable_voltage(cw)) return State::kSwitchOnDisabled;   // 12
      if (is_enable_operation(cw)) return State::kOperationEnabled;  // 16
      return s;
    default: return s;
  }
}

void DriveMachine::command(std::uint16_t controlword) noexcept {
  state_ = next_state(state_, controlword, controlword_);
  controlword_ = controlword;
}

void DriveMachine::fault() noexcept {
  if (!is_fault(state_)) state_ = State::kFaultReactionActive;
}

void DriveMachine::reaction_done() noexcept {
  if (state_ == State::kFaultReactionActive) state_ = State::kFault;
}

bool DriveMachine::powered() const noexcept {
  return state_ == State::kSwitchedOn || state_ == State::kOperationEnabled || state_ == State::kQuickStopActive ||
         state_ == State::kFaultReactionActive;
}

std::optional<Step> step_toward(State current, Goal goal) noexcept {
  switch (current) {
    case State::kFault:
    case State::kFaultReactionActive: return std::nullopt;  // only the operator's reset
    case State::kNotReadyToSwitchOn:
    case State::kUnknown:
    case State::kQuickStopActive: return Step{Command::kDisableVoltage, State::kSwitchOnDisabled};
    case State::kSwitchOnDisabled: return Step{Command::kShutdown, State::kReadyToSwitchOn};
    case State::kReadyToSwitchOn:
      if (goal == Goal::kShutdown) return std::nullopt;
      return Step{Command::kSwitchOn, State::kSwitchedOn};
    case State::kSwitchedOn:
      if (goal == Goal::kShutdown) return Step{Command::kShutdown, State::kReadyToSwitchOn};
      return Step{Command::kEnableOperation, State::kOperationEnabled};
    case State::kOperationEnabled:
      if (goal == Goal::kShutdown) return Step{Command::kShutdown, State::kReadyToSwitchOn};
      return std::nullopt;
  }
  return std::nullopt;
}

void Sequencer::begin(Goal goal, std::chrono::nanoseconds t) noexcept {
  goal_ = goal;
  stepping_ = false;
  since_ = t;
}

Sequencer::Result Sequencer::next(std::chrono::nanoseconds t, std::uint16_t statusword) noexcept {
  const State s = decode_state(statusword);
  Result r;
  r.reached = s;
  r.step = step_.command;
  if (is_fault(s)) {
    r.status = SequenceStatus::kFault;
    return r;
  }
  const std::optional<Step> want = step_toward(s, goal_);
  if (!want) {
    stepping_ = false;
    r.status = SequenceStatus::kDone;
    r.controlword = word(goal_ == Goal::kOperationEnabled ? Command::kEnableOperation : Command::kShutdown);
    return r;
  }
  // A new step restarts its own timer; a step repeated (not yet confirmed) runs on the old one.
  if (!stepping_ || want->command != step_.command) {
    step_ = *want;
    since_ = t;
    stepping_ = true;
  } else if (t - since_ > timeout_) {
    r.status = SequenceStatus::kTimedOut;
    r.step = step_.command;
    r.controlword = word(step_.command);
    return r;
  }
  r.status = SequenceStatus::kInProgress;
  r.step = step_.command;
  r.controlword = word(step_.command);
  return r;
}

namespace {

struct Object {
  const char* name;
  std::uint32_t address;
  std::uint32_t size;
};

std::string range_text(std::uint32_t a, std::uint32_t n) {
  return n == 1 ? std::to_string(a) : std::to_string(a) + ".." + std::to_string(a + n - 1);
}

}  // namespace

Error in_device_file(const Error& finding) {
  return finding.field.rfind("axes", 0) == 0 ? finding : finding.within("registers");
}

Expected<CycleLayout> layout(const Profile& p, std::size_t axes) {
  if (p.drives.size() != axes)
    return fail_at("axes", "the cia402 profile needs a unit_id and counts_per_deg on every axis (" +
                               std::to_string(p.drives.size()) + " of " + std::to_string(axes) + ")");
  for (std::size_t i = 0; i < axes; ++i) {
    const DriveAxis& d = p.drives[i];
    const std::string at = "axes[" + std::to_string(i) + "].";
    if (d.unit_id < 1 || d.unit_id > 247) return fail_at(at + "unit_id", "must be 1..247");
    for (std::size_t j = 0; j < i; ++j)
      if (p.drives[j].unit_id == d.unit_id)
        return fail_at(at + "unit_id", "unit id " + std::to_string(d.unit_id) + " is also axes[" + std::to_string(j) +
                                           "]'s: every drive on the line needs its own");
    if (!std::isfinite(d.counts_per_deg) || d.counts_per_deg == 0.0 || std::abs(d.counts_per_deg) > 1e7)
      return fail_at(at + "counts_per_deg", "must be finite, non-zero and at most 1e7 in size (negative reverses)");
    if (!std::isfinite(d.velocity_counts_per_dps) || d.velocity_counts_per_dps == 0.0 ||
        std::abs(d.velocity_counts_per_dps) > 1e7)
      return fail_at(at + "velocity_counts_per_dps", "must be finite, non-zero and at most 1e7 in size");
  }
  if (p.state_timeout.count() < 1 || p.state_timeout.count() > 10000)
    return fail_at("state_timeout_ms", "must be 1..10000 ms");

  const ObjectMap& o = p.objects;
  std::vector<Object> used = {{"controlword", o.controlword, 1},
                              {"statusword", o.statusword, 1},
                              {"error_code", o.error_code, 1},
                              {"modes_of_operation", o.modes_of_operation, 1},
                              {"modes_of_operation_display", o.modes_of_operation_display, 1},
                              {"position_actual", o.position_actual, 2},
                              {"target_position", o.target_position, 2}};
  if (o.velocity_actual) used.push_back({"velocity_actual", *o.velocity_actual, 2});
  if (o.velocity_offset) used.push_back({"velocity_offset", *o.velocity_offset, 2});
  if (o.interpolation_period) used.push_back({"interpolation_period", *o.interpolation_period, 1});
  for (std::size_t i = 0; i < used.size(); ++i) {
    const Object& a = used[i];
    if (a.address + a.size - 1 > 65535) return fail_at(std::string("objects.") + a.name, "runs past register 65535");
    for (std::size_t j = 0; j < i; ++j) {
      const Object& b = used[j];
      if (a.address < b.address + b.size && b.address < a.address + a.size)
        return fail_at(std::string("objects.") + a.name, "register " + range_text(a.address, a.size) + " overlaps " +
                                                             b.name + " (" + range_text(b.address, b.size) + ")");
    }
  }

  CycleLayout l;
  l.write = codec::Block{o.target_position, 2};
  if (o.velocity_offset) {
    if (*o.velocity_offset == o.target_position + 2u) {
      l.write.count = 4;
    } else if (*o.velocity_offset + 2u == o.target_position) {
      l.write = codec::Block{*o.velocity_offset, 4};
    } else {
      return fail_at("objects.velocity_offset",
                     "must be next to target_position (register " + std::to_string(o.target_position - 2) + " or " +
                         std::to_string(o.target_position + 2) +
                         "): the cycle writes them in one request; leave it out for no velocity feedforward");
    }
  }
  std::uint32_t lo = o.statusword;
  std::uint32_t hi = o.statusword + 1u;  // one past the end
  std::uint32_t words = 1;
  auto take = [&](std::uint32_t a, std::uint32_t n) {
    lo = std::min(lo, a);
    hi = std::max(hi, a + n);
    words += n;
  };
  take(o.position_actual, 2);
  if (o.velocity_actual) take(*o.velocity_actual, 2);
  if (hi - lo > codec::kMaxReadRegisters)
    return fail_at("objects", "the cycle reads statusword, position_actual" +
                                  std::string(o.velocity_actual ? " and velocity_actual" : "") +
                                  " in one request, but registers " + range_text(lo, hi - lo) + " are " +
                                  std::to_string(hi - lo) + ", more than 125: map them closer together");
  l.read = codec::Block{static_cast<std::uint16_t>(lo), static_cast<std::uint16_t>(hi - lo)};
  l.fc23 = p.fc23 && words == hi - lo;
  return l;
}

codec::WireCycle drive_cycle(const CycleLayout& l, const codec::CharFormat& f) noexcept {
  if (l.fc23)
    return codec::exchange(codec::fc23_request_bytes(l.write.count), codec::fc23_reply_bytes(l.read.count), f);
  const codec::WireCycle w = codec::exchange(codec::fc16_request_bytes(l.write.count), codec::fc16_reply_bytes(), f);
  const codec::WireCycle r = codec::exchange(codec::fc03_request_bytes(), codec::fc03_reply_bytes(l.read.count), f);
  return codec::WireCycle{w.request_bytes + r.request_bytes, w.reply_bytes + r.reply_bytes, w.time_s + r.time_s};
}

double wire_limit_hz(const CycleLayout& l, std::size_t drives, const codec::CharFormat& f) noexcept {
  const double t = drive_cycle(l, f).time_s * static_cast<double>(drives);
  return t > 0.0 ? 1.0 / t : 0.0;
}

Expected<double> check_rate(const CycleLayout& l, std::size_t drives, const TransportSpec& transport, double rate_hz) {
  if (transport.kind != TransportKind::kModbusRtu) return rate_hz;
  const codec::CharFormat f = codec::char_format(transport);
  const double limit = wire_limit_hz(l, drives, f);
  if (rate_hz <= limit) return rate_hz;
  const codec::WireCycle c = drive_cycle(l, f);
  char text[320];
  // Rounded down, so the figure given is always a rate the line carries.
  std::snprintf(text, sizeof text,
                "%g Hz is above the wire limit of %.1f Hz (%zu CiA 402 drives on one line at %u %u%c%u, each cycle "
                "%s per drive: %zu bytes out, %zu back, %.2f ms with the gaps)",
                rate_hz, std::floor(limit * 10.0) / 10.0, drives, transport.baud,
                static_cast<unsigned>(transport.data_bits), transport.parity,
                static_cast<unsigned>(transport.stop_bits), l.fc23 ? "one FC23" : "FC16 + FC03", c.request_bytes,
                c.reply_bytes, c.time_s * 1e3);
  return fail_at("rate_hz", text);
}

std::int32_t to_counts(double rad, double counts_per_deg) noexcept {
  const double c = std::round(rad * kDegPerRad * counts_per_deg);
  if (!(c > static_cast<double>(std::numeric_limits<std::int32_t>::min())))
    return std::numeric_limits<std::int32_t>::min();
  if (!(c < static_cast<double>(std::numeric_limits<std::int32_t>::max())))
    return std::numeric_limits<std::int32_t>::max();
  return static_cast<std::int32_t>(c);
}

double from_counts(std::int32_t counts, double counts_per_deg) noexcept {
  return static_cast<double>(counts) / counts_per_deg * kRadPerDeg;
}

}  // namespace qservo::cia402
