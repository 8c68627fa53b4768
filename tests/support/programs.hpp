#pragma once
// Random programs for property tests, and the reference programs of docs/reference/interpolation.md.
#include <random>

#include "qservo/interpolation/program.hpp"
#include "qservo/rotation/conversions.hpp"
#include "support/seeded.hpp"

namespace qservo::test {

/// A program of `keys` keyframes: each key rotates the previous by up to `max_step_rad` about a
/// random axis; intervals between 0.2 and 2 s (so spacing ratios up to 10); with probability
/// `hold_chance` a key holds for 0.3 s.
inline Program random_program(std::mt19937_64& rng, Method method, int keys, double max_step_rad = 2.0,
                              double hold_chance = 0.0) {
  Program p;
  p.method = method;
  double t = 0.0;
  Quat q = random_quat(rng);
  for (int i = 0; i < keys; ++i) {
    Keyframe k{t, q, 0.0};
    if (i > 0 && i + 1 < keys && uniform(rng, 0, 1) < hold_chance) k.hold_s = 0.3;
    p.keyframes.push_back(k);
    t += k.hold_s + uniform(rng, 0.2, 2.0);
    q = q * quat_exp(0.5 * uniform(rng, 0.0, max_step_rad) * random_unit_vec(rng));
  }
  return p;
}

/// docs/reference/interpolation.md's six reference keys, R = Rz(yaw) Ry(pitch) Rx(roll), at the given times.
inline Program dam6(const std::vector<double>& times, Method method) {
  const double rpy[6][3] = {{0, 0, 0}, {.8, .1, .2}, {1.2, .9, .1}, {.1, 1.3, 1.0}, {-.7, .3, 1.6}, {-.2, -.5, 2.0}};
  Program p;
  p.method = method;
  const auto zyx = *parse_euler_sequence("ZYX");
  for (int i = 0; i < 6; ++i)
    p.keyframes.push_back(
        {times[static_cast<std::size_t>(i)], *quat_from_euler(zyx, Vec3(rpy[i][2], rpy[i][1], rpy[i][0])), 0.0});
  return p;
}
inline const std::vector<double> kDamUniform{0, 1, 2, 3, 4, 5};
inline const std::vector<double> kDamMild{0, .8, 1.8, 3, 4.2, 5};
inline const std::vector<double> kDamStrong{0, .3, 2, 2.4, 4.5, 5};

}  // namespace qservo::test
