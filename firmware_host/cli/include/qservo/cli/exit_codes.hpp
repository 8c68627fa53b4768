#pragma once
// Process exit codes shared by every qservo executable (docs/reference/cli.md).
#include "qservo/base/expected.hpp"

namespace qservo::app {
enum ExitCode : int {
  kExitOk = 0,        ///< success
  kExitRefused = 1,   ///< the work was refused or failed (limit violation, device fault, timeout)
  kExitBadInput = 2,  ///< bad input: unreadable file, malformed value, unknown field
};

/// The exit code of a command that stops on an error: only bad input (ErrorKind::kInvalid)
/// is 2; work that was tried and failed (a solver that did not converge), a device that did
/// not answer or is not the one configured is 1.
[[nodiscard]] constexpr int exit_code_for(ErrorKind kind) noexcept {
  return kind == ErrorKind::kInvalid ? kExitBadInput : kExitRefused;
}
}  // namespace qservo::app
