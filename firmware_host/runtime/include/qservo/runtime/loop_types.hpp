#pragma once
// Values that cross between the control loop and the rest of the host: the loop's state, the
// causes it reports, the commands it takes, the acknowledgements and the one fixed-size
// telemetry record it emits per cycle.
//
// Conventions:
//  - Everything here is trivially copyable and fixed-size (std::array, no Eigen dynamic
//    storage, no strings), so it travels through SpscRing without allocating.
//  - Angles in radians (device angles, as the Device port), times in seconds since the
//    loop's epoch (its first cycle) unless the name says otherwise.
//  - Plans are referred to by pointer: the non-real-time side owns every PlayPlan and keeps
//    it alive until the loop reports (CycleRecord::plan_id) that it no longer uses it.
#include <array>
#include <cstdint>

#include "qservo/device/device.hpp"
#include "qservo/joints/joint_space.hpp"

namespace qservo::runtime {

struct PlayPlan;

/// The lifecycle state the loop reports (docs/reference/control-socket.md `status.state`).
enum class LoopState : std::uint8_t {
  kIdle = 0,  ///< drive disabled, nothing commanded
  kApproaching =
      1,          ///< a limit-respecting move to the program's first keyframe (or a goto target), then waiting for `at`
  kPlaying = 2,   ///< following the program
  kPaused = 3,    ///< decelerating to rest on the path, or resting there
  kStopping = 4,  ///< decelerating to rest within the acceleration limits
  kHolding = 5,   ///< at rest, holding the last setpoint (drive enabled)
  kFault = 6,     ///< a fault, a lost link or a watchdog: holding, waiting for `reset`
  kJogging = 7,   ///< following an operator's velocity jog (teach-in), through the limiter
};
[[nodiscard]] const char* to_string(LoopState s) noexcept;

/// Why the loop went to kFault.
enum class FaultCause : std::uint8_t {
  kNone = 0,
  kDeviceFault = 1,  ///< the device reports a latched fault (fault code in the record)
  kQuickStop = 2,    ///< the device is quick-stopping (not commanded by this host)
  kNoReply = 3,      ///< no valid reply for link_timeout_ms while moving
  kLinkLost = 4,     ///< the connection is gone (reconnecting in the background)
  kNotEnabled = 5,   ///< the drive did not enable, or dropped out of operation
};
[[nodiscard]] const char* to_string(FaultCause c) noexcept;

/// How the link to the device fares (`status.link_state`, docs/reference/device-file.md "Link
/// health"): misses are counted, and only a silence of link_timeout_ms is acted on.
enum class LinkState : std::uint8_t {
  kOk = 0,        ///< every reply in the last second came
  kDegraded = 1,  ///< a reply was missed in the last second, but replies come
  kLost = 2,      ///< no valid reply for link_timeout_ms, or the connection is down
};
[[nodiscard]] const char* to_string(LinkState s) noexcept;

/// Why a play ended (the summary's `result`).
enum class PlayResult : std::uint8_t {
  kNone = 0,       ///< nothing played yet, or still playing
  kCompleted = 1,  ///< reached the program's end
  kStopped = 2,    ///< stopped (stop, a new goto, shutdown)
  kFault = 3,      ///< a fault ended it
};
[[nodiscard]] const char* to_string(PlayResult r) noexcept;

enum class CommandKind : std::uint8_t {
  kLoad = 0,   ///< plan: the program to play; spliced in when moving
  kStart = 1,  ///< approach from the measured pose, then play (at start_at when set)
  kPause = 2,
  kResume = 3,
  kStop = 4,
  kGoto = 5,        ///< target_rad, duration_s
  kReset = 6,       ///< fault reset; back to idle
  kShutdown = 7,    ///< stop, disable, and finish (the runner then exits)
  kSetStartAt = 8,  ///< re-check of a pending start's deadline (clock offset changed)
  kJog = 9,         ///< jog, jog_world, jog_timeout_s: a velocity jog (all zeros: stop)
};
[[nodiscard]] const char* to_string(CommandKind k) noexcept;

struct LoopCommand {
  std::uint32_t id = 0;  ///< echoed in the acknowledgement
  CommandKind kind = CommandKind::kStop;
  const PlayPlan* plan = nullptr;               ///< kLoad
  bool has_start_at = false;                    ///< kStart, kSetStartAt
  std::int64_t start_at_ns = 0;                 ///< monotonic deadline [ns on the loop's clock]
  std::array<double, kMaxJoints> target_rad{};  ///< kGoto: within travel
  double duration_s = 0.0;                      ///< kGoto: at least this long (0: as fast as the limits allow)
  /// kJog: joint velocities [rad/s] in chain order, or (jog_world) the world-frame angular
  /// velocity [rad/s] in jog[0..2]. Scaled down as a whole (direction kept) to the velocity
  /// limits; the limiter bounds acceleration and brakes before travel.
  std::array<double, kMaxJoints> jog{};
  bool jog_world = false;
  /// kJog: the dead-man time [s]: without a fresh kJog within it the jog decelerates to rest
  /// and holds. Clamped to [kMinJogTimeout_s, kMaxJogTimeout_s].
  double jog_timeout_s = 0.25;
};

inline constexpr double kMinJogTimeout_s = 0.02;
inline constexpr double kMaxJogTimeout_s = 5.0;

/// What the loop did with a command.
enum class CommandOutcome : std::uint8_t {
  kAccepted = 0,
  kNoProgram = 1,   ///< start without a loaded program
  kFaulted = 2,     ///< refused while in fault: reset first
  kNotPlaying = 3,  ///< pause when not playing
  kNotPaused = 4,   ///< resume when not paused
  kBadTarget = 5,   ///< goto target outside travel or not finite
  kNotFaulted = 6,  ///< reset without a fault (accepted as a return to idle when at rest; else refused)
  kShuttingDown = 7,
  kMoving = 8,    ///< reset while moving: stop first
  kBadJog = 9,    ///< a jog velocity or dead-man time that is not finite
  kNoReply = 10,  ///< a motion asked for while the device has not answered for link_timeout_ms
};
[[nodiscard]] const char* to_string(CommandOutcome o) noexcept;

struct CommandAck {
  std::uint32_t id = 0;
  CommandOutcome outcome = CommandOutcome::kAccepted;
};

/// One cycle, as the loop saw it. The trace row, the status and the summary come from these.
struct CycleRecord {
  std::uint64_t cycle = 0;
  double t_s = 0.0;  ///< the cycle's slot since the loop's epoch [s] (it woke late_us after it)
  LoopState state = LoopState::kIdle;
  IoResult io = IoResult::kOk;
  LinkState link_state = LinkState::kOk;
  FaultCause cause = FaultCause::kNone;
  FaultCode device_fault = FaultCode::kNone;
  FaultDetail fault_detail{};                  ///< with device_fault: which drive, its code (static text)
  PlayResult last_result = PlayResult::kNone;  ///< how the last play ended
  std::uint8_t axis_count = 0;
  bool feedback_valid = false;     ///< feedback_rad holds a measurement (at least one so far)
  bool playing_sample = false;     ///< pointing_error_rad is a playing-phase tracking sample
  bool waiting_for_start = false;  ///< approached, holding at the first keyframe until `at`
  std::uint32_t plan_id = 0;       ///< the plan the loop holds (0: none)
  std::int32_t keyframe = -1;      ///< last keyframe at or before program_t_s (-1: none)
  double program_t_s = 0.0;        ///< time into the program [s]
  double program_duration_s = 0.0;
  std::array<double, kMaxJoints> command_rad{};     ///< the setpoint sent in this cycle's exchange
  std::array<double, kMaxJoints> feedback_rad{};    ///< the measured position it returned
  std::array<double, kMaxJoints> feedback_rad_s{};  ///< the measured velocity it returned
  /// When the device measured feedback_rad: the exchange's midpoint on the loop's clock
  /// [ns] (CLOCK_MONOTONIC for a real session); 0 before the first measurement.
  std::int64_t measured_ns = 0;
  double pointing_error_rad = 0.0;    ///< planned orientation vs FK(measured) (playing only)
  double late_us = 0.0;               ///< wake-up lateness [µs]
  double exchange_us = 0.0;           ///< time spent in the exchange [µs]
  double compute_us = 0.0;            ///< time spent planning the next setpoint [µs]
  std::uint64_t deadline_misses = 0;  ///< slots skipped since start (wake-ups later than a period)
  std::uint64_t missed_replies = 0;   ///< cycles without a valid reply since start
  std::uint64_t dropped_records = 0;  ///< records lost to a full ring before this one
  double start_error_s = 0.0;         ///< last synchronised start: actual minus `at` [s]
  bool has_start_error = false;
  bool finished = false;  ///< shutdown complete: the drive is disabled, the runner may exit
};

}  // namespace qservo::runtime
