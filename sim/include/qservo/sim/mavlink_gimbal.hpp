#pragma once
// sim::MavlinkGimbal: a MAVLink gimbal device (Gimbal Protocol v2) over the simulated drive
// dynamics, as qservo-sim serves it on UDP or a pty (ByteServer). The counterpart of
// drivers::MavlinkGimbalDevice; both share the codec (core/protocol/include/qservo/protocol/mavlink.hpp).
//
// Conventions:
//  - Its own ids are the device file's target_system/target_component (default 1/154); it
//    takes commands addressed to them (component 0 = all) and answers whoever sent them.
//  - Unasked: HEARTBEAT once a second (MAV_TYPE_GIMBAL, MAV_AUTOPILOT_INVALID, ACTIVE once a
//    manager's SET_ATTITUDE drives it, STANDBY before), GIMBAL_DEVICE_ATTITUDE_STATUS every
//    interval (5 Hz until MAV_CMD_SET_MESSAGE_INTERVAL 511 sets another, up to an hour; -1 stops it).
//  - MAV_CMD_REQUEST_MESSAGE 512 for GIMBAL_DEVICE_INFORMATION: COMMAND_ACK accepted, then the
//    information (vendor "qservo", model "qservo-sim gimbal", the device file's travel in
//    MAVLink's angles, NaN for a continuous axis, cap flags for the axes it has, their locks,
//    and SUPPORTS_INFINITE_YAW with a continuous yaw). Other commands: COMMAND_ACK unsupported.
//  - GIMBAL_DEVICE_SET_ATTITUDE: q (FRD) back to FLU, IK to joint targets nearest the current
//    position, joint rates from the angular velocity (zero when NaN); the drive is enabled by
//    the first one. The drive holds its last target when they stop (its watchdog is off: a
//    gimbal without a manager holds).
//  - Status: FK of the drive's feedback in FRD, its angular velocity through the Jacobian,
//    delta_yaw NaN; failure flags: a latched drive fault -> MOTOR_ERROR (a limit fault ->
//    SOFTWARE_ERROR); AT_*_LIMIT for an axis within 0.1° of its travel; NO_MANAGER until a
//    manager's heartbeat arrives.
//  - Reply faults and "stop answering" belong to the wire (ByteServer); the plan's timed faults
//    (drive fault, frozen feedback) fire here on the device's clock.
#include <memory>
#include <optional>

#include "qservo/base/expected.hpp"
#include "qservo/device/device_model.hpp"
#include "qservo/joints/kinematics.hpp"
#include "qservo/protocol/mavlink.hpp"
#include "qservo/sim/byte_device.hpp"
#include "qservo/sim/drive.hpp"
#include "qservo/sim/fault_plan.hpp"
#include "qservo/sim/sim_params.hpp"

namespace qservo::sim {

/// The attitude status rate before a manager asks for another [Hz] (the message's advice: a
/// low regular rate, e.g. 5 Hz).
inline constexpr double kDefaultStatusHz = 5.0;

class MavlinkGimbal final : public ByteDevice {
 public:
  [[nodiscard]] static Expected<std::unique_ptr<MavlinkGimbal>> create(const DeviceModel& model,
                                                                       const SimParams& params,
                                                                       const mavlink::GimbalSettings& settings,
                                                                       const FaultPlan& faults = {},
                                                                       DeviceTime start = DeviceTime{0});

  void receive(DeviceTime t, std::span<const std::uint8_t> in, ByteReplies& out) override;
  void advance(DeviceTime t, ByteReplies& out) override;
  void report() override;
  [[nodiscard]] DeviceFeedback feedback() const noexcept override { return drive_.feedback(); }
  [[nodiscard]] const char* describe() const noexcept override { return "MAVLink gimbal device (Gimbal Protocol v2)"; }

  /// For tests: the drive, the status interval (0: off), the setpoints taken.
  [[nodiscard]] const Drive& drive() const noexcept { return drive_; }
  [[nodiscard]] DeviceTime status_interval() const noexcept { return interval_; }
  [[nodiscard]] std::uint64_t setpoints() const noexcept { return setpoints_; }
  [[nodiscard]] const mavlink::GimbalDeviceSetAttitude& last_setpoint() const noexcept { return last_set_; }
  [[nodiscard]] const mavlink::GimbalDeviceInformation& information() const noexcept { return info_; }

 private:
  MavlinkGimbal(const DeviceModel& model, const KinematicChain& chain, const SimParams& params,
                const mavlink::GimbalSettings& settings, const FaultPlan& faults, DeviceTime start);
  template <typename M>
  void emit(const M& m, ByteReplies& out);
  void take(DeviceTime t, const mavlink::Frame& f, ByteReplies& out);
  void ack(std::uint16_t command, mavlink::MavResult r, ByteReplies& out);
  [[nodiscard]] mavlink::GimbalDeviceAttitudeStatus status(DeviceTime t) const noexcept;
  [[nodiscard]] std::uint32_t failure_flags() const noexcept;

  DeviceModel model_;
  KinematicChain chain_;
  mavlink::GimbalSettings settings_;
  Drive drive_;
  FaultInjector faults_;
  mavlink::Parser parser_;
  mavlink::Sender sender_;
  mavlink::GimbalDeviceInformation info_{};
  std::uint8_t manager_sys_ = 0, manager_comp_ = 0;  ///< who to address statuses to (0: broadcast)
  bool manager_heard_ = false;
  DeviceTime interval_{};
  std::optional<DeviceTime> next_status_;
  std::optional<DeviceTime> next_heartbeat_;
  std::uint16_t heartbeat_counter_ = 0;
  std::uint64_t setpoints_ = 0;
  mavlink::GimbalDeviceSetAttitude last_set_{};
  std::uint16_t flags_ = 0;
  // report(): what changed since the last call.
  std::uint32_t reported_failures_ = 0;
  std::uint64_t reported_setpoints_ = 0;
  std::uint32_t reported_bad_ = 0;
  bool reported_manager_ = false;
};

}  // namespace qservo::sim
