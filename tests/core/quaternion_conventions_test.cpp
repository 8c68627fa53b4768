// The conventions written at the top of quaternion.hpp and conversions.hpp, one test each.
#include <gtest/gtest.h>

#include <numbers>

#include "qservo/rotation/conversions.hpp"
#include "qservo/rotation/quaternion.hpp"

namespace qservo {
namespace {

TEST(Conventions, ConstructorIsScalarFirstAndHamiltonProductHasIjEqualK) {
  const Quat i(0, 1, 0, 0), j(0, 0, 1, 0);
  const Quat k = i * j;
  EXPECT_DOUBLE_EQ(k.w(), 0.0);
  EXPECT_DOUBLE_EQ(k.z(), 1.0);
  const Quat ji = j * i;
  EXPECT_DOUBLE_EQ(ji.z(), -1.0);
}

TEST(Conventions, HalfAngleQuaternionRotatesByTwiceTheAngleActively) {
  // [cos θ, sin θ z] with θ = π/4 rotates +x by +90° about z, to +y (right-hand rule).
  const Quat q(std::cos(std::numbers::pi / 4), 0, 0, std::sin(std::numbers::pi / 4));
  const Vec3 r = rotate(q, Vec3::UnitX());
  EXPECT_NEAR((r - Vec3::UnitY()).norm(), 0.0, 1e-15);
  EXPECT_NEAR((to_matrix(q) * Vec3::UnitX() - Vec3::UnitY()).norm(), 0.0, 1e-15);
}

TEST(Conventions, FirstThenSecondIsSecondTimesFirst) {
  const Quat about_z = elementary_rotation(2, std::numbers::pi / 2);
  const Quat about_x = elementary_rotation(0, std::numbers::pi / 2);
  // +y --(z, 90°)--> -x --(x, 90°)--> -x.  The other order: +y --x--> +z --z--> +z.
  EXPECT_NEAR((rotate(about_x * about_z, Vec3::UnitY()) + Vec3::UnitX()).norm(), 0.0, 1e-15);
  EXPECT_NEAR((rotate(about_z * about_x, Vec3::UnitY()) - Vec3::UnitZ()).norm(), 0.0, 1e-15);
}

TEST(Conventions, LogIsTheHalfAngleVectorAndRotationVectorTheFullAngle) {
  const Quat q = elementary_rotation(1, 0.6);  // 0.6 rad about y
  EXPECT_NEAR((quat_log(q) - Vec3(0, 0.3, 0)).norm(), 0.0, 1e-16);
  EXPECT_NEAR((to_rotation_vector(q) - Vec3(0, 0.6, 0)).norm(), 0.0, 1e-16);
}

TEST(Conventions, AnglesAndVectorsUseTheNonNegativeScalarRepresentative) {
  const Quat q = elementary_rotation(2, 0.5);
  const Quat neg(-q.w(), -q.x(), -q.y(), -q.z());
  EXPECT_NEAR((to_rotation_vector(neg) - to_rotation_vector(q)).norm(), 0.0, 1e-16);
  EXPECT_NEAR(to_axis_angle(neg).angle_rad, 0.5, 1e-16);
  EXPECT_GE(canonical(neg).w(), 0.0);
  // At w = 0 the first non-zero vector component decides.
  EXPECT_GT(canonical(Quat(0, -1, 0, 0)).x(), 0.0);
  EXPECT_GT(canonical(Quat(0, 0, -0.6, 0.8)).y(), 0.0);
}

TEST(Conventions, IntrinsicUpperCaseComposesOnTheRightExtrinsicOnTheLeft) {
  const Vec3 a(0.3, -0.2, 0.7);
  const Quat zyx = *quat_from_euler(*parse_euler_sequence("ZYX"), a);
  const Quat expected = elementary_rotation(2, a[0]) * elementary_rotation(1, a[1]) * elementary_rotation(0, a[2]);
  EXPECT_LT((zyx.coeffs() - expected.coeffs()).norm(), 1e-15);
  // Extrinsic xyz with reversed angles is the same rotation as intrinsic ZYX.
  const Quat xyz = *quat_from_euler(*parse_euler_sequence("xyz"), Vec3(a[2], a[1], a[0]));
  EXPECT_LT((xyz.coeffs() - zyx.coeffs()).norm(), 1e-15);
}

TEST(Conventions, LookAtPointsBodyXAlongTheDirectionWithZeroRoll) {
  const Vec3 d = Vec3(1, 1, 1).normalized();
  const Quat q = *quat_look_at(d);
  EXPECT_NEAR((rotate(q, Vec3::UnitX()) - d).norm(), 0.0, 1e-15);
  EXPECT_NEAR(rotate(q, Vec3::UnitY()).z(), 0.0, 1e-15);  // body y horizontal
  EXPECT_GT(rotate(q, Vec3::UnitZ()).z(), 0.0);           // body z up-ish
  // A positive pitch (about body y) points the boresight down.
  EXPECT_LT(rotate(elementary_rotation(1, 0.2), Vec3::UnitX()).z(), 0.0);
}

}  // namespace
}  // namespace qservo
