#include "check_command.hpp"

#include <cstdio>
#include <iostream>
#include <numbers>

#include "output_file.hpp"
#include "qservo/base/units.hpp"
#include "qservo/cli/exit_codes.hpp"
#include "qservo/reports/joint_report.hpp"

namespace qservo::app {

void CheckCommand::add_to(CLI::App& app) {
  command = app.add_subcommand("check", "Check a program against a device's limits (exit 0 feasible, 1 not)");
  request.add_options(command);
}

int CheckCommand::run() const {
  const auto planned = plan_program("check", request);
  if (!planned) return exit_code_for(planned.error().kind);
  for (const auto& line : retime_summary(*planned)) std::cout << line << "\n";
  for (const Violation& v : planned->violations) std::cout << host::format_violation(v, planned->device.model) << "\n";
  double worst_pointing = 0.0;
  for (const JointSample& s : planned->plan.samples) worst_pointing = std::max(worst_pointing, s.pointing_error_rad);
  char line[240];
  std::snprintf(
      line, sizeof line, "%s: %zu violation%s; %s for %s at %g Hz, duration %.3f s, worst pointing error %.3f deg",
      planned->violations.empty() ? "feasible" : "infeasible", planned->violations.size(),
      planned->violations.size() == 1 ? "" : "s", planned->program.name.c_str(), planned->device.model.name.c_str(),
      planned->options.rate_hz, planned->plan.end_s, worst_pointing * kDegPerRad);
  std::cout << line << "\n";
  if (!stdout_written("check")) return kExitRefused;
  return planned->violations.empty() ? kExitOk : kExitRefused;
}

}  // namespace qservo::app
