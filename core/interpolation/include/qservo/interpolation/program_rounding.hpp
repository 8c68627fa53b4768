#pragma once
// Rounding a program's times for people to read (the saved program file, the refit).
//
// Conventions:
//  - Key times and holds are rounded to whole hundredths of a second when that keeps the program
//    valid (validate(): strictly increasing, every interval >= kMinInterval) and no hold rounds
//    away; else to whole milliseconds under the same condition; else they stay as they are.
//  - A rounded time is the double nearest to k / 10^decimals, which is what the decimal text
//    "k / 10^decimals" written with `decimals` places parses back to: the text round-trips exactly.
//  - round_key_times is idempotent: rounding its result again changes nothing.
#include "qservo/interpolation/program.hpp"

namespace qservo {

struct RoundedProgram {
  Program program;    ///< validated (unit, hemisphere-aligned quaternions)
  int decimals = -1;  ///< places the times and holds were rounded to: 2, 3, or -1 (full precision)
};

/// Rounds a valid program's key times and holds (see the conventions above), to no fewer than
/// `coarsest_decimals` places (2: hundredths first; 3: milliseconds at most; 4 or more: no
/// rounding). The error is validate()'s when the program given is not valid.
[[nodiscard]] Expected<RoundedProgram> round_key_times(const Program& program, int coarsest_decimals = 2);

}  // namespace qservo
