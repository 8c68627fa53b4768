// Golden values from glm (Debian's libglm-dev): classic Shoemake Squad with glm::intermediate
// control points. Built and run by make_interpolation_golden.py; not part of the qservo build.
// stdin: N lines "t w x y z" (the keys), then lines "t segment"; stdout: "t,w,x,y,z" per line.
// GLM_FORCE_CTOR_INIT: glm 0.9.9's exp of a zero vector is otherwise uninitialised (docs/reference/interpolation.md).
#define GLM_FORCE_CTOR_INIT
#include <cstdio>
#include <cstdlib>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtx/quaternion.hpp>
#include <vector>

int main(int argc, char** argv) {
  const int n = std::atoi(argv[1]);
  std::vector<double> t(n);
  std::vector<glm::dquat> q(n);
  for (int i = 0; i < n; ++i) {
    double w, x, y, z;
    if (std::scanf("%lf %lf %lf %lf %lf", &t[i], &w, &x, &y, &z) != 5) return 1;
    q[i] = glm::dquat(w, x, y, z);
  }
  double time;
  int seg;
  while (std::scanf("%lf %d", &time, &seg) == 2) {
    const glm::dquat s0 = glm::intermediate(q[seg - 1], q[seg], q[seg + 1]);
    const glm::dquat s1 = glm::intermediate(q[seg], q[seg + 1], q[seg + 2]);
    const double h = (time - t[seg]) / (t[seg + 1] - t[seg]);
    const glm::dquat r = glm::squad(q[seg], q[seg + 1], s0, s1, h);
    std::printf("%.17g,%.17g,%.17g,%.17g,%.17g\n", time, r.w, r.x, r.y, r.z);
  }
  return 0;
}
