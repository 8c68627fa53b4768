#include "preview_command.hpp"

#include <iostream>
#include <sstream>

#include "output_file.hpp"
#include "qservo/cli/exit_codes.hpp"
#include "qservo/reports/joint_preview.hpp"

namespace qservo::app {

void PreviewCommand::add_to(CLI::App& app) {
  command = app.add_subcommand("preview", "Draw a planned program (joints, limits, violations, boresight) as SVG");
  request.add_options(command);
  command->add_option("--out", out, "SVG file to write")->required();
}

int PreviewCommand::run() const {
  const auto planned = plan_program("preview", request);
  if (!planned) return exit_code_for(planned.error().kind);
  host::PreviewInput in;
  in.title = "qservo preview: " + planned->program.name + (planned->retimed ? " (retimed)" : "");
  in.device = &planned->device.model;
  in.chain = &planned->chain;
  in.plan = &planned->plan;
  in.violations = &planned->violations;
  for (const Keyframe& k : planned->program.keyframes) in.key_times_s.push_back(k.t_s);
  in.pointing_tolerance_rad = planned->options.pointing_tolerance_rad;
  std::ostringstream svg;
  host::write_joint_preview_svg(svg, in);
  if (const auto failure = write_output_file(
          "--out", out, svg.str(), {{"the program file", request.program}, {"the device file", request.device}})) {
    std::cerr << "qservo preview: " << failure->message << "\n";
    return failure->exit_code;
  }
  for (const auto& line : retime_summary(*planned)) std::cout << line << "\n";
  std::cout << "wrote " << out << " (" << planned->violations.size() << " violation"
            << (planned->violations.size() == 1 ? "" : "s") << ")\n";
  if (!stdout_written("preview")) return kExitRefused;
  return planned->violations.empty() ? kExitOk : kExitRefused;
}

}  // namespace qservo::app
