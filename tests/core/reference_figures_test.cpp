// docs/reference/interpolation.md's reference figures: ∫|α|² dt over segment interiors and the velocity jump at
// interior keys, for the six Dam-Koch-Lillholm keys at three spacings. The figures use plain
// ends (s_0 = q_0 for Squad, scipy's mean-rate ends for C2), so these tests build through
// core's internal builders; the velocity jumps do not depend on the ends.
#include <gtest/gtest.h>

#include "piecewise.hpp"
#include "qservo/interpolation/trajectory.hpp"
#include "qservo/interpolation/trajectory_metrics.hpp"
#include "support/programs.hpp"
#include "support/scipy_spline.hpp"

namespace qservo {
namespace {

struct Figures {
  double energy;    // ∫|α|² dt over segment interiors
  double max_jump;  // largest |Δω| at an interior key [rad/s]
};

Figures measure(const Trajectory& traj) {
  const TrajectoryMetrics m = measure_trajectory(traj, 4000);
  return {m.energy, m.omega_jump};
}

std::vector<detail::Piece> pieces_of(const std::vector<double>& times) {
  return detail::decompose(*validate(test::dam6(times, Method::kSquad)));
}

Figures squad_plain(const std::vector<double>& times, detail::SquadTangents tangents) {
  return measure(*detail::build_squad(pieces_of(times), tangents, detail::SquadEnds::kPlain));
}

Figures c2_scipy_ends(const std::vector<double>& times) {
  return measure(*test::c2_with_scipy_ends(pieces_of(times).front().run));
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
    const auto energy = [&](Method m) { return measure(**build_trajectory(test::dam6(*times, m))).energy; };
    const double squad = energy(Method::kSquad), c2 = energy(Method::kC2), spring = energy(Method::kSpring);
    std::cout << "[ figures  ] squad " << squad << "  c2 " << c2 << "  spring " << spring << "\n";
    EXPECT_LT(c2, squad);
    EXPECT_LT(spring, squad);
  }
}

}  // namespace
}  // namespace qservo
