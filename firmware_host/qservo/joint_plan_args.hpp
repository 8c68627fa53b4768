#pragma once
// Shared by every command that plans a program for a device (`joints`, `check`, `preview`):
// the PROGRAM --device [--rate] [--method] [--retime] options, loading both files, retiming
// when asked (by --retime or the program's `retime: true`), planning and checking.
#include <CLI/App.hpp>
#include <optional>
#include <string>
#include <vector>

#include "qservo/config/device_file.hpp"
#include "qservo/joints/kinematics.hpp"
#include "qservo/planning/joint_planner.hpp"
#include "qservo/planning/retime.hpp"

namespace qservo::app {

struct PlanRequest {
  std::string program;
  std::string device;
  std::string method;             ///< empty: the program's own
  std::optional<double> rate_hz;  ///< none: the device's rate_hz
  bool retime = false;

  /// Adds PROGRAM, --device, --rate, --method and --retime to a subcommand.
  void add_options(CLI::App* command);
};

struct PlannedProgram {
  host::DeviceConfig device;
  KinematicChain chain;
  Program program;  ///< as loaded; when retimed, its key times moved to where they now fall
  Method method = Method::kSquad;
  PlannerOptions options;
  JointPlan plan;
  std::vector<Violation> violations;
  std::optional<RetimeResult> retimed;  ///< set when retiming was asked for (its plan moved out)
};

/// Loads, plans and checks. On failure prints `qservo <command>: <message>` to stderr and
/// returns the error (the caller exits exit_code_for(kind): 2 for bad input, 1 when a solver
/// did not converge).
[[nodiscard]] Expected<PlannedProgram> plan_program(const std::string& command, const PlanRequest& request);

/// The retiming summary lines printed by the commands that retime.
[[nodiscard]] std::vector<std::string> retime_summary(const PlannedProgram& planned);

}  // namespace qservo::app
