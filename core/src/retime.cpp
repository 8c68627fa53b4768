#include "qservo/core/retime.hpp"

#include <algorithm>
#include <cmath>

#include "qservo/core/trajectory.hpp"

namespace qservo {
namespace {

// The motion segment a time counts against: segment i runs from key i's hold end to key
// i+1; a hold, and the time after the end, count against the motion before them.
std::size_t segment_of(const Program& p, double t) {
  const auto& k = p.keyframes;
  for (std::size_t i = 0; i + 1 < k.size(); ++i) {
    if (t <= k[i].t_s + k[i].hold_s) return i == 0 ? 0 : i - 1;
    if (t <= k[i + 1].t_s) return i;
  }
  return k.size() - 2;
}

double stretch_for(const Violation& v, double margin) {
  const double ratio = std::abs(v.value) / std::abs(v.limit);
  switch (v.quantity) {
    case Quantity::kVelocity: return ratio * (1.0 + margin);
    case Quantity::kAcceleration: return std::sqrt(ratio) * (1.0 + margin);
    case Quantity::kPointing: return std::clamp(ratio, 1.2, 3.0);
    case Quantity::kTravel: return 1.0;
  }
  return 1.0;
}

}  // namespace

double program_duration(const Program& program) noexcept {
  if (program.keyframes.empty()) return 0.0;
  return program.keyframes.back().t_s + program.keyframes.back().hold_s;
}

Expected<RetimeResult> retime(const Program& program, Method method, const KinematicChain& chain,
                              const PlannerOptions& planner, const RetimeOptions& options) {
  RetimeResult r;
  r.program = program;
  r.program.retime = false;
  r.original_duration_s = program_duration(program);
  const std::size_t segments = program.keyframes.size() > 1 ? program.keyframes.size() - 1 : 0;
  r.stretch.assign(segments, 1.0);
  for (int round = 0;; ++round) {
    auto trajectory = build_trajectory(r.program, method);
    if (!trajectory) return trajectory.error();
    r.plan = plan_joints(**trajectory, chain, planner);
    r.remaining = check_plan(r.plan, chain, planner);
    r.rounds = round + 1;
    const bool travel = std::any_of(r.remaining.begin(), r.remaining.end(),
                                    [](const Violation& v) { return v.quantity == Quantity::kTravel; });
    if (r.remaining.empty() || travel || segments == 0 || round >= options.max_rounds) break;

    std::vector<double> factor(segments, 1.0);
    for (const Violation& v : r.remaining) {
      const double f = stretch_for(v, options.margin);
      for (std::size_t s = segment_of(r.program, v.start_s); s <= segment_of(r.program, v.end_s); ++s)
        factor[s] = std::max(factor[s], f);
    }
    // Rebuild the key times from the stretched segment lengths; holds stay as they are.
    auto& keys = r.program.keyframes;
    std::vector<double> old_t(keys.size());
    for (std::size_t i = 0; i < keys.size(); ++i) old_t[i] = keys[i].t_s;
    for (std::size_t i = 0; i + 1 < keys.size(); ++i) {
      const double motion = old_t[i + 1] - old_t[i] - keys[i].hold_s;
      keys[i + 1].t_s = keys[i].t_s + keys[i].hold_s + factor[i] * motion;
      r.stretch[i] *= factor[i];
    }
  }
  r.duration_s = program_duration(r.program);
  return r;
}

}  // namespace qservo
