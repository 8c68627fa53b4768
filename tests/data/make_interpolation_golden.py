#!/usr/bin/python3
"""Golden interpolation values from independent implementations.

Run from the repository root with Debian's python3-scipy and libglm-dev installed:
    /usr/bin/python3 tests/data/make_interpolation_golden.py
It writes, under tests/data/golden/:
  equal.yaml, unequal.yaml      two programs (quat keys, sign-aligned), equal and uneven spacing
  unequal_keys.csv              the unequal program's keys: t,qw,qx,qy,qz
  slerp_unequal.csv             scipy Slerp on the unequal program sampled at k/RATE:
                                t,qw,qx,qy,qz,wx,wy,wz with ω (world) = rotvec(q1 q0*)/Δt
  rotspline_unequal.csv         scipy RotationSpline on the unequal keys (scipy's own end rates):
                                t,qw,qx,qy,qz,bx,by,bz,ax,ay,az (body-frame rate and acceleration)
  glm_squad_equal.csv           glm::squad with glm::intermediate control points on the equal
                                program (compiled from make_glm_squad_golden.cpp): t,qw,qx,qy,qz
Only interior segments (neither first nor last) are written for slerp and squad: qservo's
first and last segments carry the rest-to-rest end shaping there.
"""
import os
import subprocess
import tempfile

import numpy as np
from scipy.spatial.transform import Rotation, RotationSpline, Slerp

SEED = 20261212
RATE = 50.0
HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "golden")


def wxyz(r):
    x, y, z, w = r.as_quat()
    return [w, x, y, z]


def aligned_keys(rng, n):
    """Random keys, each up to ~100 degrees from the previous, with consecutive dots >= 0."""
    q = [Rotation.random(random_state=rng)]
    for _ in range(n - 1):
        step = Rotation.from_rotvec(rng.normal(size=3) * 0.7)
        q.append(q[-1] * step)
    quats = [np.array(wxyz(r)) for r in q]
    for i in range(1, n):
        if np.dot(quats[i - 1], quats[i]) < 0:
            quats[i] = -quats[i]
    return quats


def write_program(path, name, method, times, quats):
    with open(path, "w") as f:
        f.write(f"# Written by tests/data/make_interpolation_golden.py (seed {SEED}); do not edit.\n")
        f.write(f"name: {name}\nmethod: {method}\nkeyframes:\n")
        for t, q in zip(times, quats):
            f.write(f"  - {{t: {t!r}, quat: [{', '.join(repr(float(c)) for c in q)}]}}\n")


def interior_times(times):
    """Grid times k/RATE strictly inside segments 1 .. n-3."""
    out = []
    k = 0
    while k / RATE <= times[-1] + 1e-12:
        t = k / RATE
        seg = np.searchsorted(times, t, side="right") - 1
        if 1 <= seg <= len(times) - 3 and times[seg] < t < times[seg + 1]:
            out.append((t, seg))
        k += 1
    return out


def main():
    os.makedirs(OUT, exist_ok=True)
    rng = np.random.default_rng(SEED)

    # Uneven spacing: intervals from 0.3 s to 2 s, times on the sampling grid.
    unequal_t = [0.0, 0.4, 2.0, 2.5, 4.4, 5.0, 6.2]
    unequal_q = aligned_keys(rng, len(unequal_t))
    write_program(os.path.join(OUT, "unequal.yaml"), "golden-unequal", "slerp", unequal_t, unequal_q)
    with open(os.path.join(OUT, "unequal_keys.csv"), "w") as f:
        f.write("t,qw,qx,qy,qz\n")
        for t, q in zip(unequal_t, unequal_q):
            f.write(",".join(repr(float(v)) for v in [t, *q]) + "\n")

    rots = Rotation.from_quat([[q[1], q[2], q[3], q[0]] for q in unequal_q])
    slerp = Slerp(unequal_t, rots)
    with open(os.path.join(OUT, "slerp_unequal.csv"), "w") as f:
        f.write("t,qw,qx,qy,qz,wx,wy,wz\n")
        for t, seg in interior_times(np.array(unequal_t)):
            w = (rots[seg + 1] * rots[seg].inv()).as_rotvec() / (unequal_t[seg + 1] - unequal_t[seg])
            f.write(",".join(repr(float(v)) for v in [t, *wxyz(slerp(t)), *w]) + "\n")

    spline = RotationSpline(unequal_t, rots)
    with open(os.path.join(OUT, "rotspline_unequal.csv"), "w") as f:
        f.write("t,qw,qx,qy,qz,bx,by,bz,ax,ay,az\n")
        for t in np.linspace(0.0, unequal_t[-1], 311):
            f.write(",".join(repr(float(v)) for v in [t, *wxyz(spline(t)), *spline(t, 1), *spline(t, 2)]) + "\n")

    # Equal spacing for glm::squad.
    equal_t = [0.8 * i for i in range(7)]
    equal_q = aligned_keys(rng, len(equal_t))
    write_program(os.path.join(OUT, "equal.yaml"), "golden-equal", "squad", equal_t, equal_q)
    with tempfile.TemporaryDirectory() as tmp:
        exe = os.path.join(tmp, "glm_squad")
        subprocess.run(["g++", "-O1", "-std=c++17", os.path.join(HERE, "make_glm_squad_golden.cpp"), "-o", exe], check=True)
        request = "".join(f"{t!r} {' '.join(repr(float(c)) for c in q)}\n" for t, q in zip(equal_t, equal_q))
        request += "".join(f"{t!r} {seg}\n" for t, seg in interior_times(np.array(equal_t)))
        result = subprocess.run([exe, str(len(equal_t))], input=request, capture_output=True, text=True, check=True)
    with open(os.path.join(OUT, "glm_squad_equal.csv"), "w") as f:
        f.write("t,qw,qx,qy,qz\n" + result.stdout)
    print("wrote", OUT)


if __name__ == "__main__":
    main()
