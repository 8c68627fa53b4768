#include "qservo/runtime/control_loop.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>

namespace qservo::runtime {

const char* to_string(LoopState s) noexcept {
  switch (s) {
    case LoopState::kIdle: return "idle";
    case LoopState::kApproaching: return "approaching";
    case LoopState::kPlaying: return "playing";
    case LoopState::kPaused: return "paused";
    case LoopState::kStopping: return "stopping";
    case LoopState::kHolding: return "holding";
    case LoopState::kFault: return "fault";
    case LoopState::kJogging: return "jogging";
  }
  return "unknown";
}

const char* to_string(FaultCause c) noexcept {
  switch (c) {
    case FaultCause::kNone: return "none";
    case FaultCause::kDeviceFault: return "device fault";
    case FaultCause::kQuickStop: return "device quick stop";
    case FaultCause::kNoReply: return "no reply";
    case FaultCause::kLinkLost: return "link lost";
    case FaultCause::kNotEnabled: return "drive not enabled";
  }
  return "unknown";
}

const char* to_string(LinkState s) noexcept {
  switch (s) {
    case LinkState::kOk: return "ok";
    case LinkState::kDegraded: return "degraded";
    case LinkState::kLost: return "lost";
  }
  return "unknown";
}

const char* to_string(PlayResult r) noexcept {
  switch (r) {
    case PlayResult::kNone: return "none";
    case PlayResult::kCompleted: return "completed";
    case PlayResult::kStopped: return "stopped";
    case PlayResult::kFault: return "fault";
  }
  return "unknown";
}

const char* to_string(CommandKind k) noexcept {
  switch (k) {
    case CommandKind::kLoad: return "load";
    case CommandKind::kStart: return "start";
    case CommandKind::kPause: return "pause";
    case CommandKind::kResume: return "resume";
    case CommandKind::kStop: return "stop";
    case CommandKind::kGoto: return "goto";
    case CommandKind::kReset: return "reset";
    case CommandKind::kShutdown: return "shutdown";
    case CommandKind::kSetStartAt: return "set start";
    case CommandKind::kJog: return "jog";
  }
  return "unknown";
}

const char* to_string(CommandOutcome o) noexcept {
  switch (o) {
    case CommandOutcome::kAccepted: return "accepted";
    case CommandOutcome::kNoProgram: return "no program loaded";
    case CommandOutcome::kFaulted: return "in fault: reset first";
    case CommandOutcome::kNotPlaying: return "not playing";
    case CommandOutcome::kNotPaused: return "not paused";
    case CommandOutcome::kBadTarget: return "target outside travel or not finite";
    case CommandOutcome::kNotFaulted: return "no fault to reset";
    case CommandOutcome::kShuttingDown: return "shutting down";
    case CommandOutcome::kMoving: return "moving: stop first";
    case CommandOutcome::kBadJog: return "jog velocity or timeout not finite";
    case CommandOutcome::kNoReply: return "the device does not answer (no valid reply within link_timeout_ms)";
  }
  return "unknown";
}

DeviceTime SteadyClock::now() const noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return DeviceTime{static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec};
}

namespace {
/// Whether a command sets the device moving from where it is (a released jog only stops one).
bool starts_motion(const LoopCommand& c) noexcept {
  if (c.kind == CommandKind::kStart || c.kind == CommandKind::kGoto) return true;
  if (c.kind != CommandKind::kJog) return false;
  for (const double v : c.jog)
    if (v != 0.0) return true;
  return false;
}

// Below this measured speed an axis counts as at rest before it is disabled (0.1 deg/s).
constexpr double kRestVelocity_rad_s = 0.1 * 3.14159265358979323846 / 180.0;
constexpr double kSettleTimeout_s = 2.0;

FollowerConfig follower_config(const LoopConfig& c) {
  return FollowerConfig{c.period_s, c.singular_zone_rad, c.base_limit_scale, c.hold_tolerance_rad};
}
}  // namespace

ControlLoop::ControlLoop(Device& device, const KinematicChain& chain, const LoopConfig& config,
                         const MonotonicClock& clock)
    : device_(&device),
      chain_(&chain),
      config_(config),
      clock_(&clock),
      limits_(chain.limits()),
      n_(chain.axis_count()),
      limiter_(chain.limits(), config.period_s),
      follower_(chain, follower_config(config)) {}

double ControlLoop::seconds(DeviceTime t) const noexcept { return static_cast<double>((t - epoch_).count()) * 1e-9; }

JointState ControlLoop::measured_state() const noexcept {
  JointState s{JointVector::Zero(n_), JointVector::Zero(n_)};
  for (Eigen::Index i = 0; i < n_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    s.position_rad[i] = feedback_.position_rad[k];
    s.velocity_rad_s[i] = feedback_.velocity_rad_s[k];
  }
  return s;
}

void ControlLoop::cycle(DeviceTime t, DeviceTime wake, std::uint64_t skipped) noexcept {
  if (!started_) {
    started_ = true;
    epoch_ = t;
  }
  deadline_misses_ += skipped;
  const double period = config_.period_s;
  const DeviceTime late =
      wake - t + DeviceTime{static_cast<std::int64_t>(std::llround(static_cast<double>(skipped) * period * 1e9))};

  // 1. The exchange carries the setpoint planned last cycle.
  command_.heartbeat = ++heartbeat_;
  std::uint16_t control = enable_ ? bits(ControlBit::kEnable) : 0;
  if (reset_pulse_) control = bits(ControlBit::kFaultReset);  // enable low: the drive needs a fresh edge
  command_.control = control;
  const DeviceTime before = clock_->now();
  IoResult io = IoResult::kLost;
  DeviceFeedback fb{};
  if (!link_down_.load(std::memory_order_acquire)) io = device_->exchange(wake, command_, fb);
  const DeviceTime after = clock_->now();
  const double exchange_s = static_cast<double>((after - before).count()) * 1e-9;
  if (io == IoResult::kOk || io == IoResult::kHold) {
    feedback_ = fb;
    have_feedback_ = true;
    latency_s_ = latency_s_ == 0.0 ? exchange_s : 0.9 * latency_s_ + 0.1 * exchange_s;
  }
  const bool sent_reset = reset_pulse_;
  reset_pulse_ = false;
  if (disable_then_finish_ && (io != IoResult::kMissed || ++disable_tries_ >= config_.disable_attempts)) {
    // A device that stopped answering cannot confirm the disable: resent for a while, then
    // given up on, so a shutdown always ends (and says so).
    if (io == IoResult::kMissed) disable_unconfirmed_.store(true, std::memory_order_release);
    finished_.store(true, std::memory_order_release);
    disable_then_finish_ = false;
  }
  const double wake_s = seconds(wake);
  take_feedback(io, wake_s);
  if (sent_reset && state_ == LoopState::kFault && (io == IoResult::kOk)) {
    // The drive took the reset and reports no fault: back to idle (disabled).
    state_ = LoopState::kIdle;
    cause_ = FaultCause::kNone;
  }

  // The tracking sample: the planned orientation of the setpoint just applied against the
  // orientation the device measured after applying it.
  CycleRecord r;
  // The feedback was sampled at the exchange (about half its round trip after the wake-up),
  // which is later than the setpoint's planned effect time when the loop woke late: compare
  // with the plan at the measurement time, not with the setpoint's own sample.
  r.playing_sample = command_is_play_ && io == IoResult::kOk && command_plan_ != nullptr;
  if (r.playing_sample) {
    JointVector x = JointVector::Zero(n_);
    for (Eigen::Index i = 0; i < n_; ++i) x[i] = feedback_.position_rad[static_cast<std::size_t>(i)];
    const double measured_s = seconds(wake) + 0.5 * exchange_s;
    const double tau =
        std::clamp(command_tau_s_ + command_rate_ * (measured_s - command_effect_s_), 0.0, command_plan_->duration_s);
    r.pointing_error_rad = chain_->pointing_error(x, command_plan_->trajectory->sample_velocity(tau).q);
  }
  for (Eigen::Index i = 0; i < n_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    r.command_rad[k] = command_.position_rad[k];
    r.feedback_rad[k] = feedback_.position_rad[k];
    r.feedback_rad_s[k] = feedback_.velocity_rad_s[k];
  }
  if (io == IoResult::kOk || io == IoResult::kHold) measured_ns_ = (before + (after - before) / 2).count();
  r.measured_ns = measured_ns_;

  // 2 and 3: commands, then the next setpoint for when it takes effect.
  const DeviceTime compute_start = clock_->now();
  // Planned on the slot grid (t is the slot, not the jittery wake-up): the setpoints are the
  // plan's own samples, and the drive interpolates between them with the feedforward.
  const double effect_s = seconds(t) + period + 0.5 * latency_s_;
  // Moves (approach, goto, stop) are sampled on the slot grid itself: the latency estimate
  // follows the exchange times, which jump by a millisecond and more on a busy link, and a
  // move at a_max sampled at jittering times asks for steps beyond a_max that the limiter
  // then cuts, so the setpoints drift off the move and overshoot its end.
  grid_s_ = seconds(t) + period;
  skipped_ = skipped;
  if (skipped > 0 && limiter_live_) {
    // The drive went on along the last setpoint's feedforward through the skipped slots
    // (it extrapolates): continue from there, so the next setpoint is for now, limited
    // against where the device really is, neither a burst to catch up nor a step back.
    JointState s = limiter_.state();
    for (Eigen::Index i = 0; i < n_; ++i)
      s.position_rad[i] += command_.velocity_rad_s[static_cast<std::size_t>(i)] * static_cast<double>(skipped) * period;
    limiter_.reset(s);
  }
  LoopCommand c;
  while (commands_.pop(c)) handle(c, effect_s);
  plan_next(effect_s);
  const DeviceTime compute_end = clock_->now();

  // 4. The record.
  r.cycle = cycle_++;
  r.t_s = seconds(t);
  r.state = state_;
  r.io = io;
  r.link_state = link_state(wake_s);
  r.cause = cause_;
  r.device_fault = have_feedback_ ? feedback_.fault : FaultCode::kNone;
  if (have_feedback_) r.fault_detail = feedback_.detail;
  r.last_result = last_result_;
  r.axis_count = static_cast<std::uint8_t>(n_);
  r.feedback_valid = have_feedback_;
  r.waiting_for_start = waiting_;
  const PlayPlan* shown = playing_ != nullptr ? playing_ : plan_;
  r.plan_id = shown != nullptr ? shown->id : 0;
  if (playing_ != nullptr && (state_ == LoopState::kPlaying || state_ == LoopState::kPaused)) {
    r.program_t_s = tau_s_;
    r.keyframe = playing_->keyframe_at(tau_s_);
  }
  r.program_duration_s = shown != nullptr ? shown->duration_s : 0.0;
  r.late_us = static_cast<double>(late.count()) * 1e-3;
  r.exchange_us = exchange_s * 1e6;
  r.compute_us = static_cast<double>((compute_end - compute_start).count()) * 1e-3;
  r.deadline_misses = deadline_misses_;
  r.missed_replies = missed_replies_;
  r.dropped_records = dropped_records_;
  r.start_error_s = start_error_s_;
  r.has_start_error = has_start_error_;
  r.finished = finished();
  if (!records_.push(r)) ++dropped_records_;
}

void ControlLoop::take_feedback(IoResult io, double now_s) noexcept {
  switch (io) {
    case IoResult::kOk:
      silent_s_ = 0.0;
      if (enable_ && state_ != LoopState::kFault) {
        ++enabled_for_;
        if (enabled_for_ > config_.enable_grace_cycles && !feedback_.has(StatusBit::kEnabled))
          enter_fault(FaultCause::kNotEnabled);
      }
      break;
    case IoResult::kHold:
      silent_s_ = 0.0;
      if (reset_pulse_) break;
      enter_fault(feedback_.state() == DriveState::kQuickStop ? FaultCause::kQuickStop : FaultCause::kDeviceFault);
      break;
    case IoResult::kMissed:
      // Counted, never acted on alone: the plan goes on (the drive extrapolates or holds its
      // last target) until the silence outlasts link_timeout_s. At rest nothing is at stake:
      // the silence is reported (link_state) and a new motion refused, not a fault.
      ++missed_replies_;
      last_miss_s_ = now_s;
      silent_s_ += config_.period_s;
      if (link_silent() && state_ != LoopState::kIdle && state_ != LoopState::kHolding)
        enter_fault(FaultCause::kNoReply);
      break;
    case IoResult::kLost:
      ++missed_replies_;
      last_miss_s_ = now_s;
      link_down_.store(true, std::memory_order_release);
      enter_fault(FaultCause::kLinkLost);
      break;
  }
}

void ControlLoop::enter_fault(FaultCause cause) noexcept {
  if (state_ == LoopState::kFault) {
    // A lost link outranks what was reported before it (it is what the operator must fix).
    if (cause == FaultCause::kLinkLost) cause_ = cause;
    return;
  }
  if (state_ == LoopState::kIdle && cause == FaultCause::kNoReply) {
    // Nothing moves in idle; still report it, a start would fail.
  }
  if (playing_ != nullptr &&
      (state_ == LoopState::kPlaying || state_ == LoopState::kPaused || state_ == LoopState::kApproaching))
    end_play(PlayResult::kFault);
  state_ = LoopState::kFault;
  cause_ = cause;
  waiting_ = false;
  if (shutting_down_) {
    // Shutdown in fault: hold until at rest, then disable (below in plan_next).
  }
}

void ControlLoop::end_play(PlayResult r) noexcept {
  last_result_ = r;
  last_played_ = playing_;
  playing_ = nullptr;
  waiting_ = false;
}

bool ControlLoop::link_silent() const noexcept {
  return link_down_.load(std::memory_order_acquire) || silent_s_ >= config_.link_timeout_s - 0.5 * config_.period_s;
}

LinkState ControlLoop::link_state(double now_s) const noexcept {
  if (link_silent()) return LinkState::kLost;
  return now_s - last_miss_s_ < 1.0 ? LinkState::kDegraded : LinkState::kOk;
}

bool ControlLoop::from_rest() const noexcept { return state_ == LoopState::kIdle || state_ == LoopState::kHolding; }

void ControlLoop::handle(const LoopCommand& c, double effect_s) noexcept {
  CommandOutcome out = CommandOutcome::kAccepted;
  if (shutting_down_ && c.kind != CommandKind::kShutdown) {
    out = CommandOutcome::kShuttingDown;
  } else if (state_ != LoopState::kFault && starts_motion(c) && link_silent()) {
    // A motion starts from the measured pose, and a silent device has none to give.
    out = CommandOutcome::kNoReply;
  } else {
    switch (c.kind) {
      case CommandKind::kLoad: {
        plan_ = c.plan;
        const bool moving =
            state_ == LoopState::kApproaching || state_ == LoopState::kPlaying || state_ == LoopState::kPaused;
        if (moving && plan_ != nullptr) out = start(plan_, false, 0, effect_s);  // splice into it
        break;
      }
      case CommandKind::kStart: out = start(plan_, c.has_start_at, c.start_at_ns, effect_s); break;
      case CommandKind::kPause:
        if (state_ != LoopState::kPlaying) {
          out = CommandOutcome::kNotPlaying;
        } else {
          // Ramp the playback rate down so the path's own velocity falls at about half the
          // acceleration limit; the limiter bounds whatever remains.
          double ramp = config_.pause_ramp_min_s;
          const JointState& s = limiter_.state();
          for (Eigen::Index i = 0; i < n_; ++i)
            ramp = std::max(ramp, std::abs(s.velocity_rad_s[i]) / (0.5 * limits_[i].max_acc_rad_s2));
          rate_slope_ = 1.0 / ramp;
          rate_target_ = 0.0;
          state_ = LoopState::kPaused;
        }
        break;
      case CommandKind::kResume:
        if (state_ != LoopState::kPaused) {
          out = CommandOutcome::kNotPaused;
        } else {
          rate_target_ = 1.0;
          state_ = LoopState::kPlaying;
        }
        break;
      case CommandKind::kStop:
        if (state_ == LoopState::kApproaching || state_ == LoopState::kPlaying || state_ == LoopState::kPaused ||
            state_ == LoopState::kStopping || state_ == LoopState::kJogging) {
          if (playing_ != nullptr) end_play(PlayResult::kStopped);
          begin_stop(effect_s);
        }
        break;
      case CommandKind::kGoto: {
        if (state_ == LoopState::kFault) {
          out = CommandOutcome::kFaulted;
          break;
        }
        JointVector target = JointVector::Zero(n_);
        bool ok = true;
        for (Eigen::Index i = 0; i < n_; ++i) {
          target[i] = c.target_rad[static_cast<std::size_t>(i)];
          ok = ok && std::isfinite(target[i]);
        }
        if (!ok || !limits_.within_travel(target) || !std::isfinite(c.duration_s)) {
          out = CommandOutcome::kBadTarget;
          break;
        }
        if (playing_ != nullptr) end_play(PlayResult::kStopped);
        if (from_rest() && state_ == LoopState::kIdle) {
          enable_ = true;
          enabled_for_ = 0;
          limiter_.reset(measured_state());
          limiter_live_ = true;
          last_grid_s_ = grid_s_;  // the move starts at the measured pose: first setpoint = measured
        }
        begin_move(MoveKind::kGoto, target, c.duration_s, effect_s);
        break;
      }
      case CommandKind::kReset:
        if (state_ == LoopState::kFault) {
          // Clear the fault at rest: hold first; the reset pulse goes out with enable low,
          // so the drive needs a fresh enable edge (the next start) to move again.
          reset_pulse_ = true;
          enable_ = false;
          limiter_live_ = false;
        } else if (state_ == LoopState::kIdle || state_ == LoopState::kHolding) {
          state_ = LoopState::kIdle;
          enable_ = false;
          limiter_live_ = false;
        } else {
          out = CommandOutcome::kMoving;
        }
        break;
      case CommandKind::kShutdown:
        shutting_down_ = true;
        if (state_ == LoopState::kApproaching || state_ == LoopState::kPlaying || state_ == LoopState::kPaused ||
            state_ == LoopState::kJogging) {
          if (playing_ != nullptr) end_play(PlayResult::kStopped);
          begin_stop(effect_s);
        }
        break;
      case CommandKind::kSetStartAt:
        if (has_start_at_ && c.has_start_at) start_at_s_ = seconds(DeviceTime{c.start_at_ns});
        break;
      case CommandKind::kJog: out = jog(c, effect_s); break;
    }
  }
  if (!acks_.push(CommandAck{c.id, out})) {
    // The acknowledging side stopped reading; nothing to do on the loop.
  }
}

CommandOutcome ControlLoop::start(const PlayPlan* plan, bool has_at, std::int64_t at_ns, double effect_s) noexcept {
  if (plan == nullptr) return CommandOutcome::kNoProgram;
  if (state_ == LoopState::kFault) return CommandOutcome::kFaulted;
  if (playing_ != nullptr && playing_ != plan) end_play(PlayResult::kStopped);
  if (from_rest()) {
    // Playing again always approaches from the measured pose.
    if (!enable_) enabled_for_ = 0;
    enable_ = true;
    limiter_.reset(measured_state());
    limiter_live_ = true;
    last_grid_s_ = grid_s_;
  }
  playing_ = plan;
  has_start_at_ = has_at;
  start_at_s_ = has_at ? seconds(DeviceTime{at_ns}) : 0.0;
  waiting_ = false;
  tau_s_ = 0.0;
  // The program's first pose, on the branch nearest where the device is now.
  const VelocitySample s0 = plan->trajectory->sample_velocity(0.0);
  const FollowerSample first = follower_.start(s0.q, s0.omega, limiter_.state().position_rad);
  begin_move(MoveKind::kApproach, first.position_rad, 0.0, effect_s);
  return CommandOutcome::kAccepted;
}

CommandOutcome ControlLoop::jog(const LoopCommand& c, double effect_s) noexcept {
  if (state_ == LoopState::kFault) return CommandOutcome::kFaulted;
  JointVector v = JointVector::Zero(c.jog_world ? 3 : n_);
  bool finite = std::isfinite(c.jog_timeout_s);
  bool zero = true;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    v[i] = c.jog[static_cast<std::size_t>(i)];
    finite = finite && std::isfinite(v[i]);
    zero = zero && v[i] == 0.0;
  }
  if (!finite) return CommandOutcome::kBadJog;
  if (zero) {
    // Letting go: decelerate to rest and hold (nothing to do when not jogging).
    if (state_ == LoopState::kJogging) begin_stop(effect_s);
    return CommandOutcome::kAccepted;
  }
  if (playing_ != nullptr) end_play(PlayResult::kStopped);
  if (state_ == LoopState::kIdle) {
    // From rest, disabled: enable and start from the measured pose.
    enable_ = true;
    enabled_for_ = 0;
    limiter_.reset(measured_state());
    limiter_live_ = true;
    last_grid_s_ = grid_s_;
  }
  // From any other state the limiter holds the last setpoint and its velocity: the jog
  // continues from there without a step.
  jog_ = v;
  jog_world_ = c.jog_world;
  jog_deadline_s_ = effect_s + std::clamp(c.jog_timeout_s, kMinJogTimeout_s, kMaxJogTimeout_s);
  waiting_ = false;
  state_ = LoopState::kJogging;
  return CommandOutcome::kAccepted;
}

void ControlLoop::jog_step(double effect_s) noexcept {
  (void)effect_s;
  const JointState& now = limiter_.state();
  JointVector rate = jog_world_ ? chain_->joint_velocity(now.position_rad, Vec3(jog_[0], jog_[1], jog_[2])) : jog_;
  // One scale for every axis, so the jog keeps its direction when an axis saturates (and
  // near a singularity, where a world jog asks the base for a burst).
  double over = 1.0;
  for (Eigen::Index i = 0; i < n_; ++i) {
    if (!std::isfinite(rate[i])) rate[i] = 0.0;
    over = std::max(over, std::abs(rate[i]) / limits_[i].max_vel_rad_s);
  }
  rate /= over;
  // A target one period ahead at the jog's rate: the limiter ramps to it within a_max and
  // brakes before a travel limit (the jog then rests against the limit).
  command_setpoint(limiter_.step(now.position_rad + rate * config_.period_s, rate));
}

void ControlLoop::begin_move(MoveKind kind, const JointVector& target, double duration_s, double effect_s) noexcept {
  (void)effect_s;
  // The move starts where the last setpoint was, with its velocity: no step (the splice).
  const JointState from = limiter_.state();
  JointVector goal = target;
  for (Eigen::Index i = 0; i < n_; ++i) goal[i] = limits_[i].continuous ? goal[i] : limits_[i].clamp_to_travel(goal[i]);
  auto planned = JointMove::plan(from, goal, limits_);
  if (!planned) {  // unreachable after the checks above; stop rather than guess
    begin_stop(effect_s);
    return;
  }
  JointMove m = *planned;
  if (duration_s > m.duration() && m.duration() > 0.0) {
    // Slower on request: the same move under limits scaled as a time stretch by f (speeds
    // 1/f, accelerations 1/f²), so it takes about f times longer, still without a step.
    const double f = duration_s / m.duration();
    JointLimits slow = limits_;
    for (Eigen::Index i = 0; i < n_; ++i) {
      slow[i].max_vel_rad_s /= f;
      slow[i].max_acc_rad_s2 /= f * f;
    }
    auto stretched = JointMove::plan(from, goal, slow);
    if (stretched) m = *stretched;
  }
  move_ = m;
  move_kind_ = kind;
  move_t0_s_ = last_grid_s_;
  state_ = kind == MoveKind::kStop ? LoopState::kStopping : LoopState::kApproaching;
}

void ControlLoop::begin_stop(double effect_s) noexcept {
  (void)effect_s;
  move_ = JointMove::stop(limiter_.state(), limits_);
  move_kind_ = MoveKind::kStop;
  move_t0_s_ = last_grid_s_;
  state_ = LoopState::kStopping;
  waiting_ = false;
}

void ControlLoop::command_setpoint(const LimitedSetpoint& s) noexcept {
  for (Eigen::Index i = 0; i < n_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    command_.position_rad[k] = s.position_rad[i];
    command_.velocity_rad_s[k] = s.velocity_rad_s[i];
  }
}

void ControlLoop::begin_play(double effect_s) noexcept {
  waiting_ = false;
  // The program starts at its beginning at the first setpoint that takes effect at or after
  // `at`; the start error is that setpoint's effect time minus `at` (in [0, period) unless the
  // approach itself ended after `at`).
  tau_s_ = 0.0;
  if (has_start_at_) {
    start_error_s_ = effect_s - start_at_s_;
    has_start_error_ = true;
  }
  rate_ = 1.0;
  rate_target_ = 1.0;
  rate_slope_ = 0.0;
  state_ = LoopState::kPlaying;
  const VelocitySample s = playing_->trajectory->sample_velocity(tau_s_);
  const FollowerSample f = follower_.start(s.q, s.omega, move_.target());
  command_setpoint(limiter_.step(f.position_rad, f.velocity_rad_s));
  next_is_play_ = true;
}

void ControlLoop::play_step(double effect_s) noexcept {
  (void)effect_s;
  const double dt = config_.period_s;
  if (rate_ != rate_target_) {
    const double step = (rate_slope_ > 0.0 ? rate_slope_ : 1.0 / config_.pause_ramp_min_s) * dt;
    rate_ = rate_ < rate_target_ ? std::min(rate_target_, rate_ + step) : std::max(rate_target_, rate_ - step);
  }
  // Program time follows real time: a skipped slot is time that passed.
  tau_s_ = std::min(tau_s_ + rate_ * dt * static_cast<double>(1 + skipped_), playing_->duration_s);
  const VelocitySample s = playing_->trajectory->sample_velocity(tau_s_);
  const FollowerSample f = follower_.step(s.q, s.omega * rate_);
  command_setpoint(limiter_.step(f.position_rad, f.velocity_rad_s));
  next_is_play_ = true;
  last_played_ = playing_;
  if (tau_s_ >= playing_->duration_s && state_ == LoopState::kPlaying) {
    // The program ends at rest: hold its last pose.
    end_play(PlayResult::kCompleted);
    state_ = LoopState::kHolding;
    hold_at_target_ = false;
  }
}

void ControlLoop::plan_next(double effect_s) noexcept {
  next_is_play_ = false;
  // The jog's dead-man: no fresh jog in time (the operator let go, or the link to them is
  // gone). Decelerate to rest and hold, starting with this setpoint.
  if (state_ == LoopState::kJogging && effect_s > jog_deadline_s_) begin_stop(effect_s);
  switch (state_) {
    case LoopState::kIdle:
      for (Eigen::Index i = 0; i < n_; ++i) {
        const auto k = static_cast<std::size_t>(i);
        command_.position_rad[k] = feedback_.position_rad[k];
        command_.velocity_rad_s[k] = 0.0;
      }
      break;
    case LoopState::kApproaching:
    case LoopState::kStopping: {
      const double u = grid_s_ - move_t0_s_;
      if (u >= move_.duration()) {
        if (move_kind_ == MoveKind::kApproach && playing_ != nullptr) {
          if (has_start_at_ && effect_s < start_at_s_) {
            waiting_ = true;
            command_setpoint(limiter_.step(move_.target(), JointVector::Zero(n_)));
          } else {
            begin_play(effect_s);
          }
          break;
        }
        // The move's last sample fell up to a period short of its end, a few millidegrees
        // before the target while it still decelerated: step onto the target itself (the
        // profile leaves less than one step of the limits to go) and hold there.
        state_ = LoopState::kHolding;
        hold_target_ = move_.target();
        hold_at_target_ = true;
        command_setpoint(limiter_.step(hold_target_, JointVector::Zero(n_)));
        break;
      }
      const JointState s = move_.sample(u);
      command_setpoint(limiter_.step(s.position_rad, s.velocity_rad_s));
      break;
    }
    case LoopState::kPlaying:
    case LoopState::kPaused: play_step(effect_s); break;
    case LoopState::kJogging: jog_step(effect_s); break;
    case LoopState::kHolding:
      command_setpoint(hold_at_target_ ? limiter_.step(hold_target_, JointVector::Zero(n_)) : limiter_.hold());
      break;
    case LoopState::kFault:
      if (limiter_live_) {
        command_setpoint(limiter_.hold());
      } else {
        for (Eigen::Index i = 0; i < n_; ++i) {
          const auto k = static_cast<std::size_t>(i);
          command_.position_rad[k] = feedback_.position_rad[k];
          command_.velocity_rad_s[k] = 0.0;
        }
      }
      break;
  }
  last_grid_s_ = grid_s_;
  command_is_play_ = next_is_play_;
  command_plan_ = next_is_play_ ? playing_ != nullptr ? playing_ : last_played_ : nullptr;
  command_tau_s_ = tau_s_;
  command_rate_ = rate_;
  command_effect_s_ = effect_s;

  if (shutting_down_ && !disable_then_finish_ && !finished()) {
    bool at_rest = state_ == LoopState::kIdle || state_ == LoopState::kHolding;
    if (state_ == LoopState::kFault) {
      at_rest = true;
      if (limiter_live_)
        for (Eigen::Index i = 0; i < n_; ++i) at_rest = at_rest && limiter_.state().velocity_rad_s[i] == 0.0;
    }
    // Commanded at rest is not enough: the axes still settle onto the setpoint, and a
    // disabled axis coasts. Wait for the measured velocity to settle (or give up after
    // kSettleTimeout and disable anyway: the drive may report noise forever).
    if (at_rest && have_feedback_) {
      bool settled = true;
      for (Eigen::Index i = 0; i < n_; ++i)
        settled = settled && std::abs(feedback_.velocity_rad_s[static_cast<std::size_t>(i)]) <= kRestVelocity_rad_s;
      if (settle_start_s_ < 0.0) settle_start_s_ = effect_s;
      at_rest = settled || effect_s - settle_start_s_ >= kSettleTimeout_s;
    }
    if (at_rest) {
      // The next exchange disables the drive at rest; then the loop is done.
      enable_ = false;
      limiter_live_ = false;
      if (state_ != LoopState::kFault) state_ = LoopState::kIdle;
      disable_then_finish_ = true;
    }
  }
}

}  // namespace qservo::runtime
