// A JointTrajectory goal at the DDS boundary (trajectory_check.hpp), on the shipped camera
// gimbal (yaw continuous, roll ±45°, pitch -100°..120°): what is accepted and how it maps onto
// the axes, every refusal with its field, and the stamp rules at an injected time.
#include "qservo/dds/trajectory_check.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "qservo/config/device_file.hpp"

namespace qservo::ros {
namespace {

constexpr double kNow = 1797552000.0;  // CLOCK_REALTIME of the tests [s]
constexpr double kDeg = std::numbers::pi / 180.0;

class TrajectoryCheck : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto config = host::load_device_file(std::string(QSERVO_CONFIG_DIR) + "/devices/gimbal3.yaml");
    ASSERT_TRUE(config) << config.error().what();
    for (const AxisSpec& a : config->model.axes) axes_.push_back(a.name);
    ASSERT_EQ(axes_, (std::vector<std::string>{"yaw", "roll", "pitch"}));
    limits_ = joint_limits(config->model);
  }

  /// A valid goal: two points, names in chain order, stamp zero.
  static JointTrajectory valid() {
    JointTrajectory t;
    t.joint_names = {"yaw", "roll", "pitch"};
    t.points.push_back({{0.1, 0.2, 0.3}, {}, {}, RosTime{0, 500'000'000}});
    t.points.push_back({{0.4, -0.5, 0.6}, {0.0, 0.0, 0.0}, {1.0, 2.0, 3.0}, RosTime{2, 0}});
    return t;
  }

  [[nodiscard]] Expected<TrajectoryGoal> check(const JointTrajectory& t, double now = kNow) const {
    return check_trajectory(t, axes_, limits_, now);
  }

  /// The refusal of `t`: its field, and that its message has `words`.
  void expect_refused(const JointTrajectory& t, const std::string& field, const std::string& words,
                      double now = kNow) const {
    const auto goal = check(t, now);
    ASSERT_FALSE(goal) << "accepted; expected a refusal at " << field;
    EXPECT_EQ(goal.error().field, field) << goal.error().what();
    EXPECT_NE(goal.error().message.find(words), std::string::npos) << goal.error().what();
    EXPECT_EQ(goal.error().kind, ErrorKind::kInvalid);
  }

  std::vector<std::string> axes_;
  JointLimits limits_;
};

TEST_F(TrajectoryCheck, AcceptsAValidGoalAndStartsItNow) {
  const auto goal = check(valid());
  ASSERT_TRUE(goal) << goal.error().what();
  EXPECT_TRUE(goal->start_now);
  EXPECT_EQ(goal->times_s, (std::vector<double>{0.5, 2.0}));
  ASSERT_EQ(goal->positions_rad.size(), 2u);
  EXPECT_EQ(goal->positions_rad[0][0], 0.1);
  EXPECT_EQ(goal->positions_rad[0][1], 0.2);
  EXPECT_EQ(goal->positions_rad[1][2], 0.6);
}

TEST_F(TrajectoryCheck, MapsNamesInAnyOrderOntoTheAxes) {
  JointTrajectory t;
  t.joint_names = {"pitch", "yaw", "roll"};
  t.points.push_back({{0.3, 0.1, 0.2}, {}, {}, RosTime{1, 0}});
  const auto goal = check(t);
  ASSERT_TRUE(goal) << goal.error().what();
  ASSERT_EQ(goal->positions_rad.size(), 1u);
  EXPECT_EQ(goal->positions_rad[0][0], 0.1);  // yaw
  EXPECT_EQ(goal->positions_rad[0][1], 0.2);  // roll
  EXPECT_EQ(goal->positions_rad[0][2], 0.3);  // pitch
  EXPECT_EQ(goal->times_s, std::vector<double>{1.0});
}

TEST_F(TrajectoryCheck, RefusesMissingOrTooManyPoints) {
  JointTrajectory t = valid();
  t.points.clear();
  expect_refused(t, "points", "empty");
  t = valid();
  t.points.resize(kMaxTrajectoryPoints + 1, t.points.back());
  expect_refused(t, "points", "at most 10000");
}

TEST_F(TrajectoryCheck, RefusesJointNamesThatAreNotExactlyTheAxes) {
  JointTrajectory t = valid();
  t.joint_names.clear();
  expect_refused(t, "joint_names", "yaw, roll, pitch");
  t = valid();
  t.joint_names[2] = "tilt";
  expect_refused(t, "joint_names[2]", "'tilt' is not an axis of this device (its axes: yaw, roll, pitch)");
  t = valid();
  t.joint_names[2] = "yaw";
  expect_refused(t, "joint_names[2]", "'yaw' is given twice (also joint_names[0])");
  t = valid();  // a partial goal
  t.joint_names = {"pitch", "yaw"};
  for (TrajectoryPoint& p : t.points) p.positions.resize(2), p.velocities.clear(), p.accelerations.clear();
  expect_refused(t, "joint_names", "missing roll");
  t.joint_names = {std::string(1000, 'x')};  // a long unknown name is quoted short
  const auto goal = check(t);
  ASSERT_FALSE(goal);
  EXPECT_LT(goal.error().message.size(), 200u);
  t.joint_names = {"p\xff\nq"};  // quoted as printable ASCII (the message goes to the log)
  expect_refused(t, "joint_names[0]", "'p??q' is not an axis");
}

TEST_F(TrajectoryCheck, RefusesPointsOfTheWrongSize) {
  JointTrajectory t = valid();
  t.points[1].positions.pop_back();
  expect_refused(t, "points[1].positions", "has 2 values for 3 joint names");
  t = valid();
  t.points[1].velocities = {1.0};
  expect_refused(t, "points[1].velocities", "has 1 values for 3");
  t = valid();
  t.points[0].accelerations = {1.0, 2.0, 3.0, 4.0};
  expect_refused(t, "points[0].accelerations", "has 4 values for 3");
}

TEST_F(TrajectoryCheck, RefusesValuesThatAreNotFinite) {
  for (const double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                           -std::numeric_limits<double>::infinity()}) {
    JointTrajectory t = valid();
    t.points[1].positions[1] = bad;
    expect_refused(t, "points[1].positions[1]", "not finite");
    t = valid();
    t.points[1].velocities[2] = bad;
    expect_refused(t, "points[1].velocities[2]", "not finite");
    t = valid();
    t.points[1].accelerations[0] = bad;
    expect_refused(t, "points[1].accelerations[0]", "not finite");
    t = valid();
    t.points[0].positions[0] = bad;  // continuous yaw: no travel, still finite only
    expect_refused(t, "points[0].positions[0]", "not finite");
  }
}

TEST_F(TrajectoryCheck, RefusesTimesThatAreMalformedOrDoNotIncrease) {
  JointTrajectory t = valid();
  t.points[0].time_from_start = RosTime{0, 1'000'000'000u};
  expect_refused(t, "points[0].time_from_start", "nanosec 1000000000");
  t = valid();
  t.points[0].time_from_start = RosTime{-1, 0};
  expect_refused(t, "points[0].time_from_start", "negative");
  t = valid();
  t.points[1].time_from_start = RosTime{0, 500'000'000};  // equal to point 0's
  expect_refused(t, "points[1].time_from_start", "not after the previous point");
  t.points[1].time_from_start = RosTime{0, 400'000'000};
  expect_refused(t, "points[1].time_from_start", "not after the previous point");
  t = valid();
  t.points.resize(1);
  t.points[0].time_from_start = RosTime{0, 0};
  expect_refused(t, "points[0].time_from_start", "after the start");
  t = valid();
  t.points[1].time_from_start = RosTime{1'000'001, 0};
  expect_refused(t, "points[1].time_from_start", "longest program");
  // A first point at 0 is fine when a later one comes after it.
  t = valid();
  t.points[0].time_from_start = RosTime{0, 0};
  EXPECT_TRUE(check(t));
}

TEST_F(TrajectoryCheck, RefusesPositionsOutsideTravelNamingTheAxisInDegrees) {
  JointTrajectory t = valid();
  t.joint_names = {"pitch", "roll", "yaw"};
  t.points[1].positions = {0.0, 46.0 * kDeg, 0.0};
  expect_refused(t, "points[1].positions[1]", "roll at 46.000° is outside its travel [-45.000°, 45.000°]");
  t.points[1].positions = {-101.0 * kDeg, 0.0, 0.0};
  expect_refused(t, "points[1].positions[0]", "pitch at -101.000° is outside its travel [-100.000°, 120.000°]");
  // At the limit is inside; the continuous yaw has no travel.
  t.points[1].positions = {120.0 * kDeg, -45.0 * kDeg, 7200.0 * kDeg};
  EXPECT_TRUE(check(t));
}

TEST_F(TrajectoryCheck, StampRules) {
  JointTrajectory t = valid();
  // In the future: start then.
  t.stamp = RosTime{static_cast<std::int32_t>(kNow) + 3, 250'000'000};
  auto goal = check(t);
  ASSERT_TRUE(goal) << goal.error().what();
  EXPECT_FALSE(goal->start_now);
  EXPECT_DOUBLE_EQ(goal->start_realtime_s, kNow + 3.25);
  // Within the grace of now (the sample's transport): now.
  t.stamp = RosTime{static_cast<std::int32_t>(kNow), 0};
  goal = check(t, kNow + 0.04);
  ASSERT_TRUE(goal) << goal.error().what();
  EXPECT_TRUE(goal->start_now);
  // Further in the past: refused, even when the goal would not yet have ended.
  expect_refused(t, "header.stamp", "0.060 s in the past", kNow + 0.06);
  expect_refused(t, "header.stamp", "in the past", kNow + 10.0);
  // Malformed.
  t.stamp = RosTime{static_cast<std::int32_t>(kNow) + 3, 1'000'000'000u};
  expect_refused(t, "header.stamp", "nanosec");
  t.stamp = RosTime{-5, 0};
  expect_refused(t, "header.stamp", "negative");
  // Zero: now, whatever the clock says.
  t.stamp = RosTime{};
  goal = check(t, 0.0);
  ASSERT_TRUE(goal);
  EXPECT_TRUE(goal->start_now);
}

TEST_F(TrajectoryCheck, RefusesWhenTheDevicesNamesAndLimitsDisagree) {
  const std::vector<std::string> two = {"yaw", "roll"};
  const auto goal = check_trajectory(valid(), two, limits_, kNow);
  ASSERT_FALSE(goal);
  EXPECT_EQ(goal.error().kind, ErrorKind::kFailed);
}

}  // namespace
}  // namespace qservo::ros
