#pragma once
// What a device is: its kinematic chain, each axis's limits and its control rate. Value types
// only; the device file loader (firmware_host) fills them and validate() checks them once.
// How the device is reached and where its registers are is protocol (qservo/protocol).
//
// Conventions:
//  - Axes are listed in chain order, base first. Each axis's unit vector is expressed in the
//    previous link's frame at zero joint angles (for the base axis: the world frame).
//  - The body frame has the boresight on +x and +z up at zero joint angles (docs/reference/device-file.md).
//  - Joint angles are radians internally; files and registers speak degrees and millidegrees.
//  - zero_offset_rad is added to the model's joint angle to get the device's angle:
//    device = model + offset. Limits are in the device's angles (what the motor sees).
//  - A continuous (slip-ring) axis has no travel limits; min/max are ignored for it.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "qservo/base/expected.hpp"
#include "qservo/rotation/quaternion.hpp"

namespace qservo {

/// Kinematic chain types.
enum class Kinematics : std::uint8_t {
  kPanTilt = 0,  ///< 2 axes: pan about world z, tilt about the panned y
  kGimbal3 = 1,  ///< 3 axes, e.g. yaw-roll-pitch (camera gimbals) or yaw-pitch-roll
  kWrist3 = 2,   ///< 3 axes, e.g. roll-pitch-roll
};
[[nodiscard]] const char* to_string(Kinematics k) noexcept;
/// Axis count a chain type requires.
[[nodiscard]] std::size_t axis_count(Kinematics k) noexcept;

struct AxisSpec {
  std::string name;              ///< used in CSV headers and messages
  Vec3 axis;                     ///< unit rotation axis in the previous link's frame
  double min_rad = 0.0;          ///< travel limit [rad], device angle
  double max_rad = 0.0;          ///< travel limit [rad], device angle
  double max_vel_rad_s = 0.0;    ///< |velocity| limit [rad/s], > 0
  double max_acc_rad_s2 = 0.0;   ///< |acceleration| limit [rad/s²], > 0
  double zero_offset_rad = 0.0;  ///< device angle at the model's zero [rad]
  bool continuous = false;       ///< slip ring: no travel limits
};

struct DeviceModel {
  std::string name;
  Kinematics kinematics = Kinematics::kPanTilt;
  std::vector<AxisSpec> axes;  ///< chain order, base first
  double rate_hz = 100.0;      ///< control rate [Hz]
};

/// Checks the invariants every later stage trusts: axis count matches the kinematics, unit
/// axes (normalises them), min < max, positive velocity and acceleration limits, a positive
/// rate. The error names the field. The chain's geometry is checked by KinematicChain::build
/// (joints), how the device is reached by protocol's validate().
[[nodiscard]] Expected<DeviceModel> validate(DeviceModel model);

}  // namespace qservo
