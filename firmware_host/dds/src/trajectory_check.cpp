#include "qservo/dds/trajectory_check.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string_view>

#include "qservo/interpolation/program.hpp"

namespace qservo::ros {
namespace {

constexpr std::uint32_t kNanosecPerSec = 1'000'000'000u;
/// Longest piece of a peer's name quoted back in a message.
constexpr std::size_t kMaxQuoted = 64;

/// A peer's name for a message: at most kMaxQuoted bytes, anything but printable ASCII as '?'
/// (the message goes to the log).
std::string quoted(std::string_view name) {
  std::string q = "'";
  for (const char c : name.substr(0, kMaxQuoted)) q.push_back(c >= 0x20 && c < 0x7f ? c : '?');
  if (name.size() > kMaxQuoted) q.append("...");
  return q + "'";
}

std::string number(double x, int decimals) {
  char text[48];
  std::snprintf(text, sizeof text, "%.*f", decimals, x);
  return text;
}

std::string deg(double rad) { return number(rad * 180.0 / std::numbers::pi, 3) + "°"; }

std::string indexed(const char* field, std::size_t i) { return std::string(field) + "[" + std::to_string(i) + "]"; }

std::string point_field(std::size_t i, const char* member) { return indexed("points", i) + "." + member; }

std::string axis_list(const std::vector<std::string>& axis_names) {
  std::string list;
  for (const std::string& a : axis_names) list += (list.empty() ? "" : ", ") + a;
  return list;
}

/// The time in seconds, or the error of `field`.
Expected<double> seconds(const RosTime& t, const std::string& field) {
  if (t.nanosec >= kNanosecPerSec)
    return fail_at(field, "nanosec " + std::to_string(t.nanosec) + " is not below 1000000000");
  if (t.sec < 0) return fail_at(field, "is negative (sec " + std::to_string(t.sec) + ")");
  return static_cast<double>(t.sec) + static_cast<double>(t.nanosec) * 1e-9;
}

/// Checks one of a point's optional per-joint vectors: empty, or one finite value per name.
Expected<bool> check_optional(const std::vector<double>& values, std::size_t joints, std::size_t point,
                              const char* member) {
  if (values.empty()) return true;
  const std::string field = point_field(point, member);
  if (values.size() != joints)
    return fail_at(field, "has " + std::to_string(values.size()) + " values for " + std::to_string(joints) +
                              " joint names (give none or one per joint)");
  for (std::size_t k = 0; k < values.size(); ++k)
    if (!std::isfinite(values[k])) return fail_at(indexed(field.c_str(), k), "is not finite");
  return true;
}

}  // namespace

Expected<TrajectoryGoal> check_trajectory(const JointTrajectory& trajectory, const std::vector<std::string>& axis_names,
                                          const JointLimits& limits, double now_realtime_s) {
  const std::size_t axes = axis_names.size();
  if (axes == 0 || axes > static_cast<std::size_t>(kMaxJoints) || static_cast<Eigen::Index>(axes) != limits.size())
    return fail("the device's axis names and limits disagree", ErrorKind::kFailed);

  // The controller's checks first: names, then points; the device's travel last.
  if (trajectory.points.empty()) return fail_at("points", "is empty (a goal needs at least one point)");
  if (trajectory.points.size() > kMaxTrajectoryPoints)
    return fail_at("points", "has " + std::to_string(trajectory.points.size()) + " points, at most " +
                                 std::to_string(kMaxTrajectoryPoints));

  const std::vector<std::string>& names = trajectory.joint_names;
  if (names.empty()) return fail_at("joint_names", "is empty (give every axis: " + axis_list(axis_names) + ")");
  // axis_of[k]: the axis joint_names[k] names.
  std::array<std::size_t, kMaxJoints> axis_of{};
  std::array<bool, kMaxJoints> named{};
  for (std::size_t k = 0; k < names.size(); ++k) {
    std::size_t axis = axes;
    for (std::size_t a = 0; a < axes; ++a)
      if (names[k] == axis_names[a]) axis = a;
    if (axis == axes)
      return fail_at(indexed("joint_names", k),
                     quoted(names[k]) + " is not an axis of this device (its axes: " + axis_list(axis_names) + ")");
    if (named[axis]) {
      std::size_t first = 0;
      while (names[first] != names[k]) ++first;
      return fail_at(indexed("joint_names", k),
                     quoted(names[k]) + " is given twice (also joint_names[" + std::to_string(first) + "])");
    }
    named[axis] = true;
    axis_of[k] = axis;
  }
  if (names.size() != axes) {
    std::string missing;
    for (std::size_t a = 0; a < axes; ++a)
      if (!named[a]) missing += (missing.empty() ? "" : ", ") + axis_names[a];
    return fail_at("joint_names", "names " + std::to_string(names.size()) + " of the " + std::to_string(axes) +
                                      " axes; missing " + missing + " (partial goals are refused: give every axis)");
  }

  TrajectoryGoal goal;
  goal.times_s.reserve(trajectory.points.size());
  goal.positions_rad.reserve(trajectory.points.size());
  for (std::size_t i = 0; i < trajectory.points.size(); ++i) {
    const TrajectoryPoint& p = trajectory.points[i];
    const std::string positions_field = point_field(i, "positions");
    if (p.positions.size() != names.size())
      return fail_at(positions_field, "has " + std::to_string(p.positions.size()) + " values for " +
                                          std::to_string(names.size()) + " joint names");
    for (std::size_t k = 0; k < p.positions.size(); ++k)
      if (!std::isfinite(p.positions[k])) return fail_at(indexed(positions_field.c_str(), k), "is not finite");
    if (auto ok = check_optional(p.velocities, names.size(), i, "velocities"); !ok) return ok.error();
    if (auto ok = check_optional(p.accelerations, names.size(), i, "accelerations"); !ok) return ok.error();

    const std::string time_field = point_field(i, "time_from_start");
    const Expected<double> t = seconds(p.time_from_start, time_field);
    if (!t) return t.error();
    if (!goal.times_s.empty() && *t <= goal.times_s.back())
      return fail_at(time_field, number(*t, 9) + " s is not after the previous point's " +
                                     number(goal.times_s.back(), 9) + " s (times must increase strictly)");
    if (*t > kMaxProgramDuration)
      return fail_at(time_field, number(*t, 3) + " s is longer than the longest program (" +
                                     number(kMaxProgramDuration, 0) + " s)");
    goal.times_s.push_back(*t);

    std::array<double, kMaxJoints> at{};
    for (std::size_t k = 0; k < names.size(); ++k) at[axis_of[k]] = p.positions[k];
    goal.positions_rad.push_back(at);
  }
  if (goal.times_s.back() <= 0.0)
    return fail_at(point_field(trajectory.points.size() - 1, "time_from_start"),
                   "the last point must come after the start (time_from_start > 0)");

  // The device's travel.
  for (std::size_t i = 0; i < goal.positions_rad.size(); ++i) {
    for (std::size_t k = 0; k < names.size(); ++k) {
      const AxisLimits& axis = limits[static_cast<Eigen::Index>(axis_of[k])];
      const double x = goal.positions_rad[i][axis_of[k]];
      if (!axis.within_travel(x))
        return fail_at(indexed(point_field(i, "positions").c_str(), k),
                       axis_names[axis_of[k]] + " at " + deg(x) + " is outside its travel [" + deg(axis.min_rad) +
                           ", " + deg(axis.max_rad) + "]");
    }
  }

  // When to start.
  const RosTime& stamp = trajectory.stamp;
  if (stamp.sec != 0 || stamp.nanosec != 0) {
    const Expected<double> start = seconds(stamp, "header.stamp");
    if (!start) return start.error();
    const double late_s = now_realtime_s - *start;
    if (late_s > kStampGrace_s)
      return fail_at("header.stamp",
                     "is " + number(late_s, 3) + " s in the past (give a zero stamp to start now, or a time to come)");
    if (late_s < 0.0) {
      goal.start_now = false;
      goal.start_realtime_s = *start;
    }
  }
  return goal;
}

}  // namespace qservo::ros
