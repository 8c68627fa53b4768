#pragma once
// Refitting a live recording (docs/reference/interpolation.md, "Refitting a recorded move"): a dense sequence of
// measured orientations is reduced to the fewest keyframes whose interpolation, by the chosen method, stays within a
// pointing tolerance of every recorded sample.
//
// Conventions:
//  - Samples are q_world_body at t_s [s] (any origin, strictly increasing). The program's times
//    start at 0 at the first sample.
//  - Pointing error is the full rotation angle between the recorded orientation and the
//    interpolant at the sample's time, angle_between(q(t_k), trajectory(t_k)) in [0, π] — the
//    measure KinematicChain::pointing_error uses on three axes. (On a two-axis device the chain
//    reports the boresight angle, which is never larger: a refit within the tolerance in full
//    angle is within it in boresight too.)
//  - Greedy insertion: start with both ends (and the rests), build the method's trajectory, add
//    the sample with the largest error as a key, repeat until every error is within the
//    tolerance. Rests (the recorded speed below rest_speed_rad_s for at least min_rest_s, with
//    every sample of it within the tolerance of their mean) become one key with a hold.
//  - The program's key times are rounded with round_key_times (program_rounding.hpp) at every
//    step, so the error reported is that of the program as it will be saved.
//  - Pure: no I/O, no clock. Cost: one trajectory build and a re-evaluation of the samples near
//    the new key per step for the local methods (squad, slerp, nlerp, euler); of all samples
//    for c2 and spring, whose keys act on the whole curve.
#include <cstddef>
#include <vector>

#include "qservo/base/expected.hpp"
#include "qservo/base/units.hpp"
#include "qservo/interpolation/program.hpp"
#include "qservo/rotation/quaternion.hpp"

namespace qservo {

struct PoseSample {
  double t_s = 0.0;  ///< [s], any origin, strictly increasing along a recording
  Quat q;            ///< measured q_world_body (normalised on input)
};

struct RefitOptions {
  Method method = Method::kSquad;
  double tolerance_rad = 0.05 * kRadPerDeg;  ///< largest pointing error allowed at any sample
  /// A rest: the recorded speed (measured over a window of min_rest_s / 2, so sensor noise does
  /// not count as motion) stays below this ...
  double rest_speed_rad_s = 0.5 * kRadPerDeg;
  double min_rest_s = 0.2;  ///< ... for at least this long [s]
  std::size_t max_keys = 2000;
};

struct RefitResult {
  Program program;             ///< method = options.method, times from 0 (the first sample), validated, holds for rests
  double max_error_rad = 0.0;  ///< the achieved largest pointing error over all samples
  std::size_t samples = 0;     ///< samples in the recording
  int time_decimals = -1;      ///< places the key times are rounded to (round_key_times)
};

/// Reduces a recording to a program. Errors: kInvalid for bad input (fewer than two samples,
/// times not finite or not strictly increasing, a zero or non-finite orientation, a recording
/// shorter than kMinInterval, bad options), with the field ("samples[3].t"); kFailed when the
/// tolerance cannot be met within max_keys or at samples that may become keys (the message
/// gives the largest error and where it is).
[[nodiscard]] Expected<RefitResult> refit_recording(const std::vector<PoseSample>& samples,
                                                    const RefitOptions& options);

}  // namespace qservo
