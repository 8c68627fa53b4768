#pragma once
// A trajectory_msgs/JointTrajectory at the DDS boundary (docs/guide/ros2.md,
// /NS/joint_trajectory): a plain C++ mirror of the message, checked as ROS 2's
// joint_trajectory_controller checks a goal, then against the device's travel. Pure (no DDS);
// the fuzz target dds_trajectory drives it.
//
// Refused, each with the field path of the message ("joint_names[2]", "points[3].positions[1]",
// "points[0].time_from_start", "header.stamp"):
//  - no points, or more than kMaxTrajectoryPoints;
//  - joint_names empty, a name given twice, a name that is not an axis (the message lists the
//    axes), or not every axis (partial goals are refused, as by the controller's default);
//  - a point whose positions are not one per name, whose velocities or accelerations are
//    neither empty nor one per name, or with a value that is not finite;
//  - a time_from_start with nanosec >= 1e9 or negative, times not strictly increasing, a last
//    time not after the start, or one past core's longest program (kMaxProgramDuration);
//  - a position outside its axis's travel (the message in degrees);
//  - a header.stamp with nanosec >= 1e9 or negative, or more than kStampGrace_s in the past.
//    Zero means "now"; so does a stamp within the grace (the time the sample took to arrive).
// Velocities and accelerations given are checked finite only: the daemon checks speed against
// the limits when it plans the motion.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "qservo/base/expected.hpp"
#include "qservo/joints/joint_space.hpp"

namespace qservo::ros {

/// builtin_interfaces/Time and Duration.
struct RosTime {
  std::int32_t sec = 0;
  std::uint32_t nanosec = 0;
};

/// trajectory_msgs/JointTrajectoryPoint (effort left out: the daemon has no use for it).
struct TrajectoryPoint {
  std::vector<double> positions, velocities, accelerations;
  RosTime time_from_start;
};

/// trajectory_msgs/JointTrajectory (header.frame_id left out).
struct JointTrajectory {
  RosTime stamp;  ///< header.stamp
  std::vector<std::string> joint_names;
  std::vector<TrajectoryPoint> points;
};

inline constexpr std::size_t kMaxTrajectoryPoints = 10000;
inline constexpr double kStampGrace_s = 0.05;  ///< a stamp this little in the past counts as now (transport latency)

/// A checked goal, in the device's terms.
struct TrajectoryGoal {
  bool start_now = true;          ///< header.stamp zero (or within the grace): start on arrival
  double start_realtime_s = 0.0;  ///< else the CLOCK_REALTIME start [s]
  std::vector<double> times_s;    ///< each point's time_from_start [s]: strictly increasing, last > 0
  std::vector<std::array<double, kMaxJoints>> positions_rad;  ///< each point in the device's axis (chain) order
};

/// Checks `trajectory` for the device whose axes (chain order) are `axis_names` with `limits`,
/// at CLOCK_REALTIME `now_realtime_s` [s].
[[nodiscard]] Expected<TrajectoryGoal> check_trajectory(const JointTrajectory& trajectory,
                                                        const std::vector<std::string>& axis_names,
                                                        const JointLimits& limits, double now_realtime_s);

}  // namespace qservo::ros
