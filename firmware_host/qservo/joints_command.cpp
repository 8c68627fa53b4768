#include "joints_command.hpp"

#include <iostream>

#include "output_file.hpp"
#include "qservo/cli/exit_codes.hpp"
#include "qservo/reports/joint_report.hpp"

namespace qservo::app {

void JointsCommand::add_to(CLI::App& app) {
  command = app.add_subcommand("joints", "Plan a program for a device: CSV t,<axis>_deg...,<axis>_dps...");
  request.add_options(command);
  command->add_flag("--extra", extra, "append dropped_roll_deg and pointing_error_deg columns");
}

int JointsCommand::run() const {
  const auto planned = plan_program("joints", request);
  if (!planned) return exit_code_for(planned.error().kind);
  std::ios::sync_with_stdio(false);
  host::write_joints_csv(std::cout, planned->plan, planned->device.model, extra);
  if (!stdout_written("joints")) return kExitRefused;
  for (const auto& line : retime_summary(*planned)) std::cerr << "qservo joints: " << line << "\n";
  if (planned->violations.empty()) return kExitOk;
  std::cerr << "qservo joints: the stream breaks " << planned->violations.size()
            << " limit(s) of the device (run `qservo check` for the list, or add --retime)\n";
  return kExitRefused;
}

}  // namespace qservo::app
