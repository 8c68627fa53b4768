#pragma once
// The program file (YAML, docs/reference/program-file.md). Each keyframe has a time `t` [s], an optional
// `hold` [s], and exactly one orientation in one of these notations:
//   quat: [w, x, y, z]                          scalar first, normalised on load
//   euler_deg: {seq: ZYX, angles: [a, b, c]}    scipy spelling: ZYX intrinsic, zyx extrinsic
//   euler_rad: {seq: zxz, angles: [a, b, c]}
//   axis_angle_deg: {axis: [x, y, z], angle: a}
//   rotvec: [x, y, z]                           full angle [rad] along the axis
//   matrix: [[r00, r01, r02], [...], [...]]     active rotation matrix, rows
//   look_at: [x, y, z]                          boresight direction, zero roll
// Top level: name, method (squad | squad-shoemake | slerp | nlerp | euler | spring | c2),
// retime (bool), keyframes. Anything else is an error.
#include <string>

#include "qservo/base/expected.hpp"
#include "qservo/interpolation/program.hpp"

namespace qservo::host {

/// Reads and validates a program. Errors are `file:line:column: field: what is wrong`.
[[nodiscard]] Expected<Program> load_program_file(const std::string& path);
/// The same, from text in memory (`name` stands for the file in messages).
[[nodiscard]] Expected<Program> parse_program_text(const std::string& text, const std::string& name);

}  // namespace qservo::host
