#!/usr/bin/python3
"""Golden Euler-angle values from an independent implementation (scipy's Rotation).

Run with Debian's python3 and python3-scipy:  /usr/bin/python3 tests/data/make_euler_golden.py
It rewrites tests/data/euler_golden.csv. Columns:
  kind       from_euler: angles -> quaternion;  as_euler: quaternion -> angles
  seq        scipy spelling (upper case intrinsic, lower case extrinsic)
  a0 a1 a2   angles in degrees, in the order of the letters
  qw qx qy qz  quaternion, scalar first, exactly as scipy returns it (no sign canonicalisation)
The as_euler rows keep the middle angle at least 1 degree away from the singularity, where
scipy and qservo are documented to make different (equally valid) choices.
"""
import csv
import itertools
import os

import numpy as np
from scipy.spatial.transform import Rotation

SEED = 20261212
ROWS_PER_SEQUENCE = 12


def sequences():
    for case in (str.upper, str.lower):
        for a, b, c in itertools.product("xyz", repeat=3):
            if a != b and b != c:
                yield case(a + b + c)


def main():
    rng = np.random.default_rng(SEED)
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "euler_golden.csv")
    with open(out, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["kind", "seq", "a0", "a1", "a2", "qw", "qx", "qy", "qz"])
        for seq in sequences():
            proper = seq[0].lower() == seq[2].lower()
            # from_euler: arbitrary angles, including outside the canonical ranges.
            angles = rng.uniform(-200.0, 200.0, size=(ROWS_PER_SEQUENCE, 3))
            angles[0] = [30.0, -10.0, 5.0]
            for a in angles:
                x, y, z, qw = Rotation.from_euler(seq, a, degrees=True).as_quat()
                w.writerow(["from_euler", seq, *map(repr, a), repr(qw), repr(x), repr(y), repr(z)])
            # as_euler: random rotations away from gimbal lock.
            n = 0
            while n < ROWS_PER_SEQUENCE:
                r = Rotation.random(random_state=rng)
                a = r.as_euler(seq, degrees=True)
                middle_margin = min(abs(a[1]), abs(180 - a[1])) if proper else 90 - abs(a[1])
                if middle_margin < 1.0:
                    continue
                x, y, z, qw = r.as_quat()
                w.writerow(["as_euler", seq, *map(repr, a), repr(qw), repr(x), repr(y), repr(z)])
                n += 1
    print("wrote", out)


if __name__ == "__main__":
    main()
