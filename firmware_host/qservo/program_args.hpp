#pragma once
// Shared by every command that plays a program: load it, apply a --method override, build
// the trajectory, and report bad input on stderr the same way everywhere.
#include <memory>
#include <string>

#include "qservo/interpolation/trajectory.hpp"

namespace qservo::app {

struct LoadedProgram {
  Program program;
  std::unique_ptr<const Trajectory> trajectory;
};

/// Loads PROGRAM and builds its trajectory with `method_name` if given. On failure prints
/// `qservo <command>: <message>` to stderr and returns the error, whose kind gives the exit
/// code (exit_code_for: 2 for bad input, 1 when a solver did not converge).
[[nodiscard]] Expected<LoadedProgram> load_program(const std::string& command, const std::string& path,
                                                   const std::string& method_name);

}  // namespace qservo::app
