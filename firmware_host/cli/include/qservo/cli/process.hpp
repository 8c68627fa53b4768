#pragma once
// What every qservo executable does the same way at start: reading its command line and
// setting up its log.
#include <spdlog/common.h>

#include <CLI/App.hpp>
#include <optional>
#include <string>

namespace qservo::app {

/// Parses the command line, with `--version` added. The exit code when the process is done:
/// kExitOk after --help or --version, kExitBadInput (CLI11's message on stderr) for every
/// mistake on the command line, whatever CLI11's own code for it; nullopt when the program
/// goes on.
[[nodiscard]] std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv);

/// Makes a logger called `name` on stderr (coloured on a terminal) the default one, logging
/// from `level` up; `pattern`, when given, replaces spdlog's line format.
void log_to_stderr(const std::string& name, spdlog::level::level_enum level = spdlog::level::info,
                   const std::string& pattern = {});

}  // namespace qservo::app
