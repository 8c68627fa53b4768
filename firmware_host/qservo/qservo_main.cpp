// qservo: the command line. Subcommands are registered here; each lives in its own file.
#include <CLI/CLI.hpp>
#include <tuple>

#include "check_command.hpp"
#include "compare_command.hpp"
#include "convert_command.hpp"
#include "ctl_command.hpp"
#include "inputs_command.hpp"
#include "joints_command.hpp"
#include "plot_command.hpp"
#include "preview_command.hpp"
#include "probe_command.hpp"
#include "qservo/cli/exit_codes.hpp"
#include "qservo/cli/process.hpp"
#include "run_command.hpp"
#include "sample_command.hpp"
#include "teach_command.hpp"

namespace {

/// Registers every command (in this order in --help), parses, and runs the one given: each
/// command has `add_to(app)`, the `command` it added, and `run()` giving the exit code.
template <typename... Commands>
int run_one_of(CLI::App& app, int argc, char** argv) {
  std::tuple<Commands...> commands;
  std::apply([&](auto&... c) { (c.add_to(app), ...); }, commands);
  if (const auto done = qservo::app::parse_command_line(app, argc, argv)) return *done;
  int code = qservo::app::kExitBadInput;
  std::apply([&](auto&... c) { (void)((c.command->parsed() && ((code = c.run()), true)) || ...); }, commands);
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"qservo: orientation servo controller command line"};
  app.require_subcommand(1);
  namespace q = qservo::app;
  return run_one_of<q::ConvertCommand, q::SampleCommand, q::CompareCommand, q::JointsCommand, q::CheckCommand,
                    q::PreviewCommand, q::ProbeCommand, q::RunCommand, q::TeachCommand, q::CtlCommand, q::PlotCommand,
                    q::InputsCommand>(app, argc, argv);
}
