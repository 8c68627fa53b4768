// Kinematics: the conventions of kinematics.hpp and joint_space.hpp, FK∘IK round trips over
// seeded random reachable orientations for every chain, nearest-solution choice (unwrapping,
// cable wrap, the flipped branch), singular branches, the 2-axis projection, the Jacobian.
#include "qservo/joints/kinematics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/test_devices.hpp"
#include "qservo/base/units.hpp"
#include "qservo/rotation/conversions.hpp"
#include "support/seeded.hpp"

namespace qservo {
namespace {
using test::chain_of;
using test::rotation_distance;
using test::seed_note;
using test::seeded_rng;
using test::uniform;

JointVector joints(std::initializer_list<double> deg) {
  JointVector v(static_cast<Eigen::Index>(deg.size()));
  Eigen::Index i = 0;
  for (double d : deg) v[i++] = d * kRadPerDeg;
  return v;
}

Quat euler(const char* seq, double a_deg, double b_deg, double c_deg) {
  return *quat_from_euler(*parse_euler_sequence(seq), Vec3(a_deg, b_deg, c_deg) * kRadPerDeg);
}

// Random device angles within travel (continuous axes over ±3 turns).
JointVector random_joints(std::mt19937_64& rng, const JointLimits& lim) {
  JointVector v(lim.size());
  for (Eigen::Index i = 0; i < lim.size(); ++i)
    v[i] = lim[i].continuous ? uniform(rng, -3 * 2 * std::numbers::pi, 3 * 2 * std::numbers::pi)
                             : uniform(rng, lim[i].min_rad, lim[i].max_rad);
  return v;
}

TEST(JointSpace, WrapAndUnwrap) {
  EXPECT_DOUBLE_EQ(wrap_to_pi(std::numbers::pi), std::numbers::pi);
  EXPECT_DOUBLE_EQ(wrap_to_pi(-std::numbers::pi), std::numbers::pi);  // half-open (-π, π]
  EXPECT_NEAR(wrap_to_pi(3 * std::numbers::pi + 0.1), -std::numbers::pi + 0.1, 1e-12);
  EXPECT_NEAR(unwrap_near(10 * kRadPerDeg, 700 * kRadPerDeg), 730 * kRadPerDeg, 1e-12);
  EXPECT_NEAR(unwrap_near(-170 * kRadPerDeg, 170 * kRadPerDeg), 190 * kRadPerDeg, 1e-12);
}

TEST(JointSpace, UnwrapWithinTravelIsCableWrap) {
  const AxisLimits pan{-170 * kRadPerDeg, 170 * kRadPerDeg, 1, 1, false};
  // 200° is past the wrap: the representative within travel is -160°, the long way round.
  auto u = unwrap_within_travel(200 * kRadPerDeg, 160 * kRadPerDeg, pan);
  EXPECT_EQ(u.placement, Unwrap::kWithinTravel);
  EXPECT_NEAR(u.angle_rad, -160 * kRadPerDeg, 1e-12);
  // 175° has no representative within ±170°: the nearest one to the range is returned.
  u = unwrap_within_travel(175 * kRadPerDeg, 0, pan);
  EXPECT_EQ(u.placement, Unwrap::kOutsideTravel);
  EXPECT_NEAR(u.angle_rad, 175 * kRadPerDeg, 1e-12);
  // A range of more than a turn: the representative nearest the reference wins.
  const AxisLimits wide{-270 * kRadPerDeg, 270 * kRadPerDeg, 1, 1, false};
  u = unwrap_within_travel(-100 * kRadPerDeg, 200 * kRadPerDeg, wide);
  EXPECT_NEAR(u.angle_rad, 260 * kRadPerDeg, 1e-12);
  u = unwrap_within_travel(-100 * kRadPerDeg, -200 * kRadPerDeg, wide);
  EXPECT_NEAR(u.angle_rad, -100 * kRadPerDeg, 1e-12);
  const AxisLimits slip{0, 0, 1, 1, true};
  EXPECT_NEAR(unwrap_within_travel(10 * kRadPerDeg, 725 * kRadPerDeg, slip).angle_rad, 730 * kRadPerDeg, 1e-12);
}

// Axis conventions: right-hand rule, base first, positive tilt points the boresight down,
// and each shipped order equals the Euler sequence of the same letters.
TEST(Kinematics, ConventionsMatchTheEulerSequences) {
  const auto pt = chain_of(test::pan_tilt());
  EXPECT_LT(rotation_distance(pt.forward(joints({0, 0})), Quat::Identity()), 1e-15);
  EXPECT_NEAR((pt.boresight(joints({90, 0})) - Vec3::UnitY()).norm(), 0, 1e-15);
  const Vec3 down = pt.boresight(joints({0, 30}));
  EXPECT_NEAR(down.z(), -0.5, 1e-15);  // tilt +30° looks 30° below the horizon
  EXPECT_LT(rotation_distance(pt.forward(joints({40, -20})), euler("ZYX", 40, -20, 0)), 1e-15);

  const auto yrp = chain_of(test::gimbal_yaw_roll_pitch());
  EXPECT_LT(rotation_distance(yrp.forward(joints({30, 10, -50})), euler("ZXY", 30, 10, -50)), 1e-15);
  const auto ypr = chain_of(test::gimbal_yaw_pitch_roll());
  EXPECT_LT(rotation_distance(ypr.forward(joints({30, -50, 10})), euler("ZYX", 30, -50, 10)), 1e-15);
  const auto wrist = chain_of(test::wrist_roll_pitch_roll());
  EXPECT_LT(rotation_distance(wrist.forward(joints({30, -50, 10})), euler("XYX", 30, -50, 10)), 1e-15);
}

TEST(Kinematics, ZeroOffsetIsAddedToTheModelAngle) {
  // device = model + offset: at the device angles equal to the offsets the body is at home.
  const auto c = chain_of(test::gimbal_with_offsets());
  EXPECT_LT(rotation_distance(c.forward(joints({30, 5, 20})), Quat::Identity()), 1e-15);
  EXPECT_LT(rotation_distance(c.forward(joints({40, 5, 20})), euler("ZXY", 10, 0, 0)), 1e-15);
  const IkSolution home = c.solve(Quat::Identity(), joints({30, 5, 20}));
  EXPECT_NEAR((home.joints_rad - joints({30, 5, 20})).norm(), 0, 1e-12);
}

TEST(Kinematics, BuildRejectsGeometryTheClosedFormCannotSolve) {
  DeviceModel m = test::wrist_roll_pitch_roll();
  m.axes[1].axis = Vec3(1, 1, 0).normalized();
  auto c = KinematicChain::build(m);
  ASSERT_FALSE(c);
  EXPECT_EQ(c.error().what(), "axes[1].axis: must be perpendicular to axes[0].axis (consecutive axes of a wrist3 are)");
  EXPECT_TRUE(validate(m)) << "geometry is the chain's rule; the device file loader applies both";
  DeviceModel p = test::pan_tilt();
  p.axes[1].axis = Vec3::UnitX();
  c = KinematicChain::build(p);
  ASSERT_FALSE(c);
  EXPECT_EQ(c.error().what(), "axes[1].axis: must be perpendicular to the boresight (+x), or the tilt cannot aim it");
}

// FK∘IK: random joint states within travel give reachable orientations; the IK, seeded with
// those joints as reference, returns them (they are the nearest solution), and from a random
// reference it returns some solution that reproduces the orientation.
TEST(Kinematics, ForwardOfInverseRoundTripsForEveryChain) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (const DeviceModel& m : test::all_devices()) {
    SCOPED_TRACE(m.name);
    const auto c = chain_of(m);
    const JointLimits& lim = c.limits();
    for (int it = 0; it < test::iterations(); ++it) {
      const JointVector truth = random_joints(rng, lim);
      const Quat q = c.forward(truth);
      const bool near_singular = c.singularity_distance(q) < 1e-6;
      const IkSolution same = c.solve(q, truth);
      EXPECT_NE(same.status, IkStatus::kOutsideTravel);
      if (c.pointing_only()) {
        EXPECT_LT(c.pointing_error(same.joints_rad, q), 1e-12);
        EXPECT_NEAR(same.dropped_roll_rad, 0.0, 1e-9);  // an FK orientation has no twist to drop
      } else {
        EXPECT_LT(angle_between(c.forward(same.joints_rad), q), 1e-9);
      }
      if (!near_singular) {
        EXPECT_LT((same.joints_rad - truth).cwiseAbs().maxCoeff(), 1e-9) << it;
      }

      const IkSolution any = c.solve(q, random_joints(rng, lim));
      if (c.pointing_only()) {
        EXPECT_LT(c.pointing_error(any.joints_rad, q), 1e-12);
        const Quat rebuilt = c.forward(any.joints_rad) * Quat(Eigen::AngleAxisd(any.dropped_roll_rad, Vec3::UnitX()));
        EXPECT_LT(angle_between(rebuilt, q), 1e-9);
      } else {
        EXPECT_LT(angle_between(c.forward(any.joints_rad), q), 1e-9);
      }
      if (any.status != IkStatus::kOutsideTravel) {
        EXPECT_TRUE(lim.within_travel(any.joints_rad));
      }
    }
  }
}

// Uniformly random orientations, not only FK images: a 3-axis orthogonal chain reaches every
// orientation (travel aside), and a pan-tilt every boresight.
TEST(Kinematics, EveryOrientationHasASolutionIgnoringTravel) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (const DeviceModel& m : test::all_devices()) {
    SCOPED_TRACE(m.name);
    const auto c = chain_of(m);
    for (int it = 0; it < test::iterations(); ++it) {
      const Quat q = test::random_quat(rng);
      const IkSolution s = c.solve(q, JointVector::Zero(c.axis_count()), TravelPolicy::kContinuous);
      EXPECT_LT(c.pointing_error(s.joints_rad, q), 1e-9);
      EXPECT_NEAR(c.dropped_roll(s.joints_rad, q), s.dropped_roll_rad, 1e-9);
    }
  }
}

TEST(Kinematics, PanTiltDropsTheTwistAndReportsIt) {
  const auto c = chain_of(test::pan_tilt());
  const Quat look = *quat_look_at(Vec3(1, 1, 0.5));
  const Quat twisted = look * Quat(Eigen::AngleAxisd(25 * kRadPerDeg, Vec3::UnitX()));
  const IkSolution s = c.solve(twisted, JointVector::Zero(2));
  EXPECT_EQ(s.status, IkStatus::kOk);
  EXPECT_NEAR(s.dropped_roll_rad, 25 * kRadPerDeg, 1e-12);
  EXPECT_LT(angle_between(c.forward(s.joints_rad), look), 1e-12);  // swing kept, twist dropped
  EXPECT_NEAR(s.joints_rad[0], 45 * kRadPerDeg, 1e-12);
  EXPECT_NEAR(s.joints_rad[1], -std::atan2(0.5, std::sqrt(2.0)), 1e-12);  // up is negative tilt
}

TEST(Kinematics, NearestSolutionUnwrapsContinuousAxes) {
  const auto c = chain_of(test::gimbal_yaw_roll_pitch());
  const Quat q = euler("ZXY", 10, 5, 20);
  const IkSolution s = c.solve(q, joints({700, 0, 0}));
  EXPECT_NEAR(s.joints_rad[0], 730 * kRadPerDeg, 1e-9);  // two turns on, not back to 10°
  EXPECT_NEAR(s.joints_rad[1], 5 * kRadPerDeg, 1e-9);
  EXPECT_NEAR(s.joints_rad[2], 20 * kRadPerDeg, 1e-9);
}

TEST(Kinematics, CableWrapGoesTheLongWayRoundWithinTravel) {
  const auto c = chain_of(test::pan_tilt());
  const Quat q = *quat_look_at(Vec3(std::cos(200 * kRadPerDeg), std::sin(200 * kRadPerDeg), 0));
  const IkSolution within = c.solve(q, joints({160, 0}));
  EXPECT_EQ(within.status, IkStatus::kOk);
  EXPECT_NEAR(within.joints_rad[0], -160 * kRadPerDeg, 1e-9);
  // Ignoring travel, the continuous answer is 200°, outside the ±170° wrap.
  const IkSolution continuous = c.solve(q, joints({160, 0}), TravelPolicy::kContinuous);
  EXPECT_EQ(continuous.status, IkStatus::kOutsideTravel);
  EXPECT_NEAR(continuous.joints_rad[0], 200 * kRadPerDeg, 1e-9);
}

TEST(Kinematics, FlippedSolutionWhereTheTiltRangeAllowsIt) {
  // Boresight at azimuth 180°, elevation 80°: pan 180° is outside ±170°, but over the top
  // (pan 0°, tilt -100°) is within the over-the-top head's travel. The image is upside down.
  const Quat q = *quat_look_at(Vec3(-std::cos(80 * kRadPerDeg), 0, std::sin(80 * kRadPerDeg)));
  const auto over = chain_of(test::pan_tilt_over_top());
  const IkSolution s = over.solve(q, joints({0, -60}));
  EXPECT_EQ(s.status, IkStatus::kOk);
  EXPECT_NEAR(s.joints_rad[0], 0, 1e-9);
  EXPECT_NEAR(s.joints_rad[1], -100 * kRadPerDeg, 1e-9);
  EXPECT_NEAR(std::abs(s.dropped_roll_rad), std::numbers::pi, 1e-9);
  // The standard head cannot flip (tilt stops at the zenith) and pan 180° is past its wrap.
  const auto standard = chain_of(test::pan_tilt());
  EXPECT_EQ(standard.solve(q, joints({0, -60})).status, IkStatus::kOutsideTravel);
  // Nearer to pan 180° the unflipped solution is nearer, and with travel it is preferred.
  const IkSolution near_pan = over.solve(*quat_look_at(Vec3(-1, 0.2, 1)), joints({160, -40}));
  EXPECT_GT(near_pan.joints_rad[0], 150 * kRadPerDeg);
}

// At a singularity the base holds the reference and the rest makes the whole orientation.
TEST(Kinematics, SingularOrientationsHoldTheBase) {
  const auto wrist = chain_of(test::wrist_roll_pitch_roll());
  EXPECT_NEAR(wrist.singularity_distance(Quat::Identity()), 0, 1e-15);  // home is singular
  const Quat about_x = euler("XYX", 70, 0, 0);
  const IkSolution w = wrist.solve(about_x, joints({33, 0, 0}));
  EXPECT_EQ(w.status, IkStatus::kSingular);
  EXPECT_NEAR(w.joints_rad[0], 33 * kRadPerDeg, 1e-15);
  EXPECT_NEAR(w.joints_rad[1], 0, 1e-12);
  EXPECT_NEAR(w.joints_rad[2], 37 * kRadPerDeg, 1e-12);

  const auto ypr = chain_of(test::gimbal_yaw_pitch_roll());
  const Quat up = euler("ZYX", 40, -90, 0);  // boresight straight up: gimbal lock
  EXPECT_NEAR(ypr.singularity_distance(up), 0, 1e-8);
  EXPECT_NEAR(ypr.singularity_distance(euler("ZYX", 40, -80, 0)), 10 * kRadPerDeg, 1e-12);
  const IkSolution g = ypr.solve(up, joints({-15, -85, 0}));
  EXPECT_LT(angle_between(ypr.forward(g.joints_rad), up), 1e-8);
  EXPECT_NEAR(g.joints_rad[0], -15 * kRadPerDeg, 1e-6);  // the yaw held (to within the tolerance)

  const auto pt = chain_of(test::pan_tilt());
  const Quat zenith = *quat_look_at(Vec3::UnitZ());
  const IkSolution z = pt.solve(zenith, joints({123, -80}));
  EXPECT_EQ(z.status, IkStatus::kSingular);
  EXPECT_NEAR(z.joints_rad[0], 123 * kRadPerDeg, 1e-15);
  EXPECT_NEAR(z.joints_rad[1], -90 * kRadPerDeg, 1e-12);

  // The yaw-roll-pitch gimbal locks at roll ±90°, outside its ±45° roll travel.
  const auto yrp = chain_of(test::gimbal_yaw_roll_pitch());
  EXPECT_NEAR(yrp.singularity_distance(euler("ZXY", 0, 90, 30)), 0, 1e-8);
  EXPECT_NEAR(yrp.singularity_distance(euler("ZXY", 0, 45, 30)), 45 * kRadPerDeg, 1e-12);
}

TEST(Kinematics, SolveWithBaseIsExactWhereTheBaseIsRight) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (const DeviceModel& m : test::all_devices()) {
    const auto c = chain_of(m);
    for (int it = 0; it < 50; ++it) {
      const JointVector truth = random_joints(rng, c.limits());
      const Quat q = c.forward(truth);
      const IkSolution s = c.solve_with_base(q, truth[0], truth);
      EXPECT_LT((s.joints_rad - truth).cwiseAbs().maxCoeff(), 1e-9) << m.name;
      // With another base the answer is the best that base allows: never worse than
      // keeping the other axes.
      JointVector off = truth;
      off[0] += 0.2;
      const IkSolution b = c.solve_with_base(q, off[0], truth);
      EXPECT_LE(c.pointing_error(b.joints_rad, q), c.pointing_error(off, q) + 1e-12) << m.name;
    }
  }
}

// ω = Σ w_i θ̇_i against the definition ω = 2 q̇ q*, by central differences.
TEST(Kinematics, JacobianGivesTheWorldAngularVelocity) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (const DeviceModel& m : test::all_devices()) {
    const auto c = chain_of(m);
    for (int it = 0; it < 50; ++it) {
      const JointVector x = random_joints(rng, c.limits());
      JointVector rate(c.axis_count());
      for (Eigen::Index i = 0; i < rate.size(); ++i) rate[i] = uniform(rng, -2, 2);
      const double h = 1e-6;
      Quat q0 = c.forward(x - rate * h);
      Quat q1 = c.forward(x + rate * h);
      if (dot(q0, q1) < 0) q1.coeffs() = -q1.coeffs();
      const Quat q = c.forward(x);
      Quat qdot;
      qdot.coeffs() = (q1.coeffs() - q0.coeffs()) / (2 * h);
      const Vec3 omega = 2.0 * (qdot * q.conjugate()).vec();
      EXPECT_LT((c.angular_velocity(x, rate) - omega).norm(), 1e-7) << m.name;
    }
  }
}

TEST(Kinematics, JointVelocityInvertsTheJacobian) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (const DeviceModel& m : test::all_devices()) {
    const auto c = chain_of(m);
    for (int it = 0; it < 100; ++it) {
      const JointVector x = random_joints(rng, c.limits());
      if (c.singularity_distance(c.forward(x)) < 0.05) continue;
      JointVector rate(c.axis_count());
      for (Eigen::Index i = 0; i < rate.size(); ++i) rate[i] = uniform(rng, -2, 2);
      Vec3 omega = c.angular_velocity(x, rate);
      // A 2-axis device ignores any twist about its boresight.
      if (c.pointing_only()) omega += uniform(rng, -1, 1) * c.boresight(x);
      EXPECT_LT((c.joint_velocity(x, omega) - rate).norm(), 1e-8) << m.name;
      const JointVector with_base = c.joint_velocity_with_base(x, omega, rate[0]);
      EXPECT_LT((with_base - rate).norm(), 1e-8) << m.name;
    }
  }
}

TEST(Kinematics, JointVelocityStaysFiniteAtASingularity) {
  const auto wrist = chain_of(test::wrist_roll_pitch_roll());
  const JointVector v = wrist.joint_velocity(joints({0, 0, 0}), Vec3(0.3, 0.2, 0.5));
  EXPECT_TRUE(v.allFinite());
  EXPECT_LT(v.norm(), 10.0);
}

}  // namespace
}  // namespace qservo
