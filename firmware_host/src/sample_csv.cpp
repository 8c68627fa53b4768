#include "qservo/host/sample_csv.hpp"

#include <cmath>
#include <cstdio>

namespace qservo::host {

std::vector<double> sample_times(double end_s, double rate_hz) {
  std::vector<double> t;
  // Rows on the k/rate grid; a grid point within 1e-9 s of the end counts as the end.
  const auto n = static_cast<long long>(std::floor(end_s * rate_hz + 1e-9 * rate_hz));
  for (long long k = 0; k <= n; ++k) t.push_back(static_cast<double>(k) / rate_hz);
  if (t.back() < end_s - 1e-9) t.push_back(end_s);
  return t;
}

void write_sample_csv(std::ostream& out, const Trajectory& trajectory, double rate_hz) {
  out << "t,qw,qx,qy,qz,wx,wy,wz\n";
  char line[256];
  for (double t : sample_times(trajectory.end_time(), rate_hz)) {
    const TrajectorySample s = trajectory.sample(t);
    std::snprintf(line, sizeof line, "%.9g,%.15g,%.15g,%.15g,%.15g,%.15g,%.15g,%.15g\n", t, s.q.w(), s.q.x(), s.q.y(),
                  s.q.z(), s.omega.x(), s.omega.y(), s.omega.z());
    out << line;
  }
}

}  // namespace qservo::host
