#include "qservo/interpolation/program_rounding.hpp"

#include <cmath>

namespace qservo {
namespace {

double round_to(double value, double scale) { return std::round(value * scale) / scale; }

// The program with times and holds rounded to `decimals` places, when it stays valid.
Expected<Program> rounded(const Program& p, int decimals) {
  const double scale = decimals == 2 ? 100.0 : 1000.0;
  Program r = p;
  for (Keyframe& k : r.keyframes) {
    k.t_s = round_to(k.t_s, scale);
    if (k.hold_s > 0.0) {
      k.hold_s = round_to(k.hold_s, scale);
      if (!(k.hold_s > 0.0)) return fail("a hold would round away");
    }
  }
  return validate(std::move(r));
}

// One pass: the coarsest rounding, from `coarsest` places on, that keeps the program valid.
RoundedProgram round_once(const Program& valid, int coarsest) {
  for (int decimals : {2, 3}) {
    if (decimals < coarsest) continue;
    auto r = rounded(valid, decimals);
    if (r) return {std::move(*r), decimals};
  }
  return {valid, -1};
}

}  // namespace

Expected<RoundedProgram> round_key_times(const Program& program, int coarsest_decimals) {
  auto valid = validate(program);
  if (!valid) return valid.error();
  // Rounding already rounded times can make the coarser grid fit where it did not before (a
  // time that rounds to x.xx5 at 1 ms then rounds on at 10 ms): a second pass reaches the fixed
  // point, so rounding the result again changes nothing.
  RoundedProgram first = round_once(*valid, coarsest_decimals);
  RoundedProgram second = round_once(first.program, coarsest_decimals);
  if (second.decimals == -1) second.decimals = first.decimals;
  return second;
}

}  // namespace qservo
