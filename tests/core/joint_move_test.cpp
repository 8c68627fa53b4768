// The move generator: from random measured states (position and velocity) it reaches the
// target at rest, all axes together, without exceeding a limit; stops decelerate to rest
// within the acceleration limits; known durations; bad input refused.
#include "qservo/planning/joint_move.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/test_devices.hpp"
#include "qservo/base/units.hpp"
#include "support/seeded.hpp"

namespace qservo::test {
namespace {

JointLimits one_axis(double v_max, double a_max) {
  JointLimits lim;
  lim.count = 1;
  lim[0] = AxisLimits{-100, 100, v_max, a_max, false};
  return lim;
}

JointVector scalar(double x) { return JointVector::Constant(1, x); }

// Samples a move at `rate_hz` and checks, on the samples themselves and on their discrete
// steps, what the device would see.
void expect_move_within_limits(const JointMove& move, const JointState& from, const JointLimits& lim, double rate_hz) {
  const double dt = 1.0 / rate_hz;
  const auto steps = static_cast<int>(std::ceil(move.duration() / dt)) + 2;
  JointVector prev = from.position_rad;
  JointVector prev_v = from.velocity_rad_s;
  const double overspeed = from.velocity_rad_s.cwiseAbs().maxCoeff();
  for (int k = 1; k <= steps; ++k) {
    const JointState s = move.sample(k * dt);
    const JointVector v = (s.position_rad - prev) / dt;
    for (Eigen::Index i = 0; i < lim.size(); ++i) {
      const double v_cap = std::max(lim[i].max_vel_rad_s, std::abs(from.velocity_rad_s[i]));
      ASSERT_LE(std::abs(s.velocity_rad_s[i]), v_cap * (1 + kLimitSlack)) << "axis " << i << " t " << k * dt;
      ASSERT_LE(std::abs(v[i]), v_cap * (1 + kLimitSlack)) << "axis " << i << " t " << k * dt;
      // The first step starts from the measured velocity itself, which moves by at most a dt/2.
      ASSERT_LE(std::abs(v[i] - prev_v[i]), lim[i].max_acc_rad_s2 * dt * (1 + 1e-6) + 1e-12)
          << "axis " << i << " t " << k * dt << " overspeed " << overspeed;
    }
    prev_v = v;
    prev = s.position_rad;
  }
  const JointState end = move.sample(move.duration());
  EXPECT_EQ(end.position_rad, move.target());
  EXPECT_EQ(end.velocity_rad_s, JointVector::Zero(lim.size()));
}

TEST(JointMove, KnownDurations) {
  // Rest to rest 1 rad at v = 1, a = 1: accelerate 1 s, cruise 0, brake 1 s... trapezoid
  // with zero cruise: 2 s. A quarter of that distance never reaches v: 2 √(0.25) = 1 s.
  const JointLimits lim = one_axis(1, 1);
  const JointState rest{scalar(0), scalar(0)};
  EXPECT_NEAR(JointMove::plan(rest, scalar(1), lim)->duration(), 2.0, 1e-12);
  EXPECT_NEAR(JointMove::plan(rest, scalar(0.25), lim)->duration(), 1.0, 1e-12);
  EXPECT_NEAR(JointMove::plan(rest, scalar(3), lim)->duration(), 4.0, 1e-12);  // 1 + 2 cruise + 1
  // Moving at 1 toward a target exactly one braking distance (0.5) away: brake, 1 s.
  const JointState moving{scalar(0), scalar(1)};
  EXPECT_NEAR(JointMove::plan(moving, scalar(0.5), lim)->duration(), 1.0, 1e-9);
  // Moving at 1 away from a target at 0: brake (1 s, to 0.5), come back 0.5 (2 √0.5 s).
  EXPECT_NEAR(JointMove::plan(moving, scalar(0), lim)->duration(), 1.0 + 2.0 * std::sqrt(0.5), 1e-9);
  // A stop from 1 at a = 1 takes 1 s and ends half a unit on.
  const JointMove stop = JointMove::stop(moving, lim);
  EXPECT_NEAR(stop.duration(), 1.0, 1e-15);
  EXPECT_NEAR(stop.target()[0], 0.5, 1e-15);
}

TEST(JointMove, FromRandomStatesReachesTheTargetAtRestWithinLimits) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (const DeviceModel& m : test::all_devices()) {
    SCOPED_TRACE(m.name);
    const JointLimits lim = joint_limits(m);
    for (int it = 0; it < test::iterations() / 4 + 1; ++it) {
      JointState from{JointVector(lim.size()), JointVector(lim.size())};
      JointVector target(lim.size());
      for (Eigen::Index i = 0; i < lim.size(); ++i) {
        const AxisLimits& a = lim[i];
        const double lo = a.continuous ? -7.0 : a.min_rad;
        const double hi = a.continuous ? 7.0 : a.max_rad;
        from.position_rad[i] = uniform(rng, lo, hi);
        target[i] = uniform(rng, lo, hi);
        // Some measured states are at rest, some moving, a few faster than the limit.
        const double f = it % 4 == 0 ? 0.0 : (it % 4 == 3 ? 1.3 : 1.0);
        from.velocity_rad_s[i] = f * uniform(rng, -a.max_vel_rad_s, a.max_vel_rad_s);
      }
      auto move = JointMove::plan(from, target, lim);
      ASSERT_TRUE(move) << move.error().what();
      const double rate = it % 2 ? 250.0 : 1000.0;
      expect_move_within_limits(*move, from, lim, rate);
      if (::testing::Test::HasFailure()) return;
      // Synchronised: every axis that had to move is still on its way just before the end.
      const JointState before = move->sample(move->duration() - 1e-3);
      for (Eigen::Index i = 0; i < lim.size(); ++i) {
        if (std::abs(target[i] - from.position_rad[i]) > 1e-3) {
          EXPECT_NE(before.position_rad[i], target[i]) << i;
        }
      }
    }
  }
}

TEST(JointMove, FromRestIsAStraightLineInJointSpace) {
  const JointLimits lim = joint_limits(test::wrist_roll_pitch_roll());
  JointState from{JointVector(3), JointVector::Zero(3)};
  from.position_rad << 0.1, -0.2, 3.0;
  JointVector target(3);
  target << -1.0, 0.9, -2.0;
  const auto move = JointMove::plan(from, target, lim);
  ASSERT_TRUE(move);
  const JointVector delta = target - from.position_rad;
  for (double t = 0; t < move->duration(); t += 0.01) {
    const JointVector s = (move->sample(t).position_rad - from.position_rad).cwiseQuotient(delta);
    EXPECT_NEAR(s[0], s[1], 1e-12);
    EXPECT_NEAR(s[0], s[2], 1e-12);
  }
  // The slowest axis is at its limit: roll2 moves 5 rad at 300°/s, 1200°/s².
  const double v = lim[2].max_vel_rad_s, a = lim[2].max_acc_rad_s2;
  EXPECT_NEAR(move->duration(), 5.0 / v + v / a, 1e-12);
}

TEST(JointMove, StopDeceleratesToRestWithinTheAccelerationLimitsKeepingDirection) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  const JointLimits lim = joint_limits(test::gimbal_yaw_roll_pitch());
  for (int it = 0; it < test::iterations(); ++it) {
    JointState from{JointVector(3), JointVector(3)};
    for (Eigen::Index i = 0; i < 3; ++i) {
      from.position_rad[i] = uniform(rng, -0.5, 0.5);
      from.velocity_rad_s[i] = uniform(rng, -lim[i].max_vel_rad_s, lim[i].max_vel_rad_s);
    }
    const JointMove stop = JointMove::stop(from, lim);
    double longest = 0;
    for (Eigen::Index i = 0; i < 3; ++i)
      longest = std::max(longest, std::abs(from.velocity_rad_s[i]) / lim[i].max_acc_rad_s2);
    EXPECT_NEAR(stop.duration(), longest, 1e-15);
    expect_move_within_limits(stop, from, lim, 250);
    // The direction of travel is kept: displacement stays parallel to the initial velocity.
    const Vec3 d = stop.sample(0.5 * stop.duration()).position_rad - from.position_rad;
    const Vec3 v0 = from.velocity_rad_s;
    EXPECT_LT(d.normalized().cross(v0.normalized()).norm(), 1e-9);
  }
  // At rest already: nothing to do.
  const JointMove none = JointMove::stop({JointVector::Ones(3), JointVector::Zero(3)}, lim);
  EXPECT_EQ(none.duration(), 0.0);
  EXPECT_EQ(none.sample(1.0).position_rad, JointVector::Ones(3));
}

TEST(JointMove, ReportsAStartThatMustOvershootTravel) {
  const JointLimits lim = joint_limits(test::pan_tilt());
  JointState from{JointVector(2), JointVector::Zero(2)};
  from.position_rad << 165 * kRadPerDeg, 0;
  from.velocity_rad_s << 120 * kRadPerDeg, 0;  // braking takes 18°: past the +170° wrap
  auto move = JointMove::plan(from, JointVector::Zero(2), lim);
  ASSERT_TRUE(move);
  EXPECT_FALSE(move->stays_within_travel());
  from.position_rad[0] = 0;
  move = JointMove::plan(from, JointVector::Zero(2), lim);
  EXPECT_TRUE(move->stays_within_travel());
}

TEST(JointMove, RefusesBadInput) {
  const JointLimits lim = joint_limits(test::pan_tilt());
  const JointState rest{JointVector::Zero(2), JointVector::Zero(2)};
  JointVector outside(2);
  outside << 0, 40 * kRadPerDeg;  // tilt stops at 30°
  auto m = JointMove::plan(rest, outside, lim);
  ASSERT_FALSE(m);
  EXPECT_EQ(m.error().what(), "move: target of axis 1 is outside its travel");
  JointVector nan = JointVector::Zero(2);
  nan[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(JointMove::plan(rest, nan, lim).error().what(), "move: non-finite start state or target");
  EXPECT_EQ(JointMove::plan(rest, JointVector::Zero(3), lim).error().what(), "move: expected 2 axes");
}

}  // namespace
}  // namespace qservo::test
