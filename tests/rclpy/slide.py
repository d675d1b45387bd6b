#!/usr/bin/env python3
"""rclpy: slide the tool along the surface at a constant force (CI: tests/e2e/ros2_rclpy.sh).

    python3 tests/rclpy/slide.py --force 12 --x 0.55 --from-y -0.08 --to-y 0.08 --legs 4

Presses with --force at (x, from_y), then moves the position setpoint along the line to
(x, to_y) in --legs combined setpoints (hybrid_smc_msgs/HybridSetpoint: position, the same
force, ramp_time per leg), and requires: the force within --force-tol of the setpoint at
every state sample during the slide, the tool on the plane (|z - 0.05| < 1 mm, the table
of config/*.yaml), the phase "sliding" or "reaching" throughout (never faulted or waiting),
and convergence at the end. Exit 0 = PASS.
"""
import argparse
import sys

import rclpy

from hsmc_rclpy import Monitor

TABLE_Z = 0.05  # plane.offset of config/controller.yaml and config/sim.yaml


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--force", type=float, default=12.0)
    ap.add_argument("--x", type=float, default=0.55)
    ap.add_argument("--from-y", type=float, default=-0.08)
    ap.add_argument("--to-y", type=float, default=0.08)
    ap.add_argument("--legs", type=int, default=4)
    ap.add_argument("--leg-time", type=float, default=0.8, help="ramp time of each leg, s")
    ap.add_argument("--force-tol", type=float, default=2.0, help="N, at every sample during the slide")
    ap.add_argument("--timeout", type=float, default=30.0)
    a = ap.parse_args()
    rclpy.init()
    n = Monitor("hybrid_smc_slide")
    n.wait_ready(a.timeout)
    n.setpoint(a.x, a.from_y, a.force, ramp_time=0.5)
    ok, r = n.wait_converged(a.force, a.x, a.from_y, timeout=a.timeout)
    if not ok:
        print(f"FAIL: start of the slide: {r}", file=sys.stderr)
        return 1
    bad = []
    worst = {"f": 0.0, "z": 0.0, "samples": 0}

    def track(s):
        worst["samples"] += 1
        fe = abs(s.force - a.force)
        ze = abs(s.tool_position.z - TABLE_Z)
        worst["f"], worst["z"] = max(worst["f"], fe), max(worst["z"], ze)
        # "reaching" for a sample while the target moves is fine (s1 leaves the 1e-2 band
        # for a moment); a fault, a hold or waiting is not
        if fe > a.force_tol or ze > 1e-3 or s.phase_name not in ("sliding", "reaching"):
            bad.append(f"y = {s.tool_position.y:.4f}: force {s.force:.2f} N, z {s.tool_position.z:.4f} m, "
                       f"phase {s.phase_name}")

    n.on_state = track
    for i in range(1, a.legs + 1):
        y = a.from_y + (a.to_y - a.from_y) * i / a.legs
        n.setpoint(a.x, y, a.force, ramp_time=a.leg_time)
        n.spin_for(a.leg_time)
    ok, r = n.wait_converged(a.force, a.x, a.to_y, timeout=5.0)
    n.on_state = None
    if not ok:
        print(f"FAIL: end of the slide: {r}", file=sys.stderr)
        return 1
    if bad:
        print(f"FAIL: {len(bad)} of {worst['samples']} samples out of bounds during the slide, first: {bad[0]}",
              file=sys.stderr)
        return 1
    print(f"PASS: slid {abs(a.to_y - a.from_y):.3f} m at {a.force} N in {a.legs} legs of {a.leg_time} s: "
          f"max |force - fd| {worst['f']:.3f} N over {worst['samples']} samples, max |z - table| {worst['z']:.1e} m")
    return 0


if __name__ == "__main__":
    sys.exit(main())
