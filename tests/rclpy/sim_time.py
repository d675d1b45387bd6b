#!/usr/bin/env python3
"""rclpy: a use_sim_time:=true node follows the simulator's /clock (CI: tests/e2e/ros2_rclpy.sh).

    python3 tests/rclpy/sim_time.py --ros-args -p use_sim_time:=true

A node with use_sim_time true (set here by default, or from --ros-args as above) must see:
its clock (ROS time) advance with /clock (rosgraph_msgs/msg/Clock) — about as fast as the
wall clock for the real-time simulator (--rate-min/--rate-max), and far from the system
time (the simulation starts at t = 0); the /joint_states stamps (sim time) within
--stamp-tol of that clock; and a 10 Hz timer on that clock firing at the sim-time rate.
Exit 0 = PASS.
"""
import argparse
import sys
import time

import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--secs", type=float, default=3.0, help="wall time observed, s")
    ap.add_argument("--rate-min", type=float, default=0.7, help="sim s per wall s (real-time simulator)")
    ap.add_argument("--rate-max", type=float, default=1.1)
    ap.add_argument("--stamp-tol", type=float, default=0.05, help="s")
    ap.add_argument("--timeout", type=float, default=20.0)
    a, ros_args = ap.parse_known_args()
    rclpy.init(args=[sys.argv[0]] + ros_args)
    n = Node("hybrid_smc_sim_time", parameter_overrides=[Parameter("use_sim_time", Parameter.Type.BOOL, True)]
             if "use_sim_time" not in " ".join(ros_args) else [])
    if not n.get_parameter("use_sim_time").value:
        print("FAIL: use_sim_time is not true", file=sys.stderr)
        return 1
    seen = {"clock": 0, "js": None, "ticks": 0}
    n.create_subscription(Clock, "/clock", lambda m: seen.__setitem__("clock", seen["clock"] + 1), qos_profile_sensor_data)
    n.create_subscription(JointState, "/joint_states", lambda m: seen.__setitem__("js", m), qos_profile_sensor_data)
    t_end = time.time() + a.timeout
    while seen["clock"] == 0 or seen["js"] is None or n.get_clock().now().nanoseconds == 0:
        rclpy.spin_once(n, timeout_sec=0.05)
        if time.time() > t_end:
            print(f"TIMEOUT: /clock samples {seen['clock']}, joint_states {seen['js'] is not None}, "
                  f"ROS time {n.get_clock().now().nanoseconds} ns", file=sys.stderr)
            return 2
    n.create_timer(0.1, lambda: seen.__setitem__("ticks", seen["ticks"] + 1))  # on the node's (sim) clock
    t0_ros = n.get_clock().now().nanoseconds * 1e-9
    t0_wall = time.time()
    worst = 0.0
    while time.time() - t0_wall < a.secs:
        rclpy.spin_once(n, timeout_sec=0.01)
        js = seen["js"]
        stamp = js.header.stamp.sec + js.header.stamp.nanosec * 1e-9
        worst = max(worst, abs(stamp - n.get_clock().now().nanoseconds * 1e-9))
    d_ros = n.get_clock().now().nanoseconds * 1e-9 - t0_ros
    d_wall = time.time() - t0_wall
    rate = d_ros / d_wall
    print(f"ROS time {t0_ros:.3f} -> {t0_ros + d_ros:.3f} s over {d_wall:.2f} s wall (rate {rate:.3f}); "
          f"/clock samples {seen['clock']}; max |joint_states stamp - ROS time| {worst * 1e3:.1f} ms; "
          f"10 Hz sim-time timer fired {seen['ticks']} times", flush=True)
    if abs(t0_ros - time.time()) < 3600:
        print("FAIL: ROS time is the system time, not the simulator's", file=sys.stderr)
        return 1
    if not a.rate_min <= rate <= a.rate_max:
        print(f"FAIL: sim time advanced at {rate:.3f} x wall, outside [{a.rate_min}, {a.rate_max}]", file=sys.stderr)
        return 1
    if worst > a.stamp_tol:
        print(f"FAIL: joint_states stamps {worst:.3f} s away from the ROS time", file=sys.stderr)
        return 1
    expect = d_ros / 0.1
    if not 0.6 * expect <= seen["ticks"] <= 1.2 * expect + 1:
        print(f"FAIL: the sim-time timer fired {seen['ticks']} times in {d_ros:.2f} s of sim time", file=sys.stderr)
        return 1
    print("PASS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
