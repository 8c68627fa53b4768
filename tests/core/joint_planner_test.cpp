// The planner, the pre-flight check and retiming on real trajectories (Squad): the sample
// grid, feedforward through the Jacobian, a too-fast program failing with the right time,
// axis and quantity and passing after retime with no limit exceeded, the time warp keeping
// the path, 720° spins, the pan-tilt zenith and gimbal lock through the whole pipeline.
#include "qservo/planning/joint_planner.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/test_devices.hpp"
#include "qservo/base/units.hpp"
#include "qservo/interpolation/time_warp.hpp"
#include "qservo/planning/retime.hpp"
#include "qservo/rotation/conversions.hpp"
#include "support/seeded.hpp"

namespace qservo {
namespace {
using test::chain_of;

Quat turn(const Vec3& axis, double angle) { return Quat(Eigen::AngleAxisd(angle, axis.normalized())); }
Quat look(double azimuth_deg, double elevation_deg) {
  const double a = azimuth_deg * kRadPerDeg, e = elevation_deg * kRadPerDeg;
  return *quat_look_at(Vec3(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)));
}

Program program_of(std::vector<Keyframe> keys) {
  Program p;
  p.name = "test";
  p.keyframes = std::move(keys);
  return p;
}

std::unique_ptr<const Trajectory> trajectory_of(const Program& p) {
  auto t = build_trajectory(p);
  if (!t) ADD_FAILURE() << t.error().what();
  return std::move(*t);
}

PlannerOptions at_rate(double hz) {
  PlannerOptions o;
  o.rate_hz = hz;
  return o;
}

// Every sample and step of a plan, recomputed independently of check_plan.
void expect_plan_within_limits(const JointPlan& plan, const JointLimits& lim) {
  const double dt = plan.period_s;
  for (std::size_t k = 1; k < plan.samples.size(); ++k) {
    const JointSample& s = plan.samples[k];
    const JointSample& p = plan.samples[k - 1];
    for (Eigen::Index i = 0; i < lim.size(); ++i) {
      const double slack = 1 + 1e-9;
      ASSERT_TRUE(lim[i].within_travel(s.position_rad[i])) << "axis " << i << " t " << s.t_s;
      const double v = (s.position_rad[i] - p.position_rad[i]) / dt;
      ASSERT_LE(std::abs(v), lim[i].max_vel_rad_s * slack) << "axis " << i << " t " << s.t_s;
      ASSERT_LE(std::abs(s.velocity_rad_s[i]), lim[i].max_vel_rad_s * slack) << "axis " << i << " t " << s.t_s;
      ASSERT_LE(std::abs(s.velocity_rad_s[i] - p.velocity_rad_s[i]) / dt, lim[i].max_acc_rad_s2 * slack)
          << "axis " << i << " t " << s.t_s;
      if (k >= 2) {
        const double a = (s.position_rad[i] - 2 * p.position_rad[i] + plan.samples[k - 2].position_rad[i]) / (dt * dt);
        ASSERT_LE(std::abs(a), lim[i].max_acc_rad_s2 * slack) << "axis " << i << " t " << s.t_s;
      }
    }
  }
}

TEST(JointPlanner, SamplesOnAConstantGridFromZeroPastTheEnd) {
  const auto chain = chain_of(test::pan_tilt());
  const auto traj = trajectory_of(program_of({{0.5, look(0, 0), 0}, {2.035, look(40, 10), 0}}));
  const JointPlan plan = plan_joints(*traj, chain, at_rate(100));
  ASSERT_EQ(plan.samples.size(), 205u);  // 0, 0.01, ..., 2.04 (the first grid point at or past 2.035)
  EXPECT_EQ(plan.samples.front().t_s, 0.0);
  for (std::size_t k = 0; k < plan.samples.size(); ++k) EXPECT_NEAR(plan.samples[k].t_s, 0.01 * double(k), 1e-12);
  EXPECT_EQ(plan.samples.back().velocity_rad_s, JointVector::Zero(2));  // at rest at the end
  EXPECT_NEAR(plan.samples.back().position_rad[0], 40 * kRadPerDeg, 1e-9);
  EXPECT_NEAR(plan.samples.back().position_rad[1], -10 * kRadPerDeg, 1e-9);
}

TEST(JointPlanner, FeedforwardIsOmegaThroughTheJacobian) {
  const auto chain = chain_of(test::gimbal_yaw_roll_pitch());
  const auto traj = trajectory_of(
      program_of({{0, Quat::Identity(), 0}, {2, look(30, 10), 0}, {4, look(-20, -15) * turn(Vec3::UnitX(), 0.2), 0}}));
  const JointPlan plan = plan_joints(*traj, chain, at_rate(250));
  int exact = 0;
  for (const JointSample& s : plan.samples) {
    if (s.status != FollowStatus::kExact) continue;
    ++exact;
    const JointVector want = chain.joint_velocity(s.position_rad, traj->sample(s.t_s).omega);
    EXPECT_LT((s.velocity_rad_s - want).cwiseAbs().maxCoeff(), 1e-12) << s.t_s;
  }
  EXPECT_EQ(exact, static_cast<int>(plan.samples.size()));
}

TEST(JointPlanner, TooFastProgramFailsWithTimeAxisAndQuantityThenPassesAfterRetime) {
  // Pan 90° in 1 s, rest to rest: Squad's peak is about 1.5 × 90°/s = 135°/s at mid-move,
  // above the pan's 120°/s; the tilt does not move.
  const auto chain = chain_of(test::pan_tilt());
  const Program fast = program_of({{0, look(0, 0), 0}, {1.0, look(90, 0), 0}});
  const PlannerOptions opt = at_rate(100);
  const auto traj = trajectory_of(fast);
  const JointPlan plan = plan_joints(*traj, chain, opt);
  const std::vector<Violation> v = check_plan(plan, chain, opt);
  ASSERT_FALSE(v.empty());
  const Violation* velocity = nullptr;
  for (const Violation& x : v) {
    EXPECT_EQ(x.axis, 0) << to_string(x.quantity) << " at " << x.t_s;  // only the pan
    if (x.quantity == Quantity::kVelocity) velocity = &x;
  }
  ASSERT_NE(velocity, nullptr);
  EXPECT_NEAR(velocity->t_s, 0.5, 0.05);  // the peak, mid-move
  EXPECT_GT(velocity->value, 130 * kRadPerDeg);
  EXPECT_DOUBLE_EQ(velocity->limit, 120 * kRadPerDeg);
  EXPECT_LT(velocity->start_s, velocity->t_s);
  EXPECT_GT(velocity->end_s, velocity->t_s);

  const auto r = retime(fast, Method::kSquad, chain, opt);
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->feasible());
  EXPECT_GT(r->duration_s, velocity->value / velocity->limit * 1.0 * 0.99);
  EXPECT_LT(r->duration_s, 1.6);  // not absurdly slow
  EXPECT_TRUE(check_plan(r->plan, chain, opt).empty());
  expect_plan_within_limits(r->plan, chain.limits());
  // The path is the same: each key is still reached, now at its new time.
  for (std::size_t i = 0; i < fast.keyframes.size(); ++i)
    EXPECT_LT(angle_between(r->trajectory->sample(r->key_times_s[i]).q, fast.keyframes[i].q), 1e-9);
}

TEST(JointPlanner, AccelerationOnlyViolationIsFoundAndFixedBySquareRootStretch) {
  // Tilt 10° in 0.35 s: about 43°/s, well below 90°/s, but some 500°/s² against 300°/s².
  const auto chain = chain_of(test::pan_tilt());
  const Program quick = program_of({{0, look(0, 0), 0}, {0.35, look(0, -10), 0}});
  const PlannerOptions opt = at_rate(250);
  const std::vector<Violation> v = check_plan(plan_joints(*trajectory_of(quick), chain, opt), chain, opt);
  ASSERT_FALSE(v.empty());
  for (const Violation& x : v) {
    EXPECT_EQ(x.axis, 1);
    EXPECT_EQ(x.quantity, Quantity::kAcceleration);
  }
  const auto r = retime(quick, Method::kSquad, chain, opt);
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->feasible());
  expect_plan_within_limits(r->plan, chain.limits());
  EXPECT_LT(r->duration_s, 0.35 * 2.0);
}

TEST(TimeWarp, KeepsThePathScalesOmegaAndAddsTheDurations) {
  const auto base = std::shared_ptr<const Trajectory>(trajectory_of(
      program_of({{0, Quat::Identity(), 0}, {1, look(40, 10), 0.5}, {3, look(-30, 20), 0}, {4, look(0, 0), 0}})));
  const std::vector<double> stretch{2.0, 1.0, 3.0, 1.5};
  const auto w = TimeWarpedTrajectory::build(base, stretch);
  ASSERT_TRUE(w);
  const auto& warped = **w;
  EXPECT_NEAR(warped.end_time(), 2.0 * 1 + 1.0 * 0.5 + 3.0 * 1.5 + 1.5 * 1, 1e-12);
  for (double t = 0; t <= warped.end_time(); t += 0.0137) {
    const double u = warped.base_time(t);
    EXPECT_NEAR(warped.warped_time(u), t, 1e-9);
    const TrajectorySample s = warped.sample(t);
    EXPECT_LT(angle_between(s.q, base->sample(u).q), 1e-12);
    const VelocitySample v = warped.sample_velocity(t);  // the control loop's path agrees
    EXPECT_LT(angle_between(v.q, s.q), 1e-14);
    EXPECT_LT((v.omega - s.omega).norm(), 1e-12 * (1.0 + s.omega.norm()));
    // ω is the derivative of this q in the new time (central differences).
    const double h = 1e-6;
    Quat a = warped.sample(t - h).q, b = warped.sample(t + h).q;
    if (dot(a, b) < 0) b.coeffs() = -b.coeffs();
    Quat qdot;
    qdot.coeffs() = (b.coeffs() - a.coeffs()) / (2 * h);
    const Vec3 omega = 2.0 * (qdot * s.q.conjugate()).vec();
    if (t > h) {
      EXPECT_LT((omega - s.omega).norm(), 1e-5) << t;
      // and α the derivative of ω.
      EXPECT_LT(((warped.sample(t + h).omega - warped.sample(t - h).omega) / (2 * h) - s.alpha).norm(), 2e-3) << t;
    }
  }
  EXPECT_FALSE(TimeWarpedTrajectory::build(base, {1.0, 1.0}));
  EXPECT_FALSE(TimeWarpedTrajectory::build(base, {1.0, 0.0, 1.0, 1.0}));
}

TEST(JointPlanner, SpinOf720DegreesUnwrapsOnASlipRingAndIsRefusedOnALimitedYaw) {
  // Eight quarter turns about z in 10 s.
  std::vector<Keyframe> keys;
  for (int i = 0; i <= 8; ++i) keys.push_back({1.25 * i, turn(Vec3::UnitZ(), i * std::numbers::pi / 2), 0});
  const Program spin = program_of(keys);
  const PlannerOptions opt = at_rate(250);

  const auto slip = chain_of(test::gimbal_yaw_roll_pitch());
  const JointPlan plan = plan_joints(*trajectory_of(spin), slip, opt);
  EXPECT_TRUE(check_plan(plan, slip, opt).empty());
  EXPECT_NEAR(plan.samples.back().position_rad[0], 4 * std::numbers::pi, 1e-9);
  expect_plan_within_limits(plan, slip.limits());

  const auto limited = chain_of(test::gimbal_with_offsets());  // yaw -160°..220°, zero at 30°
  JointVector home(3);
  home << 30 * kRadPerDeg, 5 * kRadPerDeg, 20 * kRadPerDeg;
  PlannerOptions from_home = opt;
  from_home.start_reference_rad = home;
  const JointPlan wrapped = plan_joints(*trajectory_of(spin), limited, from_home);
  const std::vector<Violation> v = check_plan(wrapped, limited, from_home);
  const auto travel =
      std::find_if(v.begin(), v.end(), [](const Violation& x) { return x.quantity == Quantity::kTravel; });
  ASSERT_NE(travel, v.end());
  EXPECT_EQ(travel->axis, 0);
  EXPECT_DOUBLE_EQ(travel->limit, 220 * kRadPerDeg);
  EXPECT_GT(travel->value, 220 * kRadPerDeg);
  // The spin reaches 190° past the yaw's zero (its travel limit) a little after 1.25 · 190/90 s.
  EXPECT_NEAR(travel->start_s, 1.25 * 190.0 / 90.0, 0.3);
  expect_plan_within_limits(wrapped, limited.limits());  // the stream itself stays safe
  const auto r = retime(spin, Method::kSquad, limited, from_home);
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->feasible());  // time cannot fix travel
  EXPECT_EQ(r->rounds, 1);
}

TEST(JointPlanner, PanTiltProgramThroughTheZenithNeverStepsAboveMaxVelocity) {
  // Keys on the horizon and 0.4° from the zenith, as config/programs/zenith_pass.yaml.
  const Program pass = program_of({{0, look(-80, 0), 0}, {4, look(10, 89.6), 0}, {8, look(100, 0), 0}});
  const auto chain = chain_of(test::pan_tilt());
  for (double hz : {100.0, 250.0}) {
    const JointPlan plan = plan_joints(*trajectory_of(pass), chain, at_rate(hz));
    const JointLimits& lim = chain.limits();
    for (std::size_t k = 1; k < plan.samples.size(); ++k)
      for (Eigen::Index i = 0; i < 2; ++i) {
        ASSERT_LE(std::abs(plan.samples[k].position_rad[i] - plan.samples[k - 1].position_rad[i]),
                  lim[i].max_vel_rad_s / hz * (1 + 1e-9))
            << hz << " Hz, axis " << i << ", t " << plan.samples[k].t_s;
        ASSERT_TRUE(lim[i].within_travel(plan.samples[k].position_rad[i]));
      }
    // The check says where it lags instead, and retiming makes it follow.
    const auto v = check_plan(plan, chain, at_rate(hz));
    ASSERT_FALSE(v.empty());
    EXPECT_EQ(v.front().quantity, Quantity::kPointing);
  }
  const auto r = retime(pass, Method::kSquad, chain, at_rate(100));
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->feasible());
  expect_plan_within_limits(r->plan, chain.limits());
}

TEST(JointPlanner, GimbalLockProgramStaysContinuousAndWithinTravel) {
  // Yaw-pitch-roll with pitch ±90°: forward, straight up, then on over to look backward.
  // Pitching on over the top ends upside down, looking back 30° up.
  const Program over = program_of({{0, look(0, 0), 0},
                                   {3, turn(Vec3::UnitY(), -90 * kRadPerDeg), 0},
                                   {6, turn(Vec3::UnitY(), -150 * kRadPerDeg), 0}});
  const auto chain = chain_of(test::gimbal_yaw_pitch_roll());
  const JointPlan plan = plan_joints(*trajectory_of(over), chain, at_rate(250));
  const JointLimits& lim = chain.limits();
  int zone = 0;
  for (std::size_t k = 1; k < plan.samples.size(); ++k) {
    zone += plan.samples[k].status == FollowStatus::kSingularZone;
    for (Eigen::Index i = 0; i < 3; ++i) {
      ASSERT_LE(std::abs(plan.samples[k].position_rad[i] - plan.samples[k - 1].position_rad[i]),
                lim[i].max_vel_rad_s / 250 * (1 + 1e-9))
          << "axis " << i << ", t " << plan.samples[k].t_s;
      ASSERT_TRUE(lim[i].within_travel(plan.samples[k].position_rad[i]));
    }
  }
  EXPECT_GT(zone, 0);
  EXPECT_LT(plan.samples.back().pointing_error_rad, 1e-6);  // it gets there in the end
  const auto r = retime(over, Method::kSquad, chain, at_rate(250));
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->feasible());
  expect_plan_within_limits(r->plan, chain.limits());
}

}  // namespace
}  // namespace qservo
