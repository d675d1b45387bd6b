#!/usr/bin/env python3
"""rclpy: a force step sequence at a fixed tool position (CI: tests/e2e/ros2_rclpy.sh).

    python3 tests/rclpy/force_steps.py --steps 8,15,25,12 --x 0.55 --y -0.02

Holds the tool at (x, y), then publishes each force setpoint (std_msgs/Float64 on
/hybrid_smc/force_setpoint) in turn and requires, for each step: the force within the
README's band max(5 %, 0.5 N) within --settle s, held 0.5 s; the tool within --pos-tol of
(x, y) throughout the step (force and position are controlled independently); contact
kept (force > 0). Prints the settle time of each step. Exit 0 = PASS.
"""
import argparse
import sys

import rclpy

from hsmc_rclpy import Monitor


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", default="8,15,25,12", help="force setpoints, N")
    ap.add_argument("--x", type=float, default=0.55)
    ap.add_argument("--y", type=float, default=-0.02)
    ap.add_argument("--settle", type=float, default=5.0, help="s allowed per step")
    ap.add_argument("--pos-tol", type=float, default=0.005, help="m, during the steps")
    ap.add_argument("--timeout", type=float, default=30.0)
    a = ap.parse_args()
    steps = [float(s) for s in a.steps.split(",")]
    rclpy.init()
    n = Monitor("hybrid_smc_force_steps")
    n.wait_ready(a.timeout)
    n.position(a.x, a.y)
    n.force(steps[0])
    ok, r = n.wait_converged(steps[0], a.x, a.y, timeout=a.timeout)
    if not ok:
        print(f"FAIL: initial setpoint: {r}", file=sys.stderr)
        return 1
    worst = {"pos": 0.0, "fmin": float("inf")}

    def track(s):
        _, pe = n.errors(0.0, a.x, a.y)
        worst["pos"] = max(worst["pos"], pe)
        worst["fmin"] = min(worst["fmin"], s.force)

    n.on_state = track
    times = []
    for f in steps[1:]:
        n.force(f)
        ok, r = n.wait_converged(f, a.x, a.y, timeout=a.settle, pos_tol=a.pos_tol)
        if not ok:
            print(f"FAIL: step to {f} N: {r}", file=sys.stderr)
            return 1
        times.append(r)
        print(f"step to {f:5.1f} N: in band after {r:.2f} s", flush=True)
    if worst["pos"] > a.pos_tol:
        print(f"FAIL: tool moved {worst['pos']:.2e} m from the target during the force steps (tol {a.pos_tol})",
              file=sys.stderr)
        return 1
    if worst["fmin"] <= 0.0:
        print("FAIL: contact lost (force <= 0) during the steps", file=sys.stderr)
        return 1
    print(f"PASS: {len(times)} force steps {steps}, settle max {max(times):.2f} s, tool within "
          f"{worst['pos']:.2e} m, force min {worst['fmin']:.2f} N")
    return 0


if __name__ == "__main__":
    sys.exit(main())
