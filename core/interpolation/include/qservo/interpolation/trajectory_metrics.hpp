#pragma once
// Smoothness figures of a trajectory, as `qservo compare` reports them and docs/reference/interpolation.md's
// reference figures are stated.
//
//  - energy: ∫|α|² dt over the open interior of every key interval (Simpson's rule), so a
//    method whose ω jumps at keys (slerp) is charged only for its segments' interiors; the
//    jumps are reported separately.
//  - omega_jump / alpha_jump: the largest |ω(t_k⁺) - ω(t_k⁻)| (and α) over interior keys t_k,
//    one-sided limits taken 1e-9 s away.
//  - peaks: max |ω| and |α| on the sampling grid.
#include "qservo/interpolation/trajectory.hpp"

namespace qservo {

struct TrajectoryMetrics {
  double energy = 0.0;      ///< ∫|α|² dt [rad²/s³]
  double peak_omega = 0.0;  ///< [rad/s]
  double peak_alpha = 0.0;  ///< [rad/s²]
  double omega_jump = 0.0;  ///< [rad/s]
  double alpha_jump = 0.0;  ///< [rad/s²]
};

/// Samples every key interval with at least `samples_per_interval` points (an even count).
[[nodiscard]] TrajectoryMetrics measure_trajectory(const Trajectory& trajectory, int samples_per_interval = 2000);

}  // namespace qservo
