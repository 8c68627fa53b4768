#pragma once
// The Device port: what the control loop needs from a servo device, whatever carries it
// (the in-process simulator, Modbus TCP, Modbus RTU). Adapters live in sim/ and drivers/.
//
// Conventions:
//  - Time is a parameter (DeviceTime, monotonic, arbitrary epoch chosen by the caller). A
//    device never reads a clock through this port, so a test can step it faster than real
//    time on a simulated clock.
//  - Lifecycle (as ros2_control): configure() establishes contact and checks the device,
//    activate() starts the cyclic exchange, deactivate() stops it (disabling the drive).
//    After a kLost result, configure() again to reconnect.
//  - Cyclic: exchange(t, command, feedback) once per control period: one round trip that
//    delivers the command and returns the device's feedback (on Modbus: one FC23, write then
//    read, or FC16 then FC03). It is noexcept and allocation-free, reports through IoResult
//    and never throws.
//  - Age of the feedback: the device samples it after it has applied `command`, so the
//    feedback a cycle sees is at most one request's time on the wire (plus the device's
//    reaction time) younger than t, and it already reflects this cycle's command. On kMissed
//    or kLost `feedback` is left untouched: the caller keeps the last good one and knows its
//    age from the time of the last kOk/kHold.
//  - Values are SI (radians, rad/s) and device angles (the motor's view: model angle plus the
//    axis's zero offset). The register codec turns them into int32 millidegrees, so a
//    position read back is quantised to 1 mdeg.
//  - Status bits, control bits and fault codes carry the numeric values of the register map
//    `generic` (docs/reference/device-file.md), so every transport speaks the same words.
//  - Devices are not copyable: each one owns a connection or a simulated drive.
#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>

#include "qservo/base/expected.hpp"
#include "qservo/device/link_stats.hpp"

namespace qservo {

/// Time handed to a device [ns since the caller's epoch], monotonic.
using DeviceTime = std::chrono::nanoseconds;

/// Axes a device port may carry; value types use fixed arrays so the cyclic path never
/// allocates. The generic map fits 7 axes below its status block; 8 leaves room for inline
/// maps. (Kinematic chains have at most kMaxJoints, joints/joint_space.hpp, fewer.)
inline constexpr std::size_t kMaxDeviceAxes = 8;

/// Control word bits (register `control`, host → device).
enum class ControlBit : std::uint16_t {
  kEnable = 1u << 0,      ///< level: power stage on and follow the targets
  kFaultReset = 1u << 1,  ///< rising edge: clear a latched fault whose cause is gone
  kQuickStop = 1u << 2,   ///< level: decelerate at the drive's limit and hold
};
/// Every defined control bit; a device rejects other bits as an illegal value.
inline constexpr std::uint16_t kControlMask = 0x0007;

/// Status word bits (register `status`, device → host).
enum class StatusBit : std::uint16_t {
  kEnabled = 1u << 0,    ///< operation enabled: following targets (or quick-stopping)
  kFault = 1u << 1,      ///< a fault is latched; fault_code says which
  kWatchdog = 1u << 2,   ///< the heartbeat watchdog tripped
  kAtLimit = 1u << 3,    ///< an axis is at a travel limit (or a limit fault is latched)
  kMoving = 1u << 4,     ///< an axis is moving
  kQuickStop = 1u << 5,  ///< quick stop active: decelerating or holding
};

[[nodiscard]] constexpr std::uint16_t bits(ControlBit b) noexcept { return static_cast<std::uint16_t>(b); }
[[nodiscard]] constexpr std::uint16_t bits(StatusBit b) noexcept { return static_cast<std::uint16_t>(b); }

/// Fault codes (register `fault_code`). The first fault latched is reported until reset.
enum class FaultCode : std::uint16_t {
  kNone = 0,            ///< no fault
  kWatchdog = 1,        ///< no heartbeat change within watchdog_ms: decelerated and holding
  kFollowingError = 2,  ///< the axis lagged its demand by more than the window
  kLimit = 3,           ///< a target or position beyond a travel limit: stopped
  kDriveFault = 4,      ///< the drive itself failed (power stage, encoder, temperature)
  /// Host side only (never a register value): a drive did not reach the state the host sent it
  /// to within its timeout (the CiA 402 enable sequence); FaultDetail names the step and state.
  kStateTimeout = 5,
};
[[nodiscard]] constexpr const char* to_string(FaultCode f) noexcept {
  switch (f) {
    case FaultCode::kNone: return "none";
    case FaultCode::kWatchdog: return "watchdog";
    case FaultCode::kFollowingError: return "following error";
    case FaultCode::kLimit: return "limit";
    case FaultCode::kDriveFault: return "drive fault";
    case FaultCode::kStateTimeout: return "state not reached";
  }
  return "unknown";
}

/// The drive's state machine, as its status word shows it.
enum class DriveState : std::uint8_t {
  kDisabled = 0,   ///< power stage off; the axis coasts
  kEnabled = 1,    ///< following the targets
  kQuickStop = 2,  ///< decelerating, then holding position (the degraded but safe state)
  kFault = 3,      ///< a fault is latched: decelerating, then holding until a fault reset
};
[[nodiscard]] constexpr const char* to_string(DriveState s) noexcept {
  switch (s) {
    case DriveState::kDisabled: return "disabled";
    case DriveState::kEnabled: return "enabled";
    case DriveState::kQuickStop: return "quick stop";
    case DriveState::kFault: return "fault";
  }
  return "unknown";
}
/// The state a status word describes (fault wins over quick stop over enabled).
[[nodiscard]] constexpr DriveState drive_state(std::uint16_t status) noexcept {
  if (status & bits(StatusBit::kFault)) return DriveState::kFault;
  if (status & bits(StatusBit::kQuickStop)) return DriveState::kQuickStop;
  if (status & bits(StatusBit::kEnabled)) return DriveState::kEnabled;
  return DriveState::kDisabled;
}

/// One cycle's command (the map's host → device block).
struct DeviceCommand {
  std::uint16_t control = 0;                            ///< ControlBit flags
  std::uint16_t heartbeat = 0;                          ///< incremented by the host every cycle
  std::array<double, kMaxDeviceAxes> position_rad{};    ///< target position per axis [rad]
  std::array<double, kMaxDeviceAxes> velocity_rad_s{};  ///< velocity feedforward per axis [rad/s]
};

/// Where a fault sits and what the device said of it, for devices made of one drive per axis
/// (CiA 402). Static text only, so the cyclic path stays allocation-free.
struct FaultDetail {
  std::int8_t axis = -1;        ///< the axis whose drive reported it; -1: the device as a whole
  std::uint8_t unit = 0;        ///< that drive's Modbus unit id; 0: none
  std::uint16_t code = 0;       ///< the drive's own error code (CiA 402 object 0x603F); 0: none read
  const char* step = nullptr;   ///< kStateTimeout: the command not confirmed ("switch on")
  const char* state = nullptr;  ///< the drive's state as it reported it ("ready to switch on")
};

/// One cycle's feedback (the map's device → host block). Distinct from joints' JointState,
/// which is the planner's position and velocity vector.
struct DeviceFeedback {
  std::uint16_t status = 0;                             ///< StatusBit flags
  FaultCode fault = FaultCode::kNone;                   ///< latched fault
  std::uint16_t heartbeat_echo = 0;                     ///< last heartbeat the device received
  std::uint16_t axis_count = 0;                         ///< axes the device reports
  std::array<double, kMaxDeviceAxes> position_rad{};    ///< measured position [rad], 1 mdeg steps
  std::array<double, kMaxDeviceAxes> velocity_rad_s{};  ///< measured velocity [rad/s], 1 mdeg/s steps
  FaultDetail detail{};                                 ///< with a fault: which drive, its code

  [[nodiscard]] bool has(StatusBit b) const noexcept { return (status & bits(b)) != 0; }
  [[nodiscard]] DriveState state() const noexcept { return drive_state(status); }
};

/// Settings written once by configure().
struct DeviceSettings {
  std::uint16_t watchdog_ms = 200;  ///< heartbeat watchdog [ms]; 0 turns it off
};

/// What configure() learned about the device.
struct DeviceInfo {
  std::size_t axis_count = 0;     ///< axes the device reports (matches the model)
  std::uint16_t map_version = 0;  ///< register map version (1 for `generic`; 0 for a profile without one)
  /// How long the device may take, after the enable bit rises, to report enabled [ms]; 0: a
  /// few cycles (a drive that enables at once). A CiA 402 line steps each drive through its
  /// state machine, each step confirmed within its timeout, and reports a timeout itself.
  std::chrono::milliseconds enable_time{0};
};

/// Outcome of one cyclic exchange.
enum class IoResult : std::uint8_t {
  kOk = 0,    ///< exchange done; the state is fresh and the device follows commands
  kHold = 1,  ///< exchange done, but the device is not following (fault, watchdog, quick stop, disabled by fault): hold
              ///< and report
  kMissed = 2,  ///< no valid reply this cycle (dropped, corrupt, late, stale echo): state not updated; retry next cycle
  kLost = 3,    ///< the connection is gone: hold, and configure() again to reconnect
};
[[nodiscard]] constexpr const char* to_string(IoResult r) noexcept {
  switch (r) {
    case IoResult::kOk: return "ok";
    case IoResult::kHold: return "hold";
    case IoResult::kMissed: return "missed";
    case IoResult::kLost: return "lost";
  }
  return "unknown";
}

/// Where a device is in its lifecycle.
enum class Lifecycle : std::uint8_t {
  kUnconfigured = 0,  ///< constructed, or the connection was lost
  kInactive = 1,      ///< configured: contact established, no cyclic exchange
  kActive = 2,        ///< cyclic read/write allowed
};

/// The port every device adapter implements.
class Device {
 public:
  Device() = default;
  virtual ~Device() = default;
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;
  Device(Device&&) = delete;
  Device& operator=(Device&&) = delete;

  /// Establishes contact, checks the map version and axis count, writes the settings.
  /// The error's kind tells kUnreachable (no answer) from kMismatch (wrong map or axis count)
  /// and kInvalid (settings the device refuses); its message says what failed.
  [[nodiscard]] virtual Expected<DeviceInfo> configure(DeviceTime t, const DeviceSettings& settings) = 0;
  /// Starts the cyclic exchange. Precondition: configured.
  [[nodiscard]] virtual IoResult activate(DeviceTime t) = 0;
  /// Disables the drive and stops the cyclic exchange.
  [[nodiscard]] virtual IoResult deactivate(DeviceTime t) = 0;

  /// One cycle at time t: sends `command`, and on kOk or kHold fills `feedback` with what the
  /// device reported after applying it. Precondition: active (else kLost).
  [[nodiscard]] virtual IoResult exchange(DeviceTime t, const DeviceCommand& command,
                                          DeviceFeedback& feedback) noexcept = 0;

  [[nodiscard]] virtual Lifecycle lifecycle() const noexcept = 0;
  [[nodiscard]] virtual std::size_t axis_count() const noexcept = 0;
  /// A snapshot of the link's counters (link_stats.hpp); callable from any thread, lock- and
  /// allocation-free. A device without a link (or that does not count) returns zeros.
  [[nodiscard]] virtual LinkCounters link_counters() const noexcept { return {}; }
};

/// The base of the device adapters (the simulator's SimDevice, the Modbus driver): the state
/// every adapter keeps alike, where it is in its lifecycle and its link's counters, which
/// lifecycle() and link_counters() report. The adapter moves the one and counts into the other.
class DeviceAdapter : public Device {
 public:
  [[nodiscard]] Lifecycle lifecycle() const noexcept final { return lifecycle_; }
  [[nodiscard]] LinkCounters link_counters() const noexcept final { return stats_.snapshot(); }

 protected:
  Lifecycle lifecycle_ = Lifecycle::kUnconfigured;
  LinkStats stats_;
};

}  // namespace qservo
