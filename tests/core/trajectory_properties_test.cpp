// Properties every interpolation method must have (docs/contributing/testing.md, property
// tests), run over every method on seeded random programs.
#include <gtest/gtest.h>

#include "qservo/interpolation/trajectory.hpp"
#include "support/programs.hpp"
#include "support/seeded.hpp"

namespace qservo {
namespace {
using test::iterations;
using test::random_program;
using test::seed_note;
using test::seeded_rng;

std::unique_ptr<const Trajectory> build(const Program& p) {
  auto t = build_trajectory(p);
  EXPECT_TRUE(t) << (t ? "" : t.error().what());
  return t ? std::move(*t) : nullptr;
}

class EveryMethod : public ::testing::TestWithParam<Method> {
 protected:
  // Spring builds offline (tens of ms each): fewer cases, still seeded and scalable.
  int cases() const {
    return GetParam() == Method::kSpring ? std::max(3, iterations() / 50) : std::max(10, iterations() / 4);
  }
};

TEST_P(EveryMethod, PassesThroughEveryKeyWithUnitNorm) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (int n = 0; n < cases(); ++n) {
    const Program p = random_program(rng, GetParam(), 2 + n % 6, 2.0, 0.3);
    const auto traj = build(p);
    ASSERT_TRUE(traj);
    for (const Keyframe& k : p.keyframes) {
      EXPECT_LT(angle_between(traj->sample(k.t_s).q, k.q), 1e-12) << "key at " << k.t_s;
      if (k.hold_s > 0) {
        EXPECT_LT(angle_between(traj->sample(k.t_s + k.hold_s).q, k.q), 1e-12);
      }
    }
    for (double t = traj->start_time(); t <= traj->end_time(); t += 0.0173) {
      const auto s = traj->sample(t);
      EXPECT_NEAR(s.q.norm(), 1.0, 1e-12);
      EXPECT_TRUE(s.omega.allFinite() && s.alpha.allFinite());
    }
  }
}

TEST_P(EveryMethod, NegatingAnyKeyChangesNothing) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (int n = 0; n < cases(); ++n) {
    Program p = random_program(rng, GetParam(), 3 + n % 5);
    const auto a = build(p);
    for (auto& k : p.keyframes)
      if (test::uniform(rng, 0, 1) < 0.5) k.q.coeffs() = -k.q.coeffs();
    const auto b = build(p);
    for (double t = a->start_time(); t <= a->end_time(); t += 0.05) {
      const auto sa = a->sample(t), sb = b->sample(t);
      EXPECT_LT(angle_between(sa.q, sb.q), 1e-12);
      EXPECT_LT((sa.omega - sb.omega).norm(), 1e-9);
    }
  }
}

TEST_P(EveryMethod, OmegaAndAlphaMatchFiniteDifferences) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  const double h = 1e-6;
  for (int n = 0; n < cases(); ++n) {
    const Program p = random_program(rng, GetParam(), 2 + n % 6, 2.0, 0.2);
    const auto traj = build(p);
    for (int m = 0; m < 40; ++m) {
      const double t = test::uniform(rng, traj->start_time() + 2 * h, traj->end_time() - 2 * h);
      const auto s = traj->sample(t), sp = traj->sample(t + h), sm = traj->sample(t - h);
      // ω from the relative rotation over ±h (world frame): rotvec(q(t+h) q(t-h)*) / 2h.
      const Quat d = sp.q * sm.q.conjugate();
      const Vec3 omega_fd = 2.0 * quat_log(d.w() < 0 ? Quat(-d.coeffs()) : d) / (2 * h);
      const Vec3 alpha_fd = (sp.omega - sm.omega) / (2 * h);
      const double scale = 1.0 + s.omega.norm();
      // Skip samples straddling a knot, where the method may (by definition) have a kink.
      bool near_knot = false;
      for (double k : traj->knot_times()) near_knot |= std::abs(k - t) < 3 * h;
      if (near_knot) continue;
      EXPECT_LT((s.omega - omega_fd).norm(), 1e-5 * scale) << "t=" << t;
      EXPECT_LT((s.alpha - alpha_fd).norm(), 2e-3 * (1.0 + s.alpha.norm())) << "t=" << t;
    }
  }
}

TEST_P(EveryMethod, RestsAtTheEndsAndAtHolds) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (int n = 0; n < cases(); ++n) {
    Program p = random_program(rng, GetParam(), 4 + n % 3);
    p.keyframes[1].hold_s = 0.5;
    for (std::size_t i = 2; i < p.keyframes.size(); ++i) p.keyframes[i].t_s += 0.5;
    const auto traj = build(p);
    const double eps = 1e-9;
    for (double t : {traj->start_time() + eps, traj->end_time() - eps, p.keyframes[1].t_s - eps,
                     p.keyframes[1].t_s + 0.25, p.keyframes[1].t_s + 0.5 + eps}) {
      EXPECT_LT(traj->sample(t).omega.norm(), 1e-6) << "t=" << t;
    }
    // Before the start and after the end: at rest at the first and last key.
    EXPECT_LT(angle_between(traj->sample(-5).q, p.keyframes.front().q), 1e-12);
    EXPECT_LT(angle_between(traj->sample(1e6).q, p.keyframes.back().q), 1e-12);
    EXPECT_EQ(traj->sample(1e6).omega.norm(), 0.0);
  }
}

TEST_P(EveryMethod, ConstantProgramGivesConstantOutput) {
  Program p;
  p.method = GetParam();
  const Quat q = Quat(0.3, -0.5, 0.2, 0.7).normalized();
  for (double t : {0.0, 0.7, 3.0, 3.1}) p.keyframes.push_back({t, q, 0.0});
  const auto traj = build(p);
  for (double t = 0; t <= 3.1; t += 0.01) {
    const auto s = traj->sample(t);
    EXPECT_LT(angle_between(s.q, q), 1e-14);
    EXPECT_LT(s.omega.norm(), 1e-12);
    EXPECT_LT(s.alpha.norm(), 1e-10);
  }
}

TEST_P(EveryMethod, NearlyEqualKeysGiveNoNaN) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  Program p;
  p.method = GetParam();
  Quat q = test::random_quat(rng);
  for (int i = 0; i < 6; ++i) {
    p.keyframes.push_back({0.5 * i, q, 0.0});
    q = q * quat_exp(0.5e-9 * test::random_unit_vec(rng));  // keys 1e-9 rad apart
  }
  const auto traj = build(p);
  for (double t = 0; t <= 2.5; t += 0.001) {
    const auto s = traj->sample(t);
    ASSERT_TRUE(s.q.coeffs().allFinite() && s.omega.allFinite() && s.alpha.allFinite()) << "t=" << t;
    EXPECT_LT(s.omega.norm(), 1e-6);
  }
}

TEST_P(EveryMethod, TimeAtExactlyAKeyIsThatKey) {
  auto rng = seeded_rng();
  const Program p = random_program(rng, GetParam(), 5);
  const auto traj = build(p);
  for (const auto& k : p.keyframes) EXPECT_LT(angle_between(traj->sample(k.t_s).q, k.q), 1e-12);
}

TEST_P(EveryMethod, VelocityPathAgreesWithTheFullSample) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (int n = 0; n < cases(); ++n) {
    const Program p = random_program(rng, GetParam(), 2 + n % 6, 2.5, 0.2);
    const auto traj = build(p);
    for (int m = 0; m < 200; ++m) {
      const double t = test::uniform(rng, traj->start_time() - 0.1, traj->end_time() + 0.1);
      const auto full = traj->sample(t);
      const auto fast = traj->sample_velocity(t);
      EXPECT_LT((full.q.coeffs() - fast.q.coeffs()).norm(), 1e-14) << "t=" << t;
      EXPECT_LT((full.omega - fast.omega).norm(), 1e-12 * (1.0 + full.omega.norm())) << "t=" << t;
    }
  }
}

std::string method_name(const ::testing::TestParamInfo<Method>& info) {
  std::string s(to_string(info.param));
  for (char& c : s)
    if (c == '-') c = '_';
  return s;
}

INSTANTIATE_TEST_SUITE_P(Trajectory, EveryMethod, ::testing::ValuesIn(kAllMethods), method_name);

// ω is continuous at interior keys for the C1 methods, α too for c2.
class SmoothMethod : public ::testing::TestWithParam<Method> {};

TEST_P(SmoothMethod, AngularVelocityIsContinuousAcrossInteriorKeys) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  const int cases = GetParam() == Method::kSpring ? 3 : std::max(10, iterations() / 4);
  for (int n = 0; n < cases; ++n) {
    const Program p = random_program(rng, GetParam(), 3 + n % 5, 1.5);
    const auto traj = build(p);
    for (std::size_t i = 1; i + 1 < p.keyframes.size(); ++i) {
      const double t = p.keyframes[i].t_s, e = 1e-10;
      const auto l = traj->sample(t - e), r = traj->sample(t + e);
      EXPECT_LT((l.omega - r.omega).norm(), 1e-6) << to_string(GetParam()) << " key " << i;
      if (GetParam() == Method::kC2) {
        EXPECT_LT((l.alpha - r.alpha).norm(), 1e-5) << "alpha at key " << i;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Trajectory, SmoothMethod, ::testing::Values(Method::kSquad, Method::kSpring, Method::kC2),
                         method_name);

}  // namespace
}  // namespace qservo
