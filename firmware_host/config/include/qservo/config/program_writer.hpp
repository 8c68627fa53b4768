#pragma once
// Writing a program file for people to read (docs/reference/program-file.md): what
// `qservo teach` and the daemon's `save` produce, and what load_program_file reads back.
//
// The text: header comments (program name, device, date, how it was made, the pointing tolerance
// achieved), then `name:`, `method:`, `retime: true` when set, and `keyframes:`, one flow mapping
// per line, `- {t: 1.25, quat: [w, x, y, z], hold: 0.5}`, each followed by a comment with the
// orientation's intrinsic ZYX Euler angles in degrees (`# yaw 30.00, pitch -10.00, roll 0.00 deg
// (ZYX)`; scipy's "ZYX": yaw about z, then pitch about the new y, then roll about the newest x).
// Times and holds are rounded by round_key_times
// (core/interpolation/include/qservo/interpolation/program_rounding.hpp): to 0.01 s when the program stays valid, else
// to 1 ms, else written in full; they load back exactly as rounded. Quaternion components have ten decimals: the
// reloaded orientation is within 1e-8° of the one written.
#include <optional>
#include <string>

#include "qservo/base/expected.hpp"
#include "qservo/interpolation/program.hpp"

namespace qservo::host {

struct ProgramHeader {
  std::string device;                   ///< the device file's name; omitted when empty
  std::string created;                  ///< e.g. "2026-12-17 05:12 UTC"; omitted when empty
  std::optional<double> tolerance_deg;  ///< the pointing tolerance a refit achieved [deg]
  std::string how;                      ///< e.g. "recorded with qservo teach"; omitted when empty
};

/// The program as YAML text. A program that does not validate is written as given, times in
/// full precision (load_program_file will then say what is wrong with it). Times are rounded to
/// no fewer than `coarsest_decimals` places (round_key_times): a refit that needed
/// milliseconds (RefitResult::time_decimals) passes 3, or 4 for its times as they are.
[[nodiscard]] std::string format_program(const Program& program, const ProgramHeader& header,
                                         int coarsest_decimals = 2);

/// Writes format_program's text to `path` atomically (a temporary file in the same directory,
/// flushed, then renamed over the path) and returns the path. Errors: kInvalid when the
/// program does not validate, kFailed when the file cannot be written ("cannot write PATH: the
/// system's reason").
[[nodiscard]] Expected<std::string> write_program_file(const std::string& path, const Program& program,
                                                       const ProgramHeader& header, int coarsest_decimals = 2);

}  // namespace qservo::host
