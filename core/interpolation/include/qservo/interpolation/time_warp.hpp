#pragma once
// A time-warped trajectory: the same orientation path as another trajectory, traversed
// slower by a factor per knot interval. Retiming uses it, because it keeps the path exactly:
// re-keying a program instead would change the curve (Squad's and the C2 spline's tangents
// depend on the key spacing), and could move it somewhere the device cannot go.
//
// Conventions (tested in tests/core/joint_planner_test.cpp):
//  - The base's knot interval j (or interval j between given break times), of length Δ_j,
//    lasts stretch_j · Δ_j here (stretch_j > 0).
//    New time t' and base time u are related by dt'/du = f(u), f(u) = stretch_j inside
//    interval j, blended across each interior knot by a smoothstep over a window of half
//    the shorter neighbouring interval, centred on the knot. The blend is symmetric about
//    the knot, so the duration is exactly Σ stretch_j Δ_j (a knot itself moves by at most
//    3/32 · |Δstretch| · window from where the stretched lengths alone would put it;
//    knot_times() gives where it is).
//  - f is C1, so ω stays continuous where the base's is: ω'(t') = ω(u) / f(u) and
//    α'(t') = α(u) / f² - ω(u) f'(u) / f³ (the chain rule, analytic).
//  - Before the base's start the time is not warped (the base is at rest there); after the
//    end the trajectory is at rest at its end.
//  - sample() is noexcept and allocation-free: O(log n) to find the piece, then a few Newton
//    steps (with a bisection guard) inside a blend, where t'(u) is a quartic.
#include <memory>
#include <vector>

#include "qservo/base/expected.hpp"
#include "qservo/interpolation/trajectory.hpp"

namespace qservo {

class TimeWarpedTrajectory final : public Trajectory {
 public:
  /// `stretch` has one positive, finite factor per knot interval of `base`.
  [[nodiscard]] static Expected<std::shared_ptr<const TimeWarpedTrajectory>> build(
      std::shared_ptr<const Trajectory> base, std::vector<double> stretch);
  /// Same with intervals of its own: `breaks` are base times, strictly increasing, from the
  /// base's start to its end; `stretch` has one factor per interval between them.
  [[nodiscard]] static Expected<std::shared_ptr<const TimeWarpedTrajectory>> build(
      std::shared_ptr<const Trajectory> base, std::vector<double> breaks, std::vector<double> stretch);

  [[nodiscard]] TrajectorySample sample(double t_s) const noexcept override;
  [[nodiscard]] VelocitySample sample_velocity(double t_s) const noexcept override;
  [[nodiscard]] Method method() const noexcept override { return base_->method(); }

  /// The base time shown at new time t' [s].
  [[nodiscard]] double base_time(double t_s) const noexcept;
  /// The new time at which base time u is shown [s].
  [[nodiscard]] double warped_time(double base_t_s) const noexcept;

 private:
  /// One piece of the rate f(u) on [u0, u1]: constant (f0 == f1) or a smoothstep blend.
  struct Piece {
    double u0, u1;  ///< base time span [s]
    double t0;      ///< new time at u0 [s]
    double f0, f1;  ///< rate at u0 and u1
  };
  TimeWarpedTrajectory() = default;
  [[nodiscard]] double rate(const Piece& p, double u) const noexcept;
  [[nodiscard]] double rate_slope(const Piece& p, double u) const noexcept;
  [[nodiscard]] double elapsed(const Piece& p, double u) const noexcept;  ///< new time at u
  /// The piece whose base time span holds u, or nullptr at or outside the first and last knot,
  /// where nothing is warped.
  [[nodiscard]] const Piece* piece_at(double u) const noexcept;

  std::shared_ptr<const Trajectory> base_;
  std::vector<Piece> pieces_;
};

}  // namespace qservo
