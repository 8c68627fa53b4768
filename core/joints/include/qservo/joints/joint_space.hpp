#pragma once
// Joint-space value types shared by kinematics, the setpoint limiter, the move generator and
// the planner.
//
// Conventions (tested in tests/core/kinematics_test.cpp, JointSpace.*):
//  - A JointVector holds one value per axis in chain order, base first (2 or 3 entries).
//    Angles are *device* angles [rad]: what the motor sees, model angle + zero offset, the
//    angles the travel limits are written in. JointVector has a fixed capacity of kMaxJoints
//    and never allocates, so it may be built and copied in the control loop.
//  - A continuous (slip-ring) axis has no travel limits and its angle is unwrapped: it may
//    lie anywhere on the real line (720° after two turns), never wrapped back to ±180°.
//  - "Within travel" allows kTravelTolerance [rad] of rounding past a limit, so that a
//    position computed exactly at the limit counts as inside.
#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "qservo/device/device_model.hpp"
#include "qservo/rotation/angles.hpp"

namespace qservo {

/// The most axes any supported kinematics has.
inline constexpr int kMaxJoints = 3;

/// Per-axis values, fixed capacity kMaxJoints, allocation-free.
using JointVector = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxJoints, 1>;

/// Rounding allowed past a travel limit before a position counts as outside [rad] (1e-9 rad
/// is 6e-8 degrees, far below any encoder's resolution).
inline constexpr double kTravelTolerance = 1e-9;

/// A measured or commanded joint state.
struct JointState {
  JointVector position_rad;    ///< device angles [rad]
  JointVector velocity_rad_s;  ///< [rad/s]
};

/// One axis's limits, without the name (the cyclic code needs no strings).
struct AxisLimits {
  double min_rad = 0.0;         ///< travel [rad], device angle; ignored when continuous
  double max_rad = 0.0;         ///< travel [rad], device angle; ignored when continuous
  double max_vel_rad_s = 0.0;   ///< |velocity| limit [rad/s], > 0
  double max_acc_rad_s2 = 0.0;  ///< |acceleration| limit [rad/s²], > 0
  bool continuous = false;      ///< slip ring: no travel limits

  [[nodiscard]] bool within_travel(double x_rad) const noexcept {
    return continuous || (x_rad >= min_rad - kTravelTolerance && x_rad <= max_rad + kTravelTolerance);
  }
  /// The nearest position within travel (x itself on a continuous axis).
  [[nodiscard]] double clamp_to_travel(double x_rad) const noexcept;
};

/// The limits of every axis of a device, chain order.
struct JointLimits {
  std::array<AxisLimits, kMaxJoints> axes{};
  Eigen::Index count = 0;

  [[nodiscard]] Eigen::Index size() const noexcept { return count; }
  [[nodiscard]] const AxisLimits& operator[](Eigen::Index i) const noexcept {
    return axes[static_cast<std::size_t>(i)];
  }
  [[nodiscard]] AxisLimits& operator[](Eigen::Index i) noexcept { return axes[static_cast<std::size_t>(i)]; }
  [[nodiscard]] bool within_travel(const JointVector& x_rad) const noexcept;
};

/// The limits of a validated device model.
[[nodiscard]] JointLimits joint_limits(const DeviceModel& model);

/// How an angle was placed on an axis by unwrap_within_travel.
enum class Unwrap : std::uint8_t {
  kWithinTravel = 0,   ///< a representative inside the travel limits, the nearest to the reference
  kOutsideTravel = 1,  ///< no representative fits the travel; the one nearest the range is returned
};

struct UnwrappedAngle {
  double angle_rad;
  Unwrap placement;
};

/// Places `angle_rad` (any representative) on an axis: on a continuous axis the one nearest
/// the reference; on a limited axis the one nearest the reference among those within travel
/// (cable wrap), or, when none is, the one nearest the travel range.
[[nodiscard]] UnwrappedAngle unwrap_within_travel(double angle_rad, double reference_rad,
                                                  const AxisLimits& limits) noexcept;

}  // namespace qservo
