#include "qservo/cli/process.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <string>

#include "qservo/cli/exit_codes.hpp"
#include "qservo/cli/version.hpp"

namespace qservo::app {

std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv) {
  // `NAME --version` prints "NAME VERSION" on stdout and exits 0, before any subcommand or
  // required option is asked for.
  const std::string name = argc > 0 ? std::filesystem::path(argv[0]).filename().string() : std::string("qservo");
  app.set_version_flag("--version", name + " " + std::string(kVersion), "Print the version and exit");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitBadInput;
  }
  return std::nullopt;
}

void log_to_stderr(const std::string& name, spdlog::level::level_enum level, const std::string& pattern) {
  auto logger = spdlog::stderr_color_mt(name);
  if (!pattern.empty()) logger->set_pattern(pattern);
  spdlog::set_default_logger(logger);
  spdlog::set_level(level);
}

}  // namespace qservo::app
