#include "joint_plan_args.hpp"

#include <cstdio>
#include <iostream>

#include "program_args.hpp"
#include "qservo/cli/number_option.hpp"

namespace qservo::app {

void PlanRequest::add_options(CLI::App* command) {
  command->add_option("PROGRAM", program, "program file (YAML)")->required();
  command->add_option("--device", device, "device file (YAML)")->required();
  command->add_option("--rate", rate_hz, "control rate [Hz] (default: the device's rate_hz)")
      ->check(decimal_number())
      ->check(CLI::Range(1.0, 10000.0));
  command->add_option("--method", method,
                      "override the program's method: squad, squad-shoemake, slerp, nlerp, euler, spring, c2");
  command->add_flag("--retime", retime, "stretch time per segment until every limit holds (as `retime: true`)");
}

Expected<PlannedProgram> plan_program(const std::string& command, const PlanRequest& request) {
  auto loaded = load_program(command, request.program, request.method);
  if (!loaded) return loaded.error();
  auto device = host::load_device_file(request.device);
  if (!device) {
    std::cerr << "qservo " << command << ": " << device.error().what() << "\n";
    return device.error();
  }
  auto chain = KinematicChain::build(device->model);
  if (!chain) {  // validated by the loader already; kept for a clear message if that changes
    std::cerr << "qservo " << command << ": " << request.device << ": " << chain.error().what() << "\n";
    return chain.error();
  }
  PlannedProgram p{std::move(*device), *chain, loaded->program, loaded->trajectory->method(), {}, {}, {}, {}};
  p.options.rate_hz = request.rate_hz.value_or(p.device.model.rate_hz);
  // The offline plan holds every sample in memory (each retime round again): bound it before
  // planning, by the grid the planner will use.
  const long long samples = last_grid_index(loaded->trajectory->end_time(), p.options.rate_hz) + 1;
  if (samples > kMaxPlanSamples) {
    std::cerr << "qservo " << command << ": " << request.program << ": the plan would hold " << samples
              << " samples (duration " << loaded->trajectory->end_time() << " s at " << p.options.rate_hz
              << " Hz), more than the " << kMaxPlanSamples
              << " an offline plan holds in memory; plan the program in parts or at a lower --rate\n";
    return fail("the plan would not fit in memory");
  }
  if (request.retime || loaded->program.retime) {
    auto r = retime(loaded->program, p.method, p.chain, p.options);
    if (!r) {
      std::cerr << "qservo " << command << ": " << request.program << ": " << r.error().what() << "\n";
      return r.error();
    }
    for (std::size_t i = 0; i < p.program.keyframes.size(); ++i) p.program.keyframes[i].t_s = r->key_times_s[i];
    p.plan = std::move(r->plan);
    p.violations = r->remaining;
    p.retimed = std::move(*r);
  } else {
    p.plan = plan_joints(*loaded->trajectory, p.chain, p.options);
    p.violations = check_plan(p.plan, p.chain, p.options);
  }
  return p;
}

std::vector<std::string> retime_summary(const PlannedProgram& planned) {
  std::vector<std::string> lines;
  if (!planned.retimed) return lines;
  const RetimeResult& r = *planned.retimed;
  char line[200];
  std::snprintf(line, sizeof line, "retimed: duration %.3f s (was %.3f s) after %d round%s", r.duration_s,
                r.original_duration_s, r.rounds, r.rounds == 1 ? "" : "s");
  lines.emplace_back(line);
  const auto knots = r.trajectory->knot_times();
  for (std::size_t i = 0; i < r.stretch.size(); ++i) {
    if (r.stretch[i] <= 1.0) continue;
    std::snprintf(line, sizeof line, "retimed: interval %zu (now %.3f-%.3f s) slowed x%.3f", i, knots[i], knots[i + 1],
                  r.stretch[i]);
    lines.emplace_back(line);
  }
  std::string keys = "retimed: keyframes now at";
  for (double t : r.key_times_s) {
    std::snprintf(line, sizeof line, " %.3f", t);
    keys += line;
  }
  lines.push_back(keys + " s");
  if (!r.feasible()) lines.emplace_back("retimed: some limits still do not hold (see the violations)");
  return lines;
}

}  // namespace qservo::app
