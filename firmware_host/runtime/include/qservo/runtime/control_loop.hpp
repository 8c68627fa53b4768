#pragma once
// The control loop of one device as a stepper: cycle(t) does one period's work at time t, so
// the real-time runner calls it from its thread on CLOCK_MONOTONIC and tests call it on a
// simulated clock, faster than real time and deterministically.
//
// One cycle (docs/contributing/architecture.md):
//   1. exchange the setpoint computed last cycle with the device (one FC23: write, then read
//      the feedback the device sampled after applying it);
//   2. take the commands that arrived (bounded SPSC queue; plans were built off the loop);
//   3. plan the next setpoint for the time it will take effect, t + period + link latency
//      (half the smoothed exchange time: the request's way there), through the move
//      generator (approach, goto, stop) or the program (IK follower), then the limiter;
//   4. emit one CycleRecord (SPSC ring; dropped and counted when the ring is full).
//
// Lifecycle (LoopState): idle → approaching (from the measured pose) → playing ⇄ paused →
// stopping → holding; jogging (teach-in) from any state but fault, ended by its dead-man time
// or a zero jog through stopping to holding. A device fault, quick stop, lost link or several missed replies go to
// fault (holding, with the cause) until reset, which returns to idle. start always approaches
// from the measured pose. A program loaded, a start or a goto while moving splices: a move
// from the current setpoint and its velocity (no step), then the new program or target.
//
// Safety (each one tested in tests/runtime):
//  - Every setpoint goes through SetpointLimiter: within travel, step velocity and step
//    acceleration within the limits, whatever the plan asked.
//  - The first setpoint after a start from rest equals the measured position.
//  - stop and shutdown decelerate with JointMove::stop (within the acceleration limits).
//  - Power stays on in fault (clearing enable lets the axes coast); the loop only disables
//    at rest (reset at rest, shutdown after the stop).
//
// cycle() is noexcept and allocation-free: no heap, no locks, no logging, no blocking.
#include <atomic>
#include <cstdint>
#include <memory>

#include "qservo/device/device.hpp"
#include "qservo/joints/kinematics.hpp"
#include "qservo/planning/ik_follower.hpp"
#include "qservo/planning/joint_move.hpp"
#include "qservo/planning/setpoint_limiter.hpp"
#include "qservo/runtime/loop_types.hpp"
#include "qservo/runtime/play_plan.hpp"
#include "qservo/runtime/spsc_ring.hpp"

namespace qservo::runtime {

/// Where the loop reads time for its own measurements (exchange and compute durations).
class MonotonicClock {
 public:
  virtual ~MonotonicClock() = default;
  [[nodiscard]] virtual DeviceTime now() const noexcept = 0;
};

/// CLOCK_MONOTONIC.
class SteadyClock final : public MonotonicClock {
 public:
  [[nodiscard]] DeviceTime now() const noexcept override;
};

struct LoopConfig {
  double period_s = 0.004;  ///< control period [s] (1 / rate_hz)
  /// How long the loop goes on without a valid reply before it declares the link silent
  /// [s] (the device file's link_timeout_ms). Moving, it then holds (fault: no reply); idle
  /// or holding, it reports the link lost and refuses to start a motion until a reply comes.
  double link_timeout_s = 0.1;
  /// At shutdown, cycles the disable is resent to a device that does not answer before the
  /// loop gives up and finishes with the disable unconfirmed.
  int disable_attempts = 50;
  int enable_grace_cycles = 3;    ///< cycles the drive may take to report enabled
  double pause_ramp_min_s = 0.2;  ///< shortest pause/resume ramp of the playback rate [s]
  double singular_zone_rad = 0.0872664626;
  double hold_tolerance_rad = 0.00436332313;
  double base_limit_scale = 0.9;
};

using CommandRing = SpscRing<LoopCommand, 64>;
using AckRing = SpscRing<CommandAck, 64>;
using RecordRing = SpscRing<CycleRecord, 8192>;

class ControlLoop {
 public:
  /// `device` (configured and active) and `chain` must outlive the loop.
  ControlLoop(Device& device, const KinematicChain& chain, const LoopConfig& config, const MonotonicClock& clock);
  ControlLoop(const ControlLoop&) = delete;
  ControlLoop& operator=(const ControlLoop&) = delete;

  /// One period in the slot that starts at `slot` (on the loop's grid), woken at `wake`
  /// (the exchange happens then), after `skipped` missed slots (an overrun: the wake-up was
  /// late by wake - slot + skipped periods, which the record reports).
  void cycle(DeviceTime slot, DeviceTime wake, std::uint64_t skipped) noexcept;
  /// A cycle woken exactly on its slot (the simulated clock).
  void cycle(DeviceTime slot) noexcept { cycle(slot, slot, 0); }

  /// Commands in (one producer), acknowledgements and records out (one consumer each).
  [[nodiscard]] CommandRing& commands() noexcept { return commands_; }
  [[nodiscard]] AckRing& acks() noexcept { return acks_; }
  [[nodiscard]] RecordRing& records() noexcept { return records_; }

  /// Shutdown complete: the drive was disabled at rest. The runner may stop calling cycle().
  [[nodiscard]] bool finished() const noexcept { return finished_.load(std::memory_order_acquire); }
  /// After finished(): the device never answered the disable (it may still be enabled).
  [[nodiscard]] bool disable_unconfirmed() const noexcept {
    return disable_unconfirmed_.load(std::memory_order_acquire);
  }

  /// The link went down (kLost): the loop no longer touches the device until
  /// link_restored() — the supervisor reconnects it (configure + activate) meanwhile.
  [[nodiscard]] bool link_down() const noexcept { return link_down_.load(std::memory_order_acquire); }
  void link_restored() noexcept { link_down_.store(false, std::memory_order_release); }

  [[nodiscard]] const LoopConfig& config() const noexcept { return config_; }
  [[nodiscard]] LoopState state() const noexcept { return state_; }

 private:
  enum class MoveKind : std::uint8_t { kApproach, kGoto, kStop };

  void take_feedback(IoResult io, double now_s) noexcept;
  /// No valid reply for link_timeout_s (or the connection is down): the feedback is stale.
  [[nodiscard]] bool link_silent() const noexcept;
  [[nodiscard]] LinkState link_state(double now_s) const noexcept;
  void enter_fault(FaultCause cause) noexcept;
  void handle(const LoopCommand& c, double effect_s) noexcept;
  CommandOutcome start(const PlayPlan* plan, bool has_at, std::int64_t at_ns, double effect_s) noexcept;
  void begin_move(MoveKind kind, const JointVector& target, double duration_s, double effect_s) noexcept;
  void begin_stop(double effect_s) noexcept;
  [[nodiscard]] bool from_rest() const noexcept;
  void begin_play(double effect_s) noexcept;
  void plan_next(double effect_s) noexcept;
  void play_step(double effect_s) noexcept;
  void command_setpoint(const LimitedSetpoint& s) noexcept;
  CommandOutcome jog(const LoopCommand& c, double effect_s) noexcept;
  void jog_step(double effect_s) noexcept;
  void end_play(PlayResult r) noexcept;
  [[nodiscard]] JointState measured_state() const noexcept;
  [[nodiscard]] double seconds(DeviceTime t) const noexcept;

  Device* device_;
  const KinematicChain* chain_;
  LoopConfig config_;
  const MonotonicClock* clock_;
  JointLimits limits_;
  Eigen::Index n_ = 0;
  SetpointLimiter limiter_;
  IkFollower follower_;

  CommandRing commands_;
  AckRing acks_;
  RecordRing records_;
  std::atomic<bool> finished_{false};
  std::atomic<bool> disable_unconfirmed_{false};
  int disable_tries_ = 0;
  std::atomic<bool> link_down_{false};

  // Epoch and timing.
  bool started_ = false;
  DeviceTime epoch_{};
  std::uint64_t cycle_ = 0;
  std::uint64_t deadline_misses_ = 0;
  std::uint64_t missed_replies_ = 0;
  std::uint64_t dropped_records_ = 0;
  /// How long the device has been silent [s]: a period for each exchange in a row that got no
  /// valid reply. Counted in exchanges tried, not in wall time, so that a stall of the host
  /// (when no request went out) is never taken for a silence of the device.
  double silent_s_ = 0.0;
  double last_miss_s_ = -1e300;   ///< when the last reply was missed [s]
  double latency_s_ = 0.0;        ///< smoothed exchange time [s]
  std::int64_t measured_ns_ = 0;  ///< when the feedback held was measured (CycleRecord::measured_ns)
  /// Holding after a move: the setpoint stays on the move's target (else the limiter brakes
  /// and holds where it is).
  JointVector hold_target_;
  bool hold_at_target_ = false;
  std::uint64_t skipped_ = 0;  ///< slots skipped before this cycle

  // The device.
  DeviceCommand command_{};    ///< what this cycle's exchange sends (planned last cycle)
  DeviceFeedback feedback_{};  ///< the last valid feedback
  bool have_feedback_ = false;
  std::uint16_t heartbeat_ = 0;
  bool enable_ = false;       ///< the enable level commanded
  int enabled_for_ = 0;       ///< cycles since enable was commanded
  bool reset_pulse_ = false;  ///< send the fault-reset bit in the next exchange
  bool disable_then_finish_ = false;
  double settle_start_s_ = -1.0;  ///< shutdown: when the setpoint came to rest [s]

  // The lifecycle.
  LoopState state_ = LoopState::kIdle;
  FaultCause cause_ = FaultCause::kNone;
  PlayResult last_result_ = PlayResult::kNone;
  bool shutting_down_ = false;
  bool limiter_live_ = false;  ///< the limiter holds the last commanded state

  // The current move (approach, goto, stop).
  JointMove move_;
  MoveKind move_kind_ = MoveKind::kStop;
  double move_t0_s_ = 0.0;
  double grid_s_ = 0.0;       ///< this cycle's slot plus one period: the grid time moves are sampled at [s]
  double last_grid_s_ = 0.0;  ///< grid_s_ of the last setpoint planned [s]

  // The program.
  const PlayPlan* plan_ = nullptr;     ///< loaded (to play on start)
  const PlayPlan* playing_ = nullptr;  ///< the one being approached or played
  bool waiting_ = false;               ///< approached, waiting for start_at
  bool has_start_at_ = false;
  double start_at_s_ = 0.0;
  double start_error_s_ = 0.0;
  bool has_start_error_ = false;
  double tau_s_ = 0.0;  ///< time into the program [s]
  double rate_ = 1.0;   ///< playback rate (1 playing, 0 paused)
  double rate_target_ = 1.0;
  double rate_slope_ = 0.0;  ///< |d rate / dt| during a pause or resume ramp [1/s]

  // The jog (kJogging).
  JointVector jog_{};  ///< the jog as commanded (joint rates, or world ω in 0..2)
  bool jog_world_ = false;
  double jog_deadline_s_ = 0.0;  ///< effect time after which the dead-man stops the jog

  // The plan position of the setpoint in command_ (for the pointing error of its feedback).
  bool command_is_play_ = false;
  const PlayPlan* command_plan_ = nullptr;
  double command_tau_s_ = 0.0;
  double command_rate_ = 1.0;
  double command_effect_s_ = 0.0;
  bool next_is_play_ = false;              ///< the setpoint being planned is a program sample
  const PlayPlan* last_played_ = nullptr;  ///< the plan of the last program sample (it may just have ended)
};

}  // namespace qservo::runtime
