// Chapter 3 of the seed report ("Quaternions, Interpolation and Animation", Dam, Koch,
// Lillholm 1998) as seeded property tests: every proposition that states a computable fact,
// checked over random inputs, plus the edge cases where the numerics branch.
#include <gtest/gtest.h>

#include <numbers>

#include "qservo/rotation/conversions.hpp"
#include "qservo/rotation/quaternion.hpp"
#include "support/seeded.hpp"

namespace qservo {
namespace {
using test::iterations;
using test::random_quat;
using test::random_unit_vec;
using test::random_vec;
using test::seed_note;
using test::seeded_rng;
using test::uniform;

// A general (non-unit) quaternion with each component in [-3, 3].
Quat random_general(std::mt19937_64& rng) {
  return Quat(uniform(rng, -3, 3), uniform(rng, -3, 3), uniform(rng, -3, 3), uniform(rng, -3, 3));
}
Quat add(const Quat& a, const Quat& b) { return Quat(a.coeffs() + b.coeffs()); }
double dist(const Quat& a, const Quat& b) { return (a.coeffs() - b.coeffs()).norm(); }
Quat pure(const Vec3& v) { return Quat(0, v.x(), v.y(), v.z()); }

TEST(SeedCh3, Prop8ConjugateIdentities) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (int n = 0; n < iterations(); ++n) {
    const Quat p = random_general(rng), q = random_general(rng);
    EXPECT_LT(dist(q.conjugate().conjugate(), q), 1e-15);                              // (q*)* = q
    EXPECT_LT(dist((p * q).conjugate(), q.conjugate() * p.conjugate()), 1e-13);        // (pq)* = q*p*
    EXPECT_LT(dist(add(p, q).conjugate(), add(p.conjugate(), q.conjugate())), 1e-15);  // (p+q)*
    EXPECT_LT(dist(q * q.conjugate(), q.conjugate() * q), 1e-13);                      // qq* = q*q
    EXPECT_LT((q * q.conjugate()).vec().norm(), 1e-13);                                // and it is real
  }
}

TEST(SeedCh3, Prop9NormIdentities) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (int n = 0; n < iterations(); ++n) {
    const Quat p = random_general(rng), q = random_general(rng);
    const double n31 = std::sqrt(q.w() * q.w() + q.vec().dot(q.vec()));
    EXPECT_NEAR(q.norm(), n31, 1e-14);                            // 3.1
    EXPECT_NEAR(std::sqrt((q * q.conjugate()).w()), n31, 1e-14);  // definition 8
    EXPECT_NEAR(q.conjugate().norm(), q.norm(), 1e-15);           // 3.2
    EXPECT_NEAR((p * q).norm(), p.norm() * q.norm(), 1e-12);      // 3.3
    EXPECT_NEAR(dot(q, q), q.squaredNorm(), 1e-13);               // corollary 2
  }
}

TEST(SeedCh3, Lemma2InverseIsConjugateOverSquaredNorm) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (int n = 0; n < iterations(); ++n) {
    const Quat q = random_general(rng);
    if (q.norm() < 1e-3) continue;
    const Quat inv(q.conjugate().coeffs() / q.squaredNorm());
    EXPECT_LT(dist(inv, q.inverse()), 1e-12);
    EXPECT_LT(dist(q * inv, Quat::Identity()), 1e-13);
    EXPECT_LT(dist(inv * q, Quat::Identity()), 1e-13);
  }
}

TEST(SeedCh3, Props13And14UnitQuaternionsAreASubgroup) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (int n = 0; n < iterations(); ++n) {
    const Quat p = random_quat(rng), q = random_quat(rng);
    EXPECT_NEAR((p * q).norm(), 1.0, 1e-15);             // closed under product
    EXPECT_LT(dist(q.inverse(), q.conjugate()), 1e-15);  // q⁻¹ = q*
    EXPECT_NEAR(q.inverse().norm(), 1.0, 1e-15);         // inverse is unit
  }
}

TEST(SeedCh3, Prop12EveryUnitQuaternionIsCosThetaSinThetaN) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (int n = 0; n < iterations(); ++n) {
    const Quat q = random_quat(rng);
    const Vec3 l = quat_log(q);  // θ n with θ ∈ [0, π]
    const double th = l.norm();
    EXPECT_LE(th, std::numbers::pi);
    EXPECT_LT(dist(quat_exp(l), q), 1e-15);  // exp ∘ log = id (definitions 14, 15)
    EXPECT_NEAR(std::cos(th), q.w(), 1e-15);
  }
}

TEST(SeedCh3, Prop15LogOfPowerIsScaledLog) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (int n = 0; n < iterations(); ++n) {
    const Quat q = random_quat(rng);
    const double th = quat_log(q).norm();
    // The identity holds on the principal branch: |tθ| <= π.
    const double t = uniform(rng, -1.0, 1.0) * (th > 0 ? std::min(3.0, std::numbers::pi / th) : 3.0) * 0.999;
    EXPECT_LT((quat_log(quat_pow(q, t)) - t * quat_log(q)).norm(), 1e-14);
  }
}

TEST(SeedCh3, Prop16PowersAdd) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (int n = 0; n < iterations(); ++n) {
    const Quat q = random_quat(rng);
    const double a = uniform(rng, -3, 3), b = uniform(rng, -3, 3);
    EXPECT_LT(dist(quat_pow(q, a) * quat_pow(q, b), quat_pow(q, a + b)), 1e-14);
  }
}

TEST(SeedCh3, Prop17PowerOfPowerMultipliesExponents) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (int n = 0; n < iterations(); ++n) {
    const Quat p = random_quat(rng);
    const double th = quat_log(p).norm();
    const double a = uniform(rng, -1.0, 1.0) * (th > 0 ? std::min(3.0, std::numbers::pi / th) : 3.0) * 0.999;
    const double b = uniform(rng, -3, 3);
    EXPECT_LT(dist(quat_pow(quat_pow(p, a), b), quat_pow(p, a * b)), 1e-13);
  }
}

TEST(SeedCh3, Prop20ConjugationCommutesWithPower) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (int n = 0; n < iterations(); ++n) {
    const Quat q = random_quat(rng), p = random_quat(rng);
    const double t = uniform(rng, -3, 3);
    const Quat lhs = q * quat_pow(p, t) * q.conjugate();
    const Quat rhs = quat_pow(q * p * q.conjugate(), t);
    EXPECT_LT(dist(lhs, rhs), 1e-13);
  }
}

TEST(SeedCh3, Prop21ConjugationIsRodriguesRotationByTwiceTheHalfAngle) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (int n = 0; n < iterations(); ++n) {
    const double th = uniform(rng, -std::numbers::pi, std::numbers::pi);
    const Vec3 axis = random_unit_vec(rng);
    const Vec3 r = random_vec(rng, 5.0);
    const Quat q(std::cos(th), std::sin(th) * axis.x(), std::sin(th) * axis.y(), std::sin(th) * axis.z());
    const Quat p_rot = q * pure(r) * q.conjugate();
    const double a = 2.0 * th;  // eq. 3.4 with the rotation angle 2θ
    const Vec3 rodrigues = (1 - std::cos(a)) * r.dot(axis) * axis + std::cos(a) * r + std::sin(a) * axis.cross(r);
    EXPECT_NEAR(p_rot.w(), 0.0, 1e-13);  // prop 19: the scalar part is kept
    EXPECT_LT((p_rot.vec() - rodrigues).norm(), 1e-13);
    EXPECT_LT((rotate(q, r) - rodrigues).norm(), 1e-13);
    EXPECT_NEAR(rotate(q, r).norm(), r.norm(), 1e-13);  // prop 19: length is kept
  }
}

TEST(SeedCh3, Prop22RotationByQ1ThenQ2IsQ2Q1) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (int n = 0; n < iterations(); ++n) {
    const Quat q1 = random_quat(rng), q2 = random_quat(rng);
    const Vec3 r = random_vec(rng, 5.0);
    EXPECT_LT((rotate(q2, rotate(q1, r)) - rotate(q2 * q1, r)).norm(), 1e-13);
  }
}

TEST(SeedCh3, Prop23DerivativeOfPowerAgainstFiniteDifference) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  const double h = 1e-5;
  for (int n = 0; n < iterations(); ++n) {
    const Quat q = random_quat(rng);
    const double t = uniform(rng, -2, 2);
    const Quat analytic = quat_pow(q, t) * pure(quat_log(q));
    const Quat fd((quat_pow(q, t + h).coeffs() - quat_pow(q, t - h).coeffs()) / (2 * h));
    EXPECT_LT(dist(analytic, fd), 1e-8);  // central difference error ~ h²/6 |q'''| ~ 2e-10 θ³
  }
}

TEST(SeedCh3, QAndMinusQRotateEveryVectorIdentically) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (int n = 0; n < iterations(); ++n) {
    const Quat q = random_quat(rng);
    const Quat neg(-q.coeffs());
    const Vec3 r = random_vec(rng, 5.0);
    EXPECT_LT((rotate(q, r) - rotate(neg, r)).norm(), 1e-14);
    EXPECT_LT(dist(neg * pure(r) * neg.conjugate(), q * pure(r) * q.conjugate()), 1e-13);
    EXPECT_NEAR(angle_between(q, neg), 0.0, 1e-15);
  }
}

// θ is the half angle of q = [cos θ, sin θ n]; the rotation angle is 2θ.
class EdgeAngle : public ::testing::TestWithParam<double> {};

TEST_P(EdgeAngle, LogExpPowAndAngleStayAccurate) {
  const double th = GetParam();
  const Vec3 n = Vec3(1, -2, 2).normalized();
  const Quat q(std::cos(th), std::sin(th) * n.x(), std::sin(th) * n.y(), std::sin(th) * n.z());
  EXPECT_LT(dist(quat_exp(quat_log(q)), q), 1e-15);
  if (th < std::numbers::pi) {  // at exactly θ = π the axis is lost in the (0, 0, 0) vector part
    EXPECT_NEAR(quat_log(q).norm(), th, 1e-15 * std::max(1.0, th));
    EXPECT_LT((quat_log(q) - th * n).norm(), 1e-6 * std::max(th, 1e-300) + 1e-15);
  }
  // Angle from identity, in the atan2 form: accurate even at 1e-8 where acos would give 0.
  const double expected_angle = th <= std::numbers::pi / 2 ? 2 * th : 2 * (std::numbers::pi - th);  // q ~ -q
  EXPECT_NEAR(angle_between(Quat::Identity(), q), expected_angle, 1e-15 + 1e-15 * expected_angle);
  if (th > 0 && th < 1e-6) {
    EXPECT_GT(angle_between(Quat::Identity(), q), 0.0);
  }
  // Powers stay unit and half a power twice is the whole.
  const Quat half = quat_pow(q, 0.5);
  EXPECT_NEAR(half.norm(), 1.0, 1e-15);
  EXPECT_LT(dist(half * half, q), 1e-15);
  // The rotation vector has length 2θ folded to [0, π].
  EXPECT_NEAR(to_rotation_vector(q).norm(), expected_angle, 1e-15 + 1e-15 * expected_angle);
}

INSTANTIATE_TEST_SUITE_P(SeedCh3, EdgeAngle,
                         ::testing::Values(0.0, 1e-8, 1e-4, 0.5, std::numbers::pi / 2, std::numbers::pi - 1e-9,
                                           std::numbers::pi),
                         [](const auto& param_info) { return "case" + std::to_string(param_info.index); });

TEST(SeedCh3, WEqualsMinusOneIsTheIdentityRotation) {
  const Quat minus_one(-1, 0, 0, 0);
  EXPECT_LT((quat_log(minus_one)).norm(), 1e-300);  // the axis is undefined; log returns 0
  EXPECT_NEAR(angle_between(Quat::Identity(), minus_one), 0.0, 0.0);
  EXPECT_LT((to_rotation_vector(minus_one)).norm(), 1e-300);
  EXPECT_LT((rotate(minus_one, Vec3(1, 2, 3)) - Vec3(1, 2, 3)).norm(), 1e-15);
  EXPECT_LT(dist(canonical(minus_one), Quat::Identity()), 0.0 + 1e-300);
}

TEST(SeedCh3, AlignHemispheresMakesConsecutiveDotsNonNegativeWithoutChangingRotations) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  std::vector<Quat> keys;
  for (int n = 0; n < 50; ++n) keys.push_back(random_quat(rng));
  const std::vector<Quat> original = keys;
  align_hemispheres(keys);
  for (std::size_t n = 0; n < keys.size(); ++n) {
    EXPECT_NEAR(angle_between(keys[n], original[n]), 0.0, 1e-15);
    if (n > 0) {
      EXPECT_GE(dot(keys[n - 1], keys[n]), 0.0);
    }
  }
  EXPECT_EQ(align_hemispheres(keys), 0u);  // idempotent
}

// Chapter 4: with R = Rz(γ) Ry(β) Rx(α) (intrinsic ZYX, angles (γ, β, α)) at β = ±90°, R depends
// only on α ∓ γ, and the Euler round trip still returns the same rotation.
TEST(SeedCh4, GimbalLockDependsOnlyOnAlphaMinusOrPlusGamma) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  const auto zyx = *parse_euler_sequence("ZYX");
  for (int n = 0; n < iterations(); ++n) {
    const double alpha = uniform(rng, -std::numbers::pi, std::numbers::pi),
                 gamma = uniform(rng, -std::numbers::pi, std::numbers::pi);
    const double delta = uniform(rng, -1, 1);
    for (double beta : {std::numbers::pi / 2, -std::numbers::pi / 2}) {
      const double s = beta > 0 ? 1.0 : -1.0;  // keep α - sγ fixed
      const Quat a = *quat_from_euler(zyx, Vec3(gamma, beta, alpha));
      const Quat b = *quat_from_euler(zyx, Vec3(gamma + s * delta, beta, alpha + delta));
      EXPECT_NEAR(angle_between(a, b), 0.0, 1e-14);
      // Changing the other combination does change the rotation.
      const Quat c = *quat_from_euler(zyx, Vec3(gamma - s * delta, beta, alpha + delta));
      if (std::abs(delta) > 1e-3) {
        EXPECT_GT(angle_between(a, c), 1e-4);
      }
      // Round trip at the singularity: the defined branch zeroes the third angle (α here).
      const Vec3 back = to_euler(a, zyx);
      EXPECT_EQ(back[2], 0.0);
      EXPECT_NEAR(std::abs(back[1]), std::numbers::pi / 2, 1e-7);
      EXPECT_NEAR(angle_between(*quat_from_euler(zyx, back), a), 0.0, 1e-12);
    }
  }
}

}  // namespace
}  // namespace qservo
