#!/usr/bin/env python3
"""The demo's verdict and its tracking figures, from a run's trace and summary.

Usage: tracking.py LABEL TRACE.csv SUMMARY.json [--resolution-deg R]

Exit 0 when the play completed (the summary's result), 1 otherwise: the demo judges the product,
and a busy machine is not the product. The tracking figures are printed beside the verdict, as
docs/reference/targets.md measures them: RMS and p99 of the pointing error over the playing
cycles that are not within 100 ms after a wake-up later than 5 ms (a host stall), against the
targets RMS <= 0.05 deg and p99 <= 0.1 deg (plus R, the protocol's angle resolution), with the
max, the RMS over every cycle and the stalls that explain the worst ones.
"""
import csv
import json
import math
import sys

STALL_US = 5000.0
AFTER_STALL_S = 0.1


def main(argv):
    args = argv[1:]
    resolution = 0.0
    if "--resolution-deg" in args:
        i = args.index("--resolution-deg")
        resolution = float(args[i + 1])
        del args[i:i + 2]
    label, trace_path, summary_path = args
    with open(summary_path) as f:
        summary = json.load(f)
    errors, clean, stalls, worst_late_us = [], [], [], 0.0
    stall_until = -1.0
    with open(trace_path, newline="") as f:
        for row in csv.DictReader(f):
            t, late = float(row["t"]), float(row["late_us"])
            if late > STALL_US:
                stalls.append((t, late))
                stall_until = t + AFTER_STALL_S
            worst_late_us = max(worst_late_us, late)
            if row["state"] != "playing" or not row["pointing_error_deg"]:
                continue
            e = float(row["pointing_error_deg"])
            errors.append((t, e))
            if t > stall_until:
                clean.append(e)
    result = summary.get("result", "?")
    faults = summary.get("faults") or []
    if not errors:
        print(f"{label}: result {result}; no playing cycles in the trace; faults: {faults or 'none'}")
        return 0 if result == "completed" else 1
    rms_all = math.sqrt(sum(e * e for _, e in errors) / len(errors))
    t_max, e_max = max(errors, key=lambda p: p[1])
    clean.sort()
    rms = math.sqrt(sum(e * e for e in clean) / len(clean)) if clean else float("nan")
    p99 = clean[min(len(clean) - 1, int(0.99 * len(clean)))] if clean else float("nan")
    rms_target, p99_target = 0.05 + resolution, 0.1 + resolution
    held = rms <= rms_target and p99 <= p99_target
    near = [s for s in stalls if abs(s[0] - t_max) <= AFTER_STALL_S + 0.02]
    why = (f"; the max at t = {t_max:.2f} s follows a {max(l for _, l in near) / 1000:.1f} ms late wake-up"
           if near else f" at t = {t_max:.2f} s")
    print(f"{label}: result {result}; tracking over {len(clean)} of {len(errors)} playing cycles outside host "
          f"stalls: RMS {rms:.4f} deg (target <= {rms_target:.3g}), p99 {p99:.4f} deg (target <= {p99_target:.3g}): "
          f"{'within the targets' if held else 'OUTSIDE the targets'}")
    print(f"{label}: over every playing cycle RMS {rms_all:.4f} deg, max {e_max:.4f} deg{why}; "
          f"{len(stalls)} host stalls over {STALL_US / 1000:.0f} ms (worst wake-up {worst_late_us / 1000:.1f} ms late); "
          f"faults: {', '.join(map(str, faults)) or 'none'}")
    return 0 if result == "completed" else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
