#pragma once
// CiA 402 (IEC 61800-7-201) servo drives over Modbus: the drive's state machine as the
// statusword shows it, the controlword commands that move it, the host's enable sequence, the
// drive side of the same state machine (for the simulated drives), the object map of a device
// file's `registers: {profile: cia402}` and the cycle it implies on the wire. Pure: no I/O, no
// clock (time is a parameter), so every transition is tested on its own (tests/core).
//
// Conventions:
//  - Object addresses are 0-based holding registers; by default each object sits at its own
//    index (0x6040 -> register 24640), as drives that map the object dictionary one to one do.
//    Vendors who map it elsewhere give `objects:` in the device file.
//  - 32-bit objects (positions, velocities) span two registers in the profile's word order.
//  - Positions are int32 encoder increments ("counts"); device angle [deg] = counts /
//    counts_per_deg (negative counts_per_deg reverses the axis), velocities int32 counts/s with
//    velocity_counts_per_dps.
//  - The statusword is decoded with the masks of CiA 402 (0x4F for the states without the
//    quick-stop bit, 0x6F for the rest); a word no mask matches is State::kUnknown.
//  - One drive per axis, each with its own unit id (1..247) on one line or one TCP endpoint.
#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "qservo/base/expected.hpp"
#include "qservo/protocol/register_codec.hpp"
#include "qservo/protocol/transport.hpp"

namespace qservo::cia402 {

// ---- Object indices (CiA 402 object dictionary) ----
inline constexpr std::uint16_t kErrorCodeIndex = 0x603F;
inline constexpr std::uint16_t kControlwordIndex = 0x6040;
inline constexpr std::uint16_t kStatuswordIndex = 0x6041;
inline constexpr std::uint16_t kModesOfOperationIndex = 0x6060;
inline constexpr std::uint16_t kModesOfOperationDisplayIndex = 0x6061;
inline constexpr std::uint16_t kPositionActualIndex = 0x6064;
inline constexpr std::uint16_t kVelocityActualIndex = 0x606C;
inline constexpr std::uint16_t kTargetPositionIndex = 0x607A;
inline constexpr std::uint16_t kVelocityOffsetIndex = 0x60B1;
inline constexpr std::uint16_t kInterpolationPeriodIndex = 0x60C2;

/// Modes of operation (object 0x6060); qservo drives in cyclic synchronous position.
inline constexpr std::int16_t kModeCsp = 8;

// ---- Statusword bits ----
inline constexpr std::uint16_t kSwReadyToSwitchOn = 1u << 0;
inline constexpr std::uint16_t kSwSwitchedOn = 1u << 1;
inline constexpr std::uint16_t kSwOperationEnabled = 1u << 2;
inline constexpr std::uint16_t kSwFault = 1u << 3;
inline constexpr std::uint16_t kSwVoltageEnabled = 1u << 4;
inline constexpr std::uint16_t kSwQuickStop = 1u << 5;  ///< 0 = quick stop active
inline constexpr std::uint16_t kSwSwitchOnDisabled = 1u << 6;
inline constexpr std::uint16_t kSwWarning = 1u << 7;
inline constexpr std::uint16_t kSwRemote = 1u << 9;
inline constexpr std::uint16_t kSwTargetReached = 1u << 10;
inline constexpr std::uint16_t kSwFollowingError = 1u << 13;  ///< CSP: following error

// ---- Controlword commands (bits 0..3 and 7) ----
enum class Command : std::uint16_t {
  kDisableVoltage = 0x0000,   ///< -> switch on disabled (power stage off)
  kQuickStop = 0x0002,        ///< operation enabled -> quick stop active
  kShutdown = 0x0006,         ///< -> ready to switch on (power stage off); also qservo's disable
  kSwitchOn = 0x0007,         ///< ready to switch on -> switched on; also "disable operation"
  kEnableOperation = 0x000F,  ///< switched on -> operation enabled
  kFaultReset = 0x0080,       ///< bit 7 rising edge: fault -> switch on disabled
};
[[nodiscard]] constexpr std::uint16_t word(Command c) noexcept { return static_cast<std::uint16_t>(c); }
[[nodiscard]] const char* to_string(Command c) noexcept;
/// Controlword bit 7: a rising edge resets a fault.
inline constexpr std::uint16_t kCwFaultResetBit = 0x0080;

/// The drive's state (the PDS state machine of CiA 402).
enum class State : std::uint8_t {
  kNotReadyToSwitchOn = 0,   ///< self-test after power-up; leaves by itself
  kSwitchOnDisabled = 1,     ///< power stage off; the start after power-up and after a fault reset
  kReadyToSwitchOn = 2,      ///< power stage off, ready
  kSwitchedOn = 3,           ///< power stage on, no torque on the target
  kOperationEnabled = 4,     ///< following the targets
  kQuickStopActive = 5,      ///< decelerating by the quick-stop ramp, then holding
  kFaultReactionActive = 6,  ///< a fault was detected; the drive's fault reaction runs
  kFault = 7,                ///< fault latched; needs a fault reset
  kUnknown = 8,              ///< no CiA 402 state matches the word
};
[[nodiscard]] const char* to_string(State s) noexcept;
/// The state a statusword shows (masks 0x4F / 0x6F).
[[nodiscard]] State decode_state(std::uint16_t statusword) noexcept;
/// The statusword bits 0..6 a drive reports in state `s` (bit 4, voltage enabled, set when the
/// power stage is on); the inverse of decode_state for the simulated drives.
[[nodiscard]] std::uint16_t state_bits(State s) noexcept;
/// True in the states where a fault is latched or its reaction runs.
[[nodiscard]] constexpr bool is_fault(State s) noexcept {
  return s == State::kFault || s == State::kFaultReactionActive;
}

// ---- The drive side (the simulated drives) ----
/// What the drive does with a controlword in state `s`: the state it moves to (transitions 2 to
/// 12 and 15 of CiA 402; a command a state has no transition for leaves it unchanged).
/// `previous` is the controlword before this one, for the fault reset's rising edge. Fault
/// detection (transition 13) and the end of the fault reaction (14) are the drive's own
/// business: see DriveMachine.
[[nodiscard]] State next_state(State s, std::uint16_t controlword, std::uint16_t previous) noexcept;

/// The drive's state machine with its fault input, as a simulated drive runs it.
class DriveMachine {
 public:
  /// After power-up the drive passes not ready to switch on by itself (transition 1).
  [[nodiscard]] State state() const noexcept { return state_; }
  /// Applies a controlword write.
  void command(std::uint16_t controlword) noexcept;
  /// A fault is detected (transition 13); `reaction_done` when the axis is at rest (14).
  void fault() noexcept;
  void reaction_done() noexcept;
  /// Whether the drive follows targets (operation enabled) and whether its power stage is on.
  [[nodiscard]] bool following() const noexcept { return state_ == State::kOperationEnabled; }
  [[nodiscard]] bool powered() const noexcept;
  [[nodiscard]] std::uint16_t last_controlword() const noexcept { return controlword_; }

 private:
  State state_ = State::kSwitchOnDisabled;
  std::uint16_t controlword_ = 0;
};

// ---- The host side ----
/// Where the host wants a drive to be.
enum class Goal : std::uint8_t {
  kOperationEnabled = 0,  ///< enable: shutdown, switch on, enable operation
  kShutdown = 1,          ///< disable: shutdown (ready to switch on, power stage off)
};

/// One step of the host's sequence toward a goal: the controlword to write, and the state that
/// word asks the drive to reach (the one a timeout names).
struct Step {
  Command command = Command::kShutdown;
  State expect = State::kReadyToSwitchOn;
};
/// The next step from `current` toward `goal`; nullopt when the drive is there, or when no
/// controlword gets it there (a fault needs a reset, which only the operator asks for).
[[nodiscard]] std::optional<Step> step_toward(State current, Goal goal) noexcept;

/// The outcome of following a sequence for one cycle.
enum class SequenceStatus : std::uint8_t {
  kDone = 0,        ///< the drive is in the goal state
  kInProgress = 1,  ///< write `controlword` this cycle
  kTimedOut = 2,    ///< the step's state was not reached in time: `step` and `reached` say
  kFault = 3,       ///< the drive is in fault (or fault reaction): a reset is needed
};
[[nodiscard]] const char* to_string(SequenceStatus s) noexcept;

/// The host's sequence toward a goal for one drive, each step confirmed by the statusword
/// within `step_timeout` of the controlword's first write.
class Sequencer {
 public:
  explicit Sequencer(std::chrono::nanoseconds step_timeout = std::chrono::milliseconds(500)) noexcept
      : timeout_(step_timeout) {}
  /// Starts toward `goal` at t.
  void begin(Goal goal, std::chrono::nanoseconds t) noexcept;
  struct Result {
    SequenceStatus status = SequenceStatus::kDone;
    std::uint16_t controlword = 0;      ///< kInProgress: the word to write this cycle
    Command step = Command::kShutdown;  ///< kTimedOut: the command not confirmed
    State reached = State::kUnknown;    ///< the state the statusword shows
  };
  /// One cycle at t with the latest statusword.
  [[nodiscard]] Result next(std::chrono::nanoseconds t, std::uint16_t statusword) noexcept;
  [[nodiscard]] Goal goal() const noexcept { return goal_; }

 private:
  std::chrono::nanoseconds timeout_;
  Goal goal_ = Goal::kShutdown;
  bool stepping_ = false;
  Step step_{};
  std::chrono::nanoseconds since_{0};
};

// ---- The object map and the cycle ----
/// Holding-register addresses of the objects the driver uses.
struct ObjectMap {
  std::uint16_t controlword = kControlwordIndex;
  std::uint16_t statusword = kStatuswordIndex;
  std::uint16_t error_code = kErrorCodeIndex;
  std::uint16_t modes_of_operation = kModesOfOperationIndex;
  std::uint16_t modes_of_operation_display = kModesOfOperationDisplayIndex;
  std::uint16_t position_actual = kPositionActualIndex;                 ///< int32, two registers
  std::optional<std::uint16_t> velocity_actual = kVelocityActualIndex;  ///< int32; absent: velocity not read
  std::uint16_t target_position = kTargetPositionIndex;                 ///< int32
  std::optional<std::uint16_t> velocity_offset;                         ///< int32; absent (default): no feedforward
  std::optional<std::uint16_t> interpolation_period;  ///< uint8 value in ms at configure; absent: not written
};

/// One drive of the line: the axis it moves, its unit id and its scales.
struct DriveAxis {
  std::uint8_t unit_id = 1;
  double counts_per_deg = 1.0;           ///< encoder increments per degree; negative reverses [1/deg]
  double velocity_counts_per_dps = 1.0;  ///< velocity units per degree per second [1/(deg/s)]
};

/// The `registers: {profile: cia402}` section with the per-axis rows.
struct Profile {
  WordOrder word_order = WordOrder::kHighFirst;
  ObjectMap objects{};
  bool fc23 = true;               ///< the drives have FC23; false: write and read are always two requests
  std::vector<DriveAxis> drives;  ///< one per axis, in axis order
  std::chrono::milliseconds state_timeout{500};  ///< each enable step's confirmation [ms]
};

/// The registers one cycle writes and reads per drive, and how.
struct CycleLayout {
  codec::Block write{};  ///< target_position, with velocity_offset when mapped (gapless)
  codec::Block read{};   ///< from the lowest to the highest of statusword, position_actual, velocity_actual
  bool fc23 = true;      ///< one FC23 (both blocks gapless and the drives have FC23), else FC16 + FC03
  [[nodiscard]] int transactions() const noexcept { return fc23 ? 1 : 2; }
};

/// Checks the profile for `axes` axes and derives the cycle: a unit id used twice or out of
/// 1..247, counts 0 or non-finite (or beyond 1e7 per degree), two objects on one register, a
/// velocity_offset not next to target_position (the cycle writes one block), a read span over
/// 125 registers. Field paths are relative to `registers` ("objects.velocity_offset") or to the
/// axis ("axes[1].unit_id").
[[nodiscard]] Expected<CycleLayout> layout(const Profile& profile, std::size_t axes);
/// A finding of layout() with its field relative to the device file's root: axis paths as they
/// are, the rest inside `registers` ("registers.objects.velocity_offset").
[[nodiscard]] Error in_device_file(const Error& finding);

/// One steady cycle of one drive on a serial line (request, reply, both gaps; two exchanges
/// when the layout is split).
[[nodiscard]] codec::WireCycle drive_cycle(const CycleLayout& layout, const codec::CharFormat& f) noexcept;
/// The highest rate [Hz] at which `drives` drives share one line, each served once a cycle.
[[nodiscard]] double wire_limit_hz(const CycleLayout& layout, std::size_t drives, const codec::CharFormat& f) noexcept;
/// The rate when the transport carries it (TCP: always), else an error on "rate_hz" that gives
/// the limit and what it was computed for.
[[nodiscard]] Expected<double> check_rate(const CycleLayout& layout, std::size_t drives, const TransportSpec& transport,
                                          double rate_hz);

// ---- Scaling ----
/// Device angle [rad] -> int32 counts (rounded, saturated).
[[nodiscard]] std::int32_t to_counts(double rad, double counts_per_deg) noexcept;
[[nodiscard]] double from_counts(std::int32_t counts, double counts_per_deg) noexcept;

}  // namespace qservo::cia402
