#pragma once
// The `qservo sample` CSV (INTERFACES.md): header `t,qw,qx,qy,qz,wx,wy,wz`, one row per
// sample from t = 0 to the end inclusive, orientation as a unit quaternion, world-frame
// angular velocity in rad/s.
#include <ostream>

#include "qservo/core/trajectory.hpp"

namespace qservo::host {

/// Sample times: k / rate for k = 0, 1, ... while below the end, then the end itself.
[[nodiscard]] std::vector<double> sample_times(double end_s, double rate_hz);

void write_sample_csv(std::ostream& out, const Trajectory& trajectory, double rate_hz);

}  // namespace qservo::host
