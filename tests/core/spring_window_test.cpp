// Spring's windowed solve (issue 9): a long run is solved window by window (spring.cpp). The
// product must be the curve of the whole-run solve to well within the solver's own tolerance,
// and join continuously where one window hands over to the next.
#include <gtest/gtest.h>

#include <algorithm>
#include <iostream>

#include "piecewise.hpp"
#include "qservo/interpolation/trajectory.hpp"
#include "support/programs.hpp"

namespace qservo::detail {
namespace {

std::unique_ptr<const Trajectory> spring(const Program& p, const SpringOptions& options) {
  auto t = build_spring(decompose(*validate(p)), options);
  EXPECT_TRUE(t) << (t ? "" : t.error().what());
  return t ? std::move(*t) : nullptr;
}

struct Difference {
  double angle = 0, omega = 0;
};
Difference difference(const Trajectory& a, const Trajectory& b) {
  Difference d;
  for (double t = a.start_time(); t <= a.end_time(); t += 0.0137) {
    const auto sa = a.sample(t), sb = b.sample(t);
    d.angle = std::max(d.angle, angle_between(sa.q, sb.q));
    d.omega = std::max(d.omega, (sa.omega - sb.omega).norm());
  }
  return d;
}

// 150 keys in 3 windows against one solve of the whole run, both to a 10x tighter tolerance
// than the default, so that what differs is the cut at the windows' right ends. Measured (seed
// 20261212): 1.4e-7 rad, 3e-7 rad/s, the floor of the solves themselves (overlaps of 8 keys:
// 2.8e-6 rad, 1.7e-5 rad/s). At the default tolerance both the windows and the whole-run solve
// are ~1.2e-6 rad from the reference (the solver's own accuracy; printed).
TEST(SpringWindows, MatchTheWholeRunSolve) {
  auto rng = test::seeded_rng();
  SCOPED_TRACE(test::seed_note());
  const Program p = test::random_program(rng, Method::kSpring, 150, 1.0);
  SpringOptions whole, windowed;
  whole.window_core = 1000;
  whole.decrease_tolerance = windowed.decrease_tolerance = 1e-13;
  ASSERT_LT(windowed.window_core + windowed.window_overlap, p.keyframes.size());  // 3 windows
  SpringOptions whole_default;
  whole_default.window_core = whole.window_core;
  const auto reference = spring(p, whole), cut = spring(p, windowed);
  const auto product = spring(p, SpringOptions{}), before = spring(p, whole_default);
  ASSERT_TRUE(reference && cut && product && before);
  const Difference d = difference(*reference, *cut), dp = difference(*reference, *product),
                   db = difference(*reference, *before);
  std::cout << "[ spring   ] windows vs the whole run: " << d.angle << " rad, " << d.omega
            << " rad/s; at the default tolerance, windows " << dp.angle << " rad, " << dp.omega << " rad/s, whole run "
            << db.angle << " rad, " << db.omega << " rad/s\n";
  EXPECT_LT(d.angle, 1e-6);
  EXPECT_LT(d.omega, 5e-6);
}

// Many small windows and a hold: the curve still passes through every key, ω and α are
// continuous at every key (window junctions included; a rate held fixed at the junction key
// instead of kJunctionFrames before it gave α jumps of ~1e-4), ω agrees with finite
// differences between them, and the velocity path agrees with the full sample.
TEST(SpringWindows, JoinContinuously) {
  auto rng = test::seeded_rng();
  SCOPED_TRACE(test::seed_note());
  Program p = test::random_program(rng, Method::kSpring, 40, 1.5);
  p.keyframes[17].hold_s = 0.4;
  for (std::size_t i = 18; i < p.keyframes.size(); ++i) p.keyframes[i].t_s += 0.4;
  SpringOptions options;
  options.window_core = 3;
  options.window_overlap = 16;
  const auto traj = spring(p, options);
  ASSERT_TRUE(traj);
  for (std::size_t i = 0; i < p.keyframes.size(); ++i) {
    const Keyframe& k = p.keyframes[i];
    EXPECT_LT(angle_between(traj->sample(k.t_s).q, k.q), 1e-12) << "key " << i;
    if (i == 0 || i + 1 == p.keyframes.size() || i == 17) continue;
    const auto l = traj->sample(k.t_s - 1e-10), r = traj->sample(k.t_s + 1e-10);
    EXPECT_LT((l.omega - r.omega).norm(), 1e-6) << "key " << i;
    EXPECT_LT((l.alpha - r.alpha).norm(), 1e-5 * (1.0 + l.alpha.norm())) << "key " << i;  // C2
  }
  const double h = 1e-6;
  for (int m = 0; m < 400; ++m) {
    const double t = test::uniform(rng, traj->start_time() + 2 * h, traj->end_time() - 2 * h);
    const auto s = traj->sample(t), sp = traj->sample(t + h), sm = traj->sample(t - h);
    const Quat d = sp.q * sm.q.conjugate();
    const Vec3 omega_fd = 2.0 * quat_log(d.w() < 0 ? Quat(-d.coeffs()) : d) / (2 * h);
    EXPECT_LT((s.omega - omega_fd).norm(), 1e-5 * (1.0 + s.omega.norm())) << "t=" << t;
    const auto fast = traj->sample_velocity(t);
    EXPECT_LT((s.q.coeffs() - fast.q.coeffs()).norm(), 1e-14) << "t=" << t;
    EXPECT_LT((s.omega - fast.omega).norm(), 1e-12 * (1.0 + s.omega.norm())) << "t=" << t;
  }
}

}  // namespace
}  // namespace qservo::detail
