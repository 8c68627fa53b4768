// The IK follower on orientation streams: through the pan-tilt zenith and through gimbal
// lock no joint step exceeds max velocity × period and every angle stays within travel; a
// 720° spin unwraps on a slip-ring axis and saturates (refused) on a limited one; leaving
// the wrist's singular home pose is smooth; away from singularities it is exact.
#include "qservo/planning/ik_follower.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>

#include "core/test_devices.hpp"
#include "qservo/base/units.hpp"
#include "support/seeded.hpp"

namespace qservo {
namespace {
using test::chain_of;
using test::seed_note;
using test::seeded_rng;
using test::uniform;

using Path = std::function<Quat(double)>;

Quat turn(const Vec3& axis, double angle) { return Quat(Eigen::AngleAxisd(angle, axis.normalized())); }

// The world angular velocity ω = 2 q̇ q* of a path, by central differences (test side only).
Vec3 omega_of(const Path& path, double t) {
  const double h = 1e-6;
  Quat a = path(t - h), b = path(t + h);
  if (dot(a, b) < 0) b.coeffs() = -b.coeffs();
  Quat qdot;
  qdot.coeffs() = (b.coeffs() - a.coeffs()) / (2 * h);
  return 2.0 * (qdot * path(t).conjugate()).vec();
}

// s(τ) from 0 to 1 with zero slope at both ends (rest to rest): peak slope 1.5.
double smoothstep(double tau) {
  tau = std::clamp(tau, 0.0, 1.0);
  return tau * tau * (3 - 2 * tau);
}

struct StreamStats {
  double max_pointing_error_rad = 0;
  int zone_samples = 0;
  int clamped_samples = 0;
  std::vector<FollowerSample> samples;
};

// Runs a path through the follower at `rate_hz` and checks every step against the device's
// velocity limit and travel. The base axis's acceleration is checked too (it is the one the
// follower rate-limits near a singularity).
StreamStats follow_and_check(const KinematicChain& chain, const Path& path, double duration_s, double rate_hz,
                             const JointVector& reference) {
  const double dt = 1.0 / rate_hz;
  IkFollower follower(chain, FollowerConfig{dt, 5 * kRadPerDeg, 0.9, 0.5 * kRadPerDeg});
  const JointLimits& lim = chain.limits();
  StreamStats stats;
  FollowerSample prev = follower.start(path(0), omega_of(path, 0), reference);
  stats.samples.push_back(prev);
  double prev_base_v = 0;
  const auto n = static_cast<int>(std::ceil(duration_s * rate_hz));
  for (int k = 1; k <= n; ++k) {
    const double t = k * dt;
    const FollowerSample s = follower.step(path(t), omega_of(path, t));
    for (Eigen::Index i = 0; i < lim.size(); ++i) {
      const double step = std::abs(s.position_rad[i] - prev.position_rad[i]);
      EXPECT_LE(step, lim[i].max_vel_rad_s * dt * (1 + 1e-9))
          << "axis " << i << " t " << t << " status " << to_string(s.status);
      EXPECT_TRUE(lim[i].within_travel(s.position_rad[i])) << "axis " << i << " t " << t;
      EXPECT_TRUE(std::isfinite(s.velocity_rad_s[i]));
    }
    const double base_v = (s.position_rad[0] - prev.position_rad[0]) / dt;
    if (s.status == FollowStatus::kSingularZone) {
      EXPECT_LE(std::abs(base_v - prev_base_v), lim[0].max_acc_rad_s2 * dt * (1 + 1e-9)) << "t " << t;
    }
    if (::testing::Test::HasFailure()) return stats;
    prev_base_v = base_v;
    stats.max_pointing_error_rad = std::max(stats.max_pointing_error_rad, s.pointing_error_rad);
    stats.zone_samples += s.status == FollowStatus::kSingularZone;
    stats.clamped_samples += s.status == FollowStatus::kTravelClamped;
    stats.samples.push_back(s);
    prev = s;
  }
  return stats;
}

// The boresight sweeps a great circle from the horizon over (within δ of) the zenith to the
// opposite horizon: q(t) = exp(n s(t)/2) Rz(φ0), the circle's normal n tilted by δ.
Path over_the_zenith(double azimuth_rad, double miss_rad, double duration_s, double sweep_rad = std::numbers::pi) {
  const Vec3 u(std::cos(azimuth_rad), std::sin(azimuth_rad), 0);
  const Vec3 w = std::cos(miss_rad) * Vec3::UnitZ() + std::sin(miss_rad) * Vec3::UnitZ().cross(u);
  const Vec3 n = u.cross(w);
  const Quat start = turn(Vec3::UnitZ(), azimuth_rad);
  return [=](double t) { return turn(n, sweep_rad * smoothstep(t / duration_s)) * start; };
}

TEST(IkFollower, PanTiltWithinHalfADegreeOfTheZenithNeverStepsAboveMaxVelocity) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  const auto chain = chain_of(test::pan_tilt());
  for (int it = 0; it < 24; ++it) {
    const double miss = it == 0 ? 0.0 : uniform(rng, 0, 0.5 * kRadPerDeg);
    // The far side (azimuth + 180°) must lie within the ±170° pan travel too.
    const double azimuth = (it % 4 < 2 ? 1 : -1) * uniform(rng, 15 * kRadPerDeg, 150 * kRadPerDeg);
    const double rate = it % 2 ? 250.0 : 100.0;
    SCOPED_TRACE("miss " + std::to_string(miss / kRadPerDeg) + " deg, azimuth " + std::to_string(azimuth / kRadPerDeg) +
                 " deg, " + std::to_string(rate) + " Hz");
    JointVector ref(2);
    ref << azimuth, 0;
    const StreamStats st = follow_and_check(chain, over_the_zenith(azimuth, miss, 6.0), 6.5, rate, ref);
    if (HasFailure()) return;
    EXPECT_GT(st.zone_samples, 0);  // it did pass through the singular zone
    // It ends pointing where the program does (the pan caught up), at the far horizon.
    EXPECT_LT(st.samples.back().pointing_error_rad, 1e-9);
  }
}

TEST(IkFollower, OverTheTopHeadPassesTheZenithWithoutPanning) {
  // With tilt 45° past the zenith, the nearest solution after the pass is the flipped one:
  // the pan stays put and the pointing error stays within the miss distance. The sweep ends
  // 60° up on the far side, tilt -120°.
  const auto chain = chain_of(test::pan_tilt_over_top());
  JointVector ref(2);
  ref << 20 * kRadPerDeg, 0;
  const StreamStats st =
      follow_and_check(chain, over_the_zenith(20 * kRadPerDeg, 0.3 * kRadPerDeg, 6.0, 120 * kRadPerDeg), 6.5, 250, ref);
  double pan_travel = 0;
  for (const auto& s : st.samples) pan_travel = std::max(pan_travel, std::abs(s.position_rad[0] - 20 * kRadPerDeg));
  EXPECT_LT(pan_travel, 10 * kRadPerDeg);
  EXPECT_NEAR(st.samples.back().position_rad[1], -120 * kRadPerDeg, 1e-3);
  EXPECT_LT(st.max_pointing_error_rad, 0.7 * kRadPerDeg);
}

TEST(IkFollower, GimbalLockIsCrossedContinuouslyWithinTravel) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  // Yaw-pitch-roll with pitch ±90°: crossing the zenith needs yaw and roll to turn half round.
  const auto chain = chain_of(test::gimbal_yaw_pitch_roll());
  for (int it = 0; it < 12; ++it) {
    const double miss = it == 0 ? 0.0 : uniform(rng, 0, 2 * kRadPerDeg);
    const double azimuth = uniform(rng, -std::numbers::pi, std::numbers::pi);
    const double roll = uniform(rng, -20 * kRadPerDeg, 20 * kRadPerDeg);
    SCOPED_TRACE("miss " + std::to_string(miss / kRadPerDeg) + " deg");
    const Path base = over_the_zenith(azimuth, miss, 8.0);
    const Path path = [=](double t) { return base(t) * turn(Vec3::UnitX(), roll); };
    JointVector ref(3);
    ref << azimuth, 0, roll;
    const StreamStats st = follow_and_check(chain, path, 10.0, 250, ref);
    if (HasFailure()) return;
    EXPECT_GT(st.zone_samples, 0);
    EXPECT_LT(st.samples.back().pointing_error_rad, 1e-9);  // caught up after the lock
  }
}

TEST(IkFollower, SpinOf720DegreesUnwrapsOnASlipRing) {
  const auto chain = chain_of(test::gimbal_yaw_roll_pitch());
  const Path spin = [](double t) { return turn(Vec3::UnitZ(), 4 * std::numbers::pi * smoothstep(t / 10.0)); };
  const StreamStats st = follow_and_check(chain, spin, 10.0, 250, JointVector::Zero(3));
  ASSERT_FALSE(HasFailure());
  double prev = -1;
  for (const auto& s : st.samples) {
    EXPECT_GE(s.position_rad[0], prev - 1e-12);  // monotone: never wrapped back
    prev = s.position_rad[0];
    EXPECT_EQ(s.status, FollowStatus::kExact);
  }
  EXPECT_NEAR(st.samples.back().position_rad[0], 4 * std::numbers::pi, 1e-9);
  // The feedforward is the yaw rate, 4π · 1.5 / 10 s at mid-spin.
  EXPECT_NEAR(st.samples[1250].velocity_rad_s[0], 4 * std::numbers::pi * 1.5 / 10, 1e-6);
}

TEST(IkFollower, SpinOf720DegreesSaturatesAtTheLimitOfALimitedYaw) {
  // The yaw with offsets turns from -160° to 220° (device angles; its zero is at 30°).
  const auto chain = chain_of(test::gimbal_with_offsets());
  const Path spin = [](double t) { return turn(Vec3::UnitZ(), 4 * std::numbers::pi * smoothstep(t / 10.0)); };
  JointVector home(3);
  home << 30 * kRadPerDeg, 5 * kRadPerDeg, 20 * kRadPerDeg;
  const StreamStats st = follow_and_check(chain, spin, 10.0, 250, home);
  ASSERT_FALSE(HasFailure());
  EXPECT_GT(st.clamped_samples, 0);
  EXPECT_NEAR(st.samples.back().position_rad[0], 220 * kRadPerDeg, 1e-12);         // held at the wrap limit
  EXPECT_NEAR(st.samples.back().unclamped_rad[0], (720 + 30) * kRadPerDeg, 1e-9);  // what the program wanted
  EXPECT_GT(st.max_pointing_error_rad, 90 * kRadPerDeg);
}

TEST(IkFollower, LeavingTheWristsSingularHomeIsSmooth) {
  // Home is singular for roll-pitch-roll: the base holds its reference, then swings to the
  // plane of the motion at its limits; the pointing error vanishes once it is there.
  const auto chain = chain_of(test::wrist_roll_pitch_roll());
  const Path yaw = [](double t) { return turn(Vec3::UnitZ(), 40 * kRadPerDeg * smoothstep(t / 4.0)); };
  const StreamStats st = follow_and_check(chain, yaw, 5.0, 250, JointVector::Zero(3));
  ASSERT_FALSE(HasFailure());
  EXPECT_EQ(st.samples.front().position_rad, JointVector::Zero(3));
  EXPECT_NEAR(std::abs(st.samples.back().position_rad[0]), 90 * kRadPerDeg, 1e-6);
  EXPECT_LT(st.samples.back().pointing_error_rad, 1e-9);
  EXPECT_GT(st.max_pointing_error_rad, 0.0);  // it could not point at once: that is reported
}

TEST(IkFollower, AwayFromSingularitiesItIsExactWithJacobianFeedforward) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  const auto chain = chain_of(test::gimbal_yaw_roll_pitch());
  for (int it = 0; it < 10; ++it) {
    const Vec3 a = test::random_vec(rng, 0.4), b = test::random_vec(rng, 0.4);
    const Path wobble = [=](double t) {
      return turn(Vec3::UnitZ(), a.x() * std::sin(t) + b.x()) * turn(Vec3::UnitX(), a.y() * std::sin(0.7 * t)) *
             turn(Vec3::UnitY(), a.z() * std::cos(1.3 * t) + b.z());
    };
    const StreamStats st = follow_and_check(chain, wobble, 6.0, 250, JointVector::Zero(3));
    ASSERT_FALSE(HasFailure());
    for (std::size_t k = 1; k + 1 < st.samples.size(); ++k) {
      const auto& s = st.samples[k];
      EXPECT_EQ(s.status, FollowStatus::kExact);
      EXPECT_LT(s.pointing_error_rad, 1e-9);
      // The feedforward (from ω) agrees with the central difference of the positions.
      const JointVector diff = (st.samples[k + 1].position_rad - st.samples[k - 1].position_rad) * (250.0 / 2);
      EXPECT_LT((s.velocity_rad_s - diff).cwiseAbs().maxCoeff(), 1e-3) << k;
    }
  }
}

}  // namespace
}  // namespace qservo
