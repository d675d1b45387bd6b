#!/usr/bin/env python3
"""rclpy: a force setpoint and a position setpoint, then convergence (run in CI by
tests/e2e/ros2_rclpy.sh on rmw_cyclonedds_cpp and rmw_fastrtps_cpp).

Start the nodes (launch-scripts/both.sh with HYBRID_SMC_NO_NETNS=1, or
`ros2 launch launch-scripts/hybrid_smc.launch.py`), build the messages
(`colcon build --base-paths msg && . install/setup.bash`), then:

    python3 tests/rclpy/check_convergence.py --force 15 --x 0.55 --y -0.02

Publishes a force setpoint (std_msgs/Float64) and a position setpoint
(geometry_msgs/PointStamped), exactly like
    ros2 topic pub --once /hybrid_smc/force_setpoint std_msgs/msg/Float64 "{data: 15.0}"
and asserts convergence from /hybrid_smc/state (force within max(5 %, 0.5 N), tool within
5 mm, held 0.5 s) and that /wrench agrees with the state's force. Exit 0 = PASS.
"""
import argparse
import math
import sys

import rclpy

from hsmc_rclpy import Monitor, band


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--force", type=float, default=15.0)
    ap.add_argument("--x", type=float, default=0.55)
    ap.add_argument("--y", type=float, default=-0.02)
    ap.add_argument("--timeout", type=float, default=30.0)
    a = ap.parse_args()
    rclpy.init()
    n = Monitor("hybrid_smc_check")
    n.wait_ready(a.timeout)
    n.force(a.force)
    n.position(a.x, a.y)
    ok, r = n.wait_converged(a.force, a.x, a.y, timeout=a.timeout)
    if not ok:
        print(f"FAIL: {r}", file=sys.stderr)
        return 1
    f = n.wrench.wrench.force
    fmag = math.sqrt(f.x ** 2 + f.y ** 2 + f.z ** 2)
    fe, pe = n.errors(a.force, a.x, a.y)
    if abs(fmag - a.force) > 2 * band(a.force):
        print(f"FAIL: |f| on /wrench = {fmag:.3f} N, far from {a.force} N", file=sys.stderr)
        return 1
    print(f"PASS: converged {r:.2f} s after the setpoints: |force - fd| = {fe:.3f} N, |p - pd| = {pe:.2e} m, "
          f"|f| on /wrench = {fmag:.3f} N")
    return 0


if __name__ == "__main__":
    sys.exit(main())
