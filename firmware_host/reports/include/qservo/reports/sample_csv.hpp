#pragma once
// The `qservo sample` CSV (docs/reference/cli.md): header `t,qw,qx,qy,qz,wx,wy,wz`, one row per
// sample from t = 0 to the end inclusive, orientation as a unit quaternion, world-frame
// angular velocity in rad/s. Rows are on the constant grid k / rate (the same grid as
// `qservo joints`); when the end is not on it, the last row is the first grid point past the
// end, where the program is at rest at its last orientation. Rows are streamed, not stored.
#include <ostream>

#include "qservo/interpolation/trajectory.hpp"

namespace qservo::host {

void write_sample_csv(std::ostream& out, const Trajectory& trajectory, double rate_hz);

}  // namespace qservo::host
