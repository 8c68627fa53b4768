#pragma once
// The C2 spline solver with scipy RotationSpline's end conditions (the first and last segment's
// mean rates) instead of qservo's rest ends: how docs/reference/interpolation.md's reference figures and the scipy
// golden values were made. Needs core's internal headers (core/interpolation/src on the include path).
#include <memory>

#include "piecewise.hpp"

namespace qservo::test {

inline std::unique_ptr<const Trajectory> c2_with_scipy_ends(const detail::Run& r) {
  const std::size_t n = r.t.size();
  const Vec3 first = 2.0 * quat_log(r.q[0].conjugate() * r.q[1]) / (r.t[1] - r.t[0]);
  const Vec3 last = 2.0 * quat_log(r.q[n - 2].conjugate() * r.q[n - 1]) / (r.t[n - 1] - r.t[n - 2]);
  using Traj = detail::PiecewiseTrajectory<detail::C2Segment>;
  std::vector<Traj::Slot> slots;
  if (detail::solve_c2_run(r, first, last, slots)) return nullptr;  // the callers' golden checks then fail
  return std::make_unique<Traj>(Method::kC2, r.t, r.t, std::move(slots));
}

}  // namespace qservo::test
