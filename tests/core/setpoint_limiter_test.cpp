// The online setpoint limiter: whatever comes in (random jumps, NaN, infinities), no step
// leaves travel or exceeds the velocity or acceleration limits; feasible streams pass
// unchanged; steps are approached without overshoot; NaN holds.
#include "qservo/planning/setpoint_limiter.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/test_devices.hpp"
#include "qservo/base/units.hpp"
#include "support/seeded.hpp"

namespace qservo::test {
namespace {

// Checks one output step against the limits, given the previous output and step velocity.
void expect_step_within_limits(const JointLimits& lim, double dt, const JointVector& prev, const JointVector& prev_v,
                               const JointVector& next, const char* what) {
  for (Eigen::Index i = 0; i < lim.size(); ++i) {
    const double v = (next[i] - prev[i]) / dt;
    EXPECT_LE(std::abs(v), lim[i].max_vel_rad_s * (1 + kLimitSlack)) << what << " axis " << i;
    EXPECT_LE(std::abs(v - prev_v[i]), lim[i].max_acc_rad_s2 * dt * (1 + kLimitSlack)) << what << " axis " << i;
    EXPECT_TRUE(lim[i].within_travel(next[i])) << what << " axis " << i << " at " << next[i];
  }
}

// A random start the limits can handle: within travel, and slow enough to stop before a limit.
JointState random_feasible_state(std::mt19937_64& rng, const JointLimits& lim, double dt) {
  JointState s{JointVector(lim.size()), JointVector(lim.size())};
  for (Eigen::Index i = 0; i < lim.size(); ++i) {
    const AxisLimits& a = lim[i];
    for (;;) {
      const double x = a.continuous ? uniform(rng, -10, 10) : uniform(rng, a.min_rad, a.max_rad);
      const double v = uniform(rng, -a.max_vel_rad_s, a.max_vel_rad_s);
      const double stop = v * v / (2 * a.max_acc_rad_s2) + std::abs(v) * dt + a.max_acc_rad_s2 * dt * dt;
      const double room = v > 0 ? a.max_rad - x : x - a.min_rad;
      if (a.continuous || stop <= room) {
        s.position_rad[i] = x;
        s.velocity_rad_s[i] = v;
        break;
      }
    }
  }
  return s;
}

TEST(SetpointLimiter, NoStepExceedsALimitWhateverTheInput) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  int holds = 0, limited = 0;
  for (const DeviceModel& m : test::all_devices()) {
    SCOPED_TRACE(m.name);
    const JointLimits lim = joint_limits(m);
    const double dt = 1.0 / m.rate_hz;
    for (int run = 0; run < test::iterations() / 10 + 1; ++run) {
      SetpointLimiter limiter(lim, dt);
      const JointState start = random_feasible_state(rng, lim, dt);
      limiter.reset(start);
      JointVector prev = start.position_rad;
      JointVector prev_v = start.velocity_rad_s;
      JointVector target = start.position_rad;
      for (int k = 0; k < 1500; ++k) {
        // Mostly wild jumps (anywhere, far outside travel too), some small moves, some garbage.
        const double kind = uniform(rng, 0, 1);
        for (Eigen::Index i = 0; i < lim.size(); ++i) {
          if (kind < 0.05)
            target[i] = uniform(rng, -20, 20);
          else if (kind < 0.9)
            target[i] += uniform(rng, -0.05, 0.05);
        }
        JointVector velocity = JointVector::Zero(lim.size());
        if (kind >= 0.9 && kind < 0.95) velocity[0] = uniform(rng, -100, 100);
        if (kind >= 0.95 && kind < 0.97) target[lim.size() - 1] = nan;
        if (kind >= 0.97 && kind < 0.98) velocity[0] = inf;
        const LimitedSetpoint out = kind < 0.5 ? limiter.step(target) : limiter.step(target, velocity);
        if (!std::isfinite(target[lim.size() - 1])) target[lim.size() - 1] = prev[lim.size() - 1];
        holds += out.status == LimiterStatus::kHold;
        limited += out.status == LimiterStatus::kLimited;
        ASSERT_TRUE(out.position_rad.allFinite());
        ASSERT_TRUE(out.velocity_rad_s.allFinite());
        expect_step_within_limits(lim, dt, prev, prev_v, out.position_rad, "random input");
        if (::testing::Test::HasFailure()) return;
        prev_v = (out.position_rad - prev) / dt;
        prev = out.position_rad;
        EXPECT_LT((limiter.state().velocity_rad_s - prev_v).norm(), 1e-9);
      }
    }
  }
  EXPECT_GT(holds, 0);  // the property saw NaN and infinities
  EXPECT_GT(limited, 0);
}

TEST(SetpointLimiter, AFeasibleStreamPassesUnchanged) {
  const JointLimits lim = joint_limits(test::gimbal_yaw_roll_pitch());
  const double dt = 0.004;
  SetpointLimiter limiter(lim, dt);
  auto at = [](double t) {
    JointVector x(3);
    x << 0.5 * std::sin(t), 0.2 * std::sin(0.7 * t), -0.3 + 0.4 * std::cos(0.5 * t);
    return x;
  };
  auto vel = [](double t) {
    JointVector v(3);
    v << 0.5 * std::cos(t), 0.14 * std::cos(0.7 * t), -0.2 * std::sin(0.5 * t);
    return v;
  };
  limiter.reset({at(0), vel(0)});
  for (int k = 1; k < 2000; ++k) {
    const double t = k * dt;
    const LimitedSetpoint out = limiter.step(at(t), vel(t));
    ASSERT_EQ(out.status, LimiterStatus::kPassed) << t;
    EXPECT_EQ(out.position_rad, at(t));
    EXPECT_EQ(out.velocity_rad_s, vel(t));  // feedforward passes through too
  }
}

TEST(SetpointLimiter, StepIsApproachedWithoutOvershootAndSettlesExactly) {
  const JointLimits lim = joint_limits(test::pan_tilt());
  const double dt = 0.01;
  SetpointLimiter limiter(lim, dt);
  limiter.reset({JointVector::Zero(2), JointVector::Zero(2)});
  JointVector target(2);
  target << 100 * kRadPerDeg, -60 * kRadPerDeg;
  JointVector prev = JointVector::Zero(2);
  int passed_from = -1;
  for (int k = 0; k < 1000; ++k) {
    const LimitedSetpoint out = limiter.step(target);
    for (Eigen::Index i = 0; i < 2; ++i) {
      // Monotone toward the target and never past it.
      EXPECT_GE((out.position_rad[i] - prev[i]) * (target[i] > 0 ? 1 : -1), -1e-15) << k;
      EXPECT_LE(std::abs(out.position_rad[i]), std::abs(target[i]) + 1e-12) << k;
    }
    if (out.status == LimiterStatus::kPassed && passed_from < 0) passed_from = k;
    prev = out.position_rad;
  }
  EXPECT_EQ(prev, target);
  // Pan needs 100°/120 + 120/400 ≈ 1.13 s at its limits: settled before 1.5 s.
  EXPECT_GT(passed_from, 100);
  EXPECT_LT(passed_from, 150);
}

TEST(SetpointLimiter, NanBecomesAHoldThatDeceleratesToRest) {
  const JointLimits lim = joint_limits(test::wrist_roll_pitch_roll());
  const double dt = 0.004;
  SetpointLimiter limiter(lim, dt);
  JointState moving{JointVector::Zero(3), JointVector(3)};
  moving.velocity_rad_s << 150 * kRadPerDeg, -100 * kRadPerDeg, 250 * kRadPerDeg;
  limiter.reset(moving);
  JointVector bad(3);
  bad << 0.1, std::numeric_limits<double>::quiet_NaN(), 0.2;
  JointVector prev = moving.position_rad;
  JointVector prev_v = moving.velocity_rad_s;
  for (int k = 0; k < 200; ++k) {
    const LimitedSetpoint out = limiter.step(bad);
    EXPECT_EQ(out.status, LimiterStatus::kHold);
    const JointVector v = (out.position_rad - prev) / dt;
    expect_step_within_limits(lim, dt, prev, prev_v, out.position_rad, "hold");
    EXPECT_LE(v.cwiseAbs().maxCoeff(), prev_v.cwiseAbs().maxCoeff() + 1e-12);  // only slows down
    prev_v = v;
    prev = out.position_rad;
  }
  EXPECT_EQ(prev_v, JointVector::Zero(3));  // at rest: 250°/s at 1200°/s² stops in 0.21 s < 0.8 s
  const JointVector rest = prev;
  EXPECT_EQ(limiter.hold().position_rad, rest);
  // A finite target afterwards is approached within the limits again.
  JointVector good(3);
  good << 0.1, 0.1, 0.1;
  const LimitedSetpoint resumed = limiter.step(good);
  EXPECT_EQ(resumed.status, LimiterStatus::kLimited);
  expect_step_within_limits(lim, dt, rest, JointVector::Zero(3), resumed.position_rad, "resume");
}

TEST(SetpointLimiter, BrakesBeforeATravelLimitAndStopsOnIt) {
  const JointLimits lim = joint_limits(test::pan_tilt());
  const double dt = 0.01;
  SetpointLimiter limiter(lim, dt);
  JointState start{JointVector(2), JointVector(2)};
  start.position_rad << 100 * kRadPerDeg, 0;
  start.velocity_rad_s << 120 * kRadPerDeg, 0;  // full speed toward the +170° wrap
  limiter.reset(start);
  JointVector beyond(2);
  beyond << 400 * kRadPerDeg, 0;
  JointVector prev = start.position_rad, prev_v = start.velocity_rad_s;
  for (int k = 0; k < 300; ++k) {
    const JointVector v_target = JointVector::Constant(2, 0.0);
    const LimitedSetpoint out = limiter.step(beyond, v_target);
    expect_step_within_limits(lim, dt, prev, prev_v, out.position_rad, "toward limit");
    prev_v = (out.position_rad - prev) / dt;
    prev = out.position_rad;
  }
  EXPECT_NEAR(prev[0], 170 * kRadPerDeg, 1e-9);
  EXPECT_EQ(prev_v[0], 0.0);
}

TEST(SetpointLimiter, MeasuredStatesBeyondTheLimitsAreBroughtBackGently) {
  const JointLimits lim = joint_limits(test::pan_tilt());
  const double dt = 0.01;
  SetpointLimiter limiter(lim, dt);
  // Overspeed and past the +170° limit, still moving outward.
  JointState bad{JointVector(2), JointVector(2)};
  bad.position_rad << 175 * kRadPerDeg, 0;
  bad.velocity_rad_s << 200 * kRadPerDeg, 0;
  limiter.reset(bad);
  JointVector prev = bad.position_rad, prev_v = bad.velocity_rad_s;
  double farthest = prev[0];
  for (int k = 0; k < 400; ++k) {
    const LimitedSetpoint out = limiter.step(JointVector::Zero(2), JointVector::Zero(2));
    const double v = (out.position_rad[0] - prev[0]) / dt;
    // Travel wins: the first step stops the outward motion at once; after it, every step
    // keeps the acceleration limit.
    if (k == 0) {
      EXPECT_EQ(v, 0.0);
    } else {
      EXPECT_LE(std::abs(v - prev_v[0]), lim[0].max_acc_rad_s2 * dt * (1 + kLimitSlack)) << k;
    }
    EXPECT_LE(out.position_rad[0], std::max(prev[0], 170 * kRadPerDeg) + 1e-12) << "moved further out at " << k;
    farthest = std::max(farthest, out.position_rad[0]);
    prev_v[0] = v;
    prev = out.position_rad;
  }
  EXPECT_EQ(farthest, 175 * kRadPerDeg);  // it never went further out than it started
  EXPECT_EQ(prev[0], 0.0);                // and came all the way back to the target
  // A non-finite measurement is no place to start from: the previous state is kept.
  limiter.reset({JointVector::Constant(2, std::numeric_limits<double>::quiet_NaN()), JointVector::Zero(2)});
  EXPECT_TRUE(limiter.state().position_rad.allFinite());
}

}  // namespace
}  // namespace qservo::test
