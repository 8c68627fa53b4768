#include "qservo/runtime/play_plan.hpp"

#include <algorithm>
#include <atomic>

#include "qservo/planning/joint_planner.hpp"
#include "qservo/planning/retime.hpp"
#include "qservo/reports/joint_report.hpp"

namespace qservo::runtime {

std::int32_t PlayPlan::keyframe_at(double t_s) const noexcept {
  if (key_times_s.empty()) return -1;
  const auto it = std::upper_bound(key_times_s.begin(), key_times_s.end(), t_s);
  const auto i = it - key_times_s.begin();
  return static_cast<std::int32_t>(i == 0 ? 0 : i - 1);
}

namespace {
std::atomic<std::uint32_t> g_next_plan_id{1};
}  // namespace

PlanResult prepare_plan(const Program& program, const KinematicChain& chain, const DeviceModel& model, double rate_hz,
                        bool force_retime, const std::string& source) {
  PlanResult result;
  auto plan = std::make_shared<PlayPlan>();
  plan->name = program.name;
  plan->source = source;
  PlannerOptions options;
  options.rate_hz = rate_hz;
  std::vector<Violation> violations;
  if (program.retime || force_retime) {
    auto r = retime(program, program.method, chain, options);
    if (!r) {
      result.refusal.message = r.error().what();
      return result;
    }
    plan->trajectory = r->trajectory;
    plan->key_times_s = r->key_times_s;
    plan->retimed = true;
    plan->original_duration_s = r->original_duration_s;
    violations = r->remaining;
  } else {
    auto built = build_trajectory(program, program.method);
    if (!built) {
      result.refusal.message = built.error().what();
      return result;
    }
    plan->trajectory = std::shared_ptr<const Trajectory>(std::move(*built));
    for (const Keyframe& k : program.keyframes) plan->key_times_s.push_back(k.t_s);
    const JointPlan joints = plan_joints(*plan->trajectory, chain, options);
    violations = check_plan(joints, chain, options);
  }
  plan->duration_s = plan->trajectory->end_time();
  if (!plan->retimed) plan->original_duration_s = plan->duration_s;
  if (!violations.empty()) {
    result.refusal.message = "program " + program.name + " is infeasible for " + model.name + ": " +
                             std::to_string(violations.size()) + " violation" + (violations.size() == 1 ? "" : "s") +
                             (plan->retimed ? " remain after retiming" : " (retime: true may fix speed limits)");
    for (const Violation& v : violations) result.refusal.violations.push_back(host::format_violation(v, model));
    return result;
  }
  plan->id = g_next_plan_id.fetch_add(1);
  result.plan = std::move(plan);
  return result;
}

}  // namespace qservo::runtime
