// Conversions: golden values from scipy (tests/data/make_euler_golden.py), round trips over
// random rotations, the Euler singularity for every sequence, and rejection of bad input.
#include "qservo/rotation/conversions.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <numbers>
#include <set>
#include <sstream>

#include "qservo/base/units.hpp"
#include "support/seeded.hpp"

namespace qservo {
namespace {
using test::iterations;
using test::random_quat;
using test::rotation_distance;
using test::seed_note;
using test::seeded_rng;
using test::uniform;

struct GoldenRow {
  std::string kind, seq;
  Vec3 angles_deg;
  Quat q;
};

std::vector<GoldenRow> load_golden() {
  std::ifstream in(std::string(QSERVO_TEST_DATA_DIR) + "/euler_golden.csv");
  std::vector<GoldenRow> rows;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string f[9];
    for (auto& x : f) std::getline(ss, x, ',');
    rows.push_back({f[0], f[1], Vec3(std::stod(f[2]), std::stod(f[3]), std::stod(f[4])),
                    Quat(std::stod(f[5]), std::stod(f[6]), std::stod(f[7]), std::stod(f[8]))});
  }
  return rows;
}

TEST(EulerGolden, FromEulerMatchesScipyComponentwiseForAll24Sequences) {
  const auto rows = load_golden();
  ASSERT_GT(rows.size(), 500u);
  std::set<std::string> seen;
  for (const auto& r : rows) {
    if (r.kind != "from_euler") continue;
    seen.insert(r.seq);
    const auto seq = parse_euler_sequence(r.seq);
    ASSERT_TRUE(seq) << r.seq;
    const Quat q = *quat_from_euler(*seq, r.angles_deg * kRadPerDeg);
    // Same sign as scipy, not just the same rotation.
    EXPECT_LT((q.coeffs() - r.q.coeffs()).cwiseAbs().maxCoeff(), 1e-12) << r.seq << " " << r.angles_deg.transpose();
  }
  EXPECT_EQ(seen.size(), 24u);
}

TEST(EulerGolden, ToEulerMatchesScipyAwayFromTheSingularity) {
  int checked = 0;
  for (const auto& r : load_golden()) {
    if (r.kind != "as_euler") continue;
    const Vec3 a = to_euler(r.q, *parse_euler_sequence(r.seq)) / kRadPerDeg;
    EXPECT_LT((a - r.angles_deg).cwiseAbs().maxCoeff(), 1e-9)
        << r.seq << " got " << a.transpose() << " want " << r.angles_deg.transpose();
    ++checked;
  }
  EXPECT_EQ(checked, 24 * 12);
}

TEST(Euler, RoundTripForEverySequenceOverRandomRotations) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (const auto& seq : all_euler_sequences()) {
    for (int n = 0; n < iterations(); ++n) {
      const Quat q = random_quat(rng);
      const Vec3 a = to_euler(q, seq);
      EXPECT_LT(rotation_distance(*quat_from_euler(seq, a), q), 1e-12) << to_string(seq);
      for (int k = 0; k < 3; ++k) EXPECT_LE(std::abs(a[k]), std::numbers::pi);
      if (seq.is_proper()) {
        EXPECT_GE(a[1], 0.0);
      } else {
        EXPECT_LE(std::abs(a[1]), std::numbers::pi / 2 + 1e-15);
      }
    }
  }
}

TEST(Euler, SingularityIsDefinedForEverySequence) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (const auto& seq : all_euler_sequences()) {
    const std::vector<double> middles = seq.is_proper()
                                            ? std::vector<double>{0.0, std::numbers::pi}
                                            : std::vector<double>{std::numbers::pi / 2, -std::numbers::pi / 2};
    for (double middle : middles) {
      for (int n = 0; n < 20; ++n) {
        const Vec3 in(uniform(rng, -std::numbers::pi, std::numbers::pi), middle,
                      uniform(rng, -std::numbers::pi, std::numbers::pi));
        const Quat q = *quat_from_euler(seq, in);
        const Vec3 out = to_euler(q, seq);
        EXPECT_EQ(out[2], 0.0) << to_string(seq);
        EXPECT_TRUE(out.allFinite());
        EXPECT_LT(rotation_distance(*quat_from_euler(seq, out), q), 1e-12) << to_string(seq);
      }
    }
  }
}

TEST(Euler, SequenceParsing) {
  EXPECT_TRUE(parse_euler_sequence("ZYX")->intrinsic);
  EXPECT_FALSE(parse_euler_sequence("zyx")->intrinsic);
  EXPECT_TRUE(parse_euler_sequence("ZXZ")->is_proper());
  EXPECT_EQ(to_string(*parse_euler_sequence("yzy")), "yzy");
  for (const char* bad : {"", "ZY", "ZYXZ", "ZZX", "ZXX", "ZyX", "ABC", "zy1"}) {
    const auto r = parse_euler_sequence(bad);
    ASSERT_FALSE(r) << bad;
    EXPECT_NE(r.error().what().find("Euler sequence"), std::string::npos);
  }
  EXPECT_NE(parse_euler_sequence("ZyX").error().what().find("mixes cases"), std::string::npos);
  EXPECT_NE(parse_euler_sequence("ZZX").error().what().find("repeats"), std::string::npos);
}

TEST(Matrix, ShepperdRoundTripIncludingNearHalfTurns) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (int n = 0; n < iterations(); ++n) {
    Quat q = random_quat(rng);
    if (n % 4 == 1) q = Quat(1e-9, q.x(), q.y(), q.z()).normalized();         // about 180°: trace ≈ -1
    if (n % 4 == 2) q = Quat(1, 1e-9 * q.x(), 1e-9 * q.y(), 0).normalized();  // near identity
    const auto back = quat_from_matrix(to_matrix(q));
    ASSERT_TRUE(back);
    EXPECT_LT(rotation_distance(*back, q), 1e-14);
    EXPECT_GE(back->w(), 0.0);
    EXPECT_NEAR(back->norm(), 1.0, 1e-15);
  }
  // Exactly 180° about each axis and about a diagonal exercises each of Shepperd's branches.
  for (const Vec3& axis : std::vector<Vec3>{Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ(), Vec3(1, 1, 0).normalized()}) {
    const Quat q = *quat_from_axis_angle(axis, std::numbers::pi);
    EXPECT_LT(rotation_distance(*quat_from_matrix(to_matrix(q)), q), 1e-15);
  }
}

TEST(Matrix, RejectsWhatIsNoRotation) {
  Mat3 m = Mat3::Identity();
  m(0, 0) = -1;
  EXPECT_NE(quat_from_matrix(m).error().what().find("reflection"), std::string::npos);
  m = 2 * Mat3::Identity();
  EXPECT_NE(quat_from_matrix(m).error().what().find("orthonormal"), std::string::npos);
  m = Mat3::Identity();
  m(1, 2) = std::nan("");
  EXPECT_NE(quat_from_matrix(m).error().what().find("non-finite"), std::string::npos);
}

TEST(AxisAngleAndRotationVector, RoundTripAndRanges) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (int n = 0; n < iterations(); ++n) {
    const Quat q = random_quat(rng);
    const AxisAngle aa = to_axis_angle(q);
    EXPECT_NEAR(aa.axis.norm(), 1.0, 1e-15);
    EXPECT_LE(aa.angle_rad, std::numbers::pi);
    EXPECT_LT(rotation_distance(*quat_from_axis_angle(aa.axis * 3.0, aa.angle_rad), q), 1e-14);
    const Vec3 rv = to_rotation_vector(q);
    EXPECT_LT(rotation_distance(*quat_from_rotation_vector(rv), q), 1e-14);
    // Angles beyond a full turn wrap to the same rotation.
    EXPECT_LT(rotation_distance(*quat_from_axis_angle(aa.axis, aa.angle_rad + 2 * std::numbers::pi), q), 1e-13);
  }
  EXPECT_EQ(to_axis_angle(Quat::Identity()).angle_rad, 0.0);
  EXPECT_FALSE(quat_from_axis_angle(Vec3::Zero(), 1.0));
  EXPECT_FALSE(quat_from_axis_angle(Vec3::UnitX(), std::numeric_limits<double>::infinity()));
  EXPECT_FALSE(quat_from_rotation_vector(Vec3(0, std::nan(""), 0)));
}

TEST(Quaternion, BoundaryRejectsZeroNonFiniteAndWrongSize) {
  EXPECT_NE(quat_from_wxyz(0, 0, 0, 0).error().what().find("zero norm"), std::string::npos);
  EXPECT_NE(quat_from_wxyz(1, std::nan(""), 0, 0).error().what().find("non-finite"), std::string::npos);
  EXPECT_NE(quat_from_wxyz(std::numeric_limits<double>::infinity(), 0, 0, 0).error().what().find("non-finite"),
            std::string::npos);
  const std::vector<double> three{1, 0, 0};
  EXPECT_NE(quat_from_wxyz(three).error().what().find("4 values"), std::string::npos);
  const auto q = quat_from_wxyz(2, 0, 0, 0);
  ASSERT_TRUE(q);
  EXPECT_EQ(q->w(), 1.0);
  EXPECT_FALSE(quat_from_euler(*parse_euler_sequence("ZYX"), Vec3(0, std::nan(""), 0)));
}

// Issue 9 class 2: huge but finite inputs normalise to the rotation they mean, or are refused
// with a message naming the range; never the identity, zero or NaN.
TEST(Conversions, HugeFiniteInputsGiveTheirRotationOrAPreciseRefusal) {
  const double h = std::sqrt(0.5);
  const auto near = [](const Expected<Quat>& q, const Quat& want) {
    return q && std::abs(std::abs(q->dot(want)) - 1.0) < 1e-15;
  };
  EXPECT_TRUE(near(quat_from_wxyz(1e308, 1e308, 0, 0), Quat(h, h, 0, 0))) << "a half turn about x";
  EXPECT_TRUE(near(quat_from_wxyz(-1.7e308, 0, 1.7e308, 0), Quat(-h, 0, h, 0)));
  EXPECT_TRUE(near(quat_from_axis_angle(Vec3(1e300, 1e300, 0), std::numbers::pi / 2), Quat(h, 0.5, 0.5, 0)));
  EXPECT_TRUE(near(quat_look_at(Vec3(1e308, 1e308, 0)),
                   Quat(std::cos(std::numbers::pi / 8), 0, 0, std::sin(std::numbers::pi / 8))));
  EXPECT_TRUE(near(quat_look_at(Vec3(0, -1e-11, 0)), *quat_look_at(Vec3(0, -1, 0)))) << "small is fine";

  const auto refused = [](const Expected<Quat>& q, const std::string& fragment) {
    return !q && q.error().message.find(fragment) != std::string::npos;
  };
  EXPECT_TRUE(refused(quat_from_rotation_vector(Vec3(1e308, 0, 0)), "beyond the ±1e6 rad"));
  EXPECT_TRUE(refused(quat_from_rotation_vector(Vec3(8e5, 8e5, 0)), "beyond the ±1e6 rad")) << "|v| = 8e5·√2";
  EXPECT_TRUE(refused(quat_look_at(Vec3(0, -1e-300, 0)), "zero length")) << "below 1e-12 counts as zero";
  EXPECT_TRUE(quat_from_rotation_vector(Vec3(1e6, 0, 0)));
  EXPECT_TRUE(refused(quat_from_axis_angle(Vec3(1, 0, 0), 1e300), "beyond the ±1e6 rad"));
  EXPECT_TRUE(refused(quat_from_euler(*parse_euler_sequence("ZYX"), Vec3(0, 0, -2e6)), "Euler angle 3"));
  EXPECT_TRUE(refused(quat_from_wxyz(1e-310, 0, 0, 0), "below 1e-12"));
  EXPECT_TRUE(refused(quat_from_wxyz(1e-200, 0, 0, 1e-200), "norm 1.41421e-200, below 1e-12"));
  EXPECT_TRUE(near(quat_from_wxyz(1e-11, 0, 0, 1e-11), Quat(h, 0, 0, h)));
  EXPECT_TRUE(refused(quat_from_wxyz(0, 0, 0, 0), "zero norm"));
  Mat3 m = Mat3::Identity();
  m(0, 0) = m(0, 1) = 1e308;
  EXPECT_TRUE(refused(quat_from_matrix(m), "not orthonormal"));
  m(0, 0) = m(0, 1) = std::numeric_limits<double>::max();
  m(1, 0) = -std::numeric_limits<double>::max();
  EXPECT_TRUE(refused(quat_from_matrix(m), "not orthonormal")) << "RᵀR has inf - inf = NaN entries";
}

TEST(LookAt, BoresightAlongDirectionZeroRollAndZenith) {
  auto rng = seeded_rng();
  SCOPED_TRACE(seed_note());
  for (int n = 0; n < iterations(); ++n) {
    const Vec3 d = test::random_vec(rng, 3.0);
    if (d.norm() < 1e-3) continue;
    const Quat q = *quat_look_at(d);
    EXPECT_LT((rotate(q, Vec3::UnitX()) - d.normalized()).norm(), 1e-14);
    EXPECT_NEAR(rotate(q, Vec3::UnitY()).z(), 0.0, 1e-14);
    EXPECT_GE(rotate(q, Vec3::UnitZ()).z(), -1e-15);
  }
  const Quat up = *quat_look_at(Vec3(0, 0, 2));  // zenith: azimuth taken as 0
  EXPECT_LT((rotate(up, Vec3::UnitX()) - Vec3::UnitZ()).norm(), 1e-15);
  EXPECT_LT((rotate(up, Vec3::UnitY()) - Vec3::UnitY()).norm(), 1e-15);
  EXPECT_FALSE(quat_look_at(Vec3::Zero()));
  EXPECT_FALSE(quat_look_at(Vec3(std::nan(""), 0, 0)));
}

}  // namespace
}  // namespace qservo
