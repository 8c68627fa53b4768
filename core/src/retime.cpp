#include "qservo/core/retime.hpp"

#include <algorithm>
#include <cmath>

#include "qservo/core/time_warp.hpp"

namespace qservo {
namespace {

double stretch_for(const Violation& v, double margin) {
  const double ratio = std::abs(v.value) / std::abs(v.limit);
  switch (v.quantity) {
    case Quantity::kVelocity: return ratio * (1.0 + margin);
    case Quantity::kAcceleration: return std::sqrt(ratio) * (1.0 + margin);
    case Quantity::kPointing: return std::clamp(ratio, 1.2, 4.0);
    case Quantity::kTravel: return 1.0;
  }
  return 1.0;
}

// Knot intervals in which the program rests (holds): slowing them changes nothing, so what
// happens there counts against the motion before.
std::vector<bool> rest_intervals(const Program& program, std::span<const double> knots) {
  std::vector<bool> rest(knots.size() - 1, false);
  for (const Keyframe& k : program.keyframes) {
    if (!(k.hold_s > 0.0)) continue;
    for (std::size_t j = 0; j + 1 < knots.size(); ++j)
      if (std::abs(knots[j] - k.t_s) < 1e-12 && std::abs(knots[j + 1] - (k.t_s + k.hold_s)) < 1e-9) rest[j] = true;
  }
  return rest;
}

// The knot interval a base time counts against.
std::size_t interval_of(std::span<const double> knots, const std::vector<bool>& rest, double u) {
  const std::size_t m = knots.size() - 1;
  std::size_t j = 0;
  while (j + 1 < m && u > knots[j + 1]) ++j;
  while (j > 0 && rest[j]) --j;
  return j;
}

}  // namespace

double program_duration(const Program& program) noexcept {
  if (program.keyframes.empty()) return 0.0;
  return program.keyframes.back().t_s + program.keyframes.back().hold_s;
}

Expected<RetimeResult> retime(const Program& program, Method method, const KinematicChain& chain,
                              const PlannerOptions& planner, const RetimeOptions& options) {
  auto built = build_trajectory(program, method);
  if (!built) return built.error();
  const std::shared_ptr<const Trajectory> base(std::move(*built));
  const std::span<const double> knots = base->knot_times();
  const std::vector<bool> rest = rest_intervals(program, knots);

  RetimeResult r;
  r.original_duration_s = base->end_time();
  r.stretch.assign(knots.size() - 1, 1.0);
  std::shared_ptr<const TimeWarpedTrajectory> warped;
  for (int round = 0;; ++round) {
    auto w = TimeWarpedTrajectory::build(base, r.stretch);
    if (!w) return w.error();
    warped = *w;
    r.plan = plan_joints(*warped, chain, planner);
    r.remaining = check_plan(r.plan, chain, planner);
    r.rounds = round + 1;
    const bool travel = std::any_of(r.remaining.begin(), r.remaining.end(),
                                    [](const Violation& v) { return v.quantity == Quantity::kTravel; });
    if (r.remaining.empty() || travel || round >= options.max_rounds) break;

    std::vector<double> factor(r.stretch.size(), 1.0);
    for (const Violation& v : r.remaining) {
      const double f = stretch_for(v, options.margin);
      const std::size_t first = interval_of(knots, rest, warped->base_time(v.start_s));
      const std::size_t last = interval_of(knots, rest, warped->base_time(v.end_s));
      for (std::size_t j = first; j <= last; ++j) factor[j] = std::max(factor[j], f);
    }
    bool too_slow = false;
    for (std::size_t j = 0; j < factor.size(); ++j) {
      r.stretch[j] *= factor[j];
      too_slow = too_slow || r.stretch[j] > options.max_stretch;
    }
    if (too_slow) {
      // Report the last feasible-looking attempt rather than one past the cap.
      for (std::size_t j = 0; j < factor.size(); ++j) r.stretch[j] /= factor[j];
      break;
    }
  }
  r.trajectory = warped;
  r.duration_s = warped->end_time();
  for (const Keyframe& k : program.keyframes) r.key_times_s.push_back(warped->warped_time(k.t_s));
  return r;
}

}  // namespace qservo
