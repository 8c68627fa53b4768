// MATH.md's reference figures: ∫|α|² dt over segment interiors and the velocity jump at
// interior keys, for the six Dam-Koch-Lillholm keys at three spacings. The figures use plain
// ends (s_0 = q_0 for Squad, scipy's mean-rate ends for C2), so these tests build through
// core's internal builders; the velocity jumps do not depend on the ends.
#include <gtest/gtest.h>

#include "piecewise.hpp"
#include "qservo/core/trajectory.hpp"
#include "support/programs.hpp"

namespace qservo {
namespace {

struct Figures {
  double energy;    // ∫|α|² dt over segment interiors
  double max_jump;  // largest |Δω| at an interior key [rad/s]
};

Figures measure(const Trajectory& traj, const std::vector<double>& keys) {
  Figures f{0, 0};
  for (std::size_t i = 0; i + 1 < keys.size(); ++i) {
    const int n = 4000;  // Simpson's rule on each segment's open interior
    const double a = keys[i], b = keys[i + 1], h = (b - a) / n;
    double sum = 0;
    for (int k = 0; k <= n; ++k) {
      const double t = std::clamp(a + k * h, a + 1e-12, b - 1e-12);
      const double w = (k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2);
      sum += w * traj.sample(t).alpha.squaredNorm();
    }
    f.energy += sum * h / 3;
    if (i > 0) f.max_jump = std::max(f.max_jump, (traj.sample(a + 1e-10).omega - traj.sample(a - 1e-10).omega).norm());
  }
  return f;
}

std::vector<detail::Piece> pieces_of(const std::vector<double>& times) {
  return detail::decompose(*validate(test::dam6(times, Method::kSquad)));
}

Figures squad_plain(const std::vector<double>& times, detail::SquadTangents tangents) {
  return measure(*detail::build_squad(pieces_of(times), tangents, detail::SquadEnds::kPlain), times);
}

Figures c2_scipy_ends(const std::vector<double>& times) {
  const auto pieces = pieces_of(times);
  const detail::Run& r = pieces.front().run;
  const std::size_t n = r.t.size();
  const Vec3 first = 2.0 * quat_log(r.q[0].conjugate() * r.q[1]) / (r.t[1] - r.t[0]);
  const Vec3 last = 2.0 * quat_log(r.q[n - 2].conjugate() * r.q[n - 1]) / (r.t[n - 1] - r.t[n - 2]);
  using Slot = detail::PiecewiseTrajectory<detail::C2Segment>::Slot;
  std::vector<Slot> slots;
  for (const auto& s : detail::solve_c2_run(r, first, last)) slots.push_back({false, Quat::Identity(), s});
  const detail::PiecewiseTrajectory<detail::C2Segment> traj(Method::kC2, r.t, r.t, std::move(slots));
  return measure(traj, times);
}

TEST(ReferenceFigures, ShoemakeSquadIsC1OnlyWithEqualSpacing) {
  const auto uniform = squad_plain(test::kDamUniform, detail::SquadTangents::kShoemake);
  const auto mild = squad_plain(test::kDamMild, detail::SquadTangents::kShoemake);
  const auto strong = squad_plain(test::kDamStrong, detail::SquadTangents::kShoemake);
  EXPECT_NEAR(uniform.energy, 27.8, 0.3);
  EXPECT_LT(uniform.max_jump, 1e-6);
  EXPECT_NEAR(mild.energy, 24.3, 0.3);
  EXPECT_NEAR(mild.max_jump, 0.44, 0.01);
  EXPECT_NEAR(strong.energy, 230, 3);
  EXPECT_NEAR(strong.max_jump, 3.13, 0.02);
}

TEST(ReferenceFigures, WeightedSquadIsC1ForAnySpacingAndEqualsShoemakeWhenUniform) {
  const auto uniform = squad_plain(test::kDamUniform, detail::SquadTangents::kWeighted);
  const auto mild = squad_plain(test::kDamMild, detail::SquadTangents::kWeighted);
  const auto strong = squad_plain(test::kDamStrong, detail::SquadTangents::kWeighted);
  EXPECT_NEAR(uniform.energy, 27.8, 0.3);
  EXPECT_NEAR(mild.energy, 20.3, 0.3);
  EXPECT_NEAR(strong.energy, 94.4, 1.0);
  for (const auto& f : {uniform, mild, strong}) EXPECT_LT(f.max_jump, 1e-6);
}

TEST(ReferenceFigures, C2SplineEnergies) {
  EXPECT_NEAR(c2_scipy_ends(test::kDamUniform).energy, 22.5, 0.3);
  EXPECT_NEAR(c2_scipy_ends(test::kDamMild).energy, 16.4, 0.3);
  EXPECT_NEAR(c2_scipy_ends(test::kDamStrong).energy, 83.3, 1.0);
}

// With the product's rest ends: spring and c2 are smoother than squad on all three programs.
TEST(ReferenceFigures, SpringAndC2AreSmootherThanSquadWithRestEnds) {
  for (const auto* times : {&test::kDamUniform, &test::kDamMild, &test::kDamStrong}) {
    const auto energy = [&](Method m) { return measure(**build_trajectory(test::dam6(*times, m)), *times).energy; };
    const double squad = energy(Method::kSquad), c2 = energy(Method::kC2), spring = energy(Method::kSpring);
    std::cout << "[ figures  ] squad " << squad << "  c2 " << c2 << "  spring " << spring << "\n";
    EXPECT_LT(c2, squad);
    EXPECT_LT(spring, squad);
  }
}

}  // namespace
}  // namespace qservo
