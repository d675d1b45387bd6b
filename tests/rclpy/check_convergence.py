#!/usr/bin/env python3
"""For ROS 2 users (rclpy; not run in CI here — its twin is tests/python/ros_peer.py).

Start the nodes (launch-scripts/both.sh with HYBRID_SMC_NO_NETNS=1, or
`ros2 launch launch-scripts/hybrid_smc.launch.py`), build the messages
(`colcon build --base-paths msg && . install/setup.bash`), then:

    python3 tests/rclpy/check_convergence.py --force 15 --x 0.55 --y -0.02

Publishes a force setpoint (std_msgs/Float64) and a position setpoint
(geometry_msgs/PointStamped), exactly like
    ros2 topic pub --once /hybrid_smc/force_setpoint std_msgs/msg/Float64 "{data: 15.0}"
and asserts convergence from /hybrid_smc/state, /wrench and /joint_states. Exit 0 = PASS.
"""
import argparse
import math
import sys
import time

import rclpy
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from geometry_msgs.msg import PointStamped, WrenchStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from hybrid_smc_msgs.msg import ControllerState


class Check(Node):
    def __init__(self):
        super().__init__("hybrid_smc_check")
        self.state = None
        self.wrench = None
        self.js = None
        self.create_subscription(ControllerState, "/hybrid_smc/state", lambda m: setattr(self, "state", m), 10)
        self.create_subscription(WrenchStamped, "/wrench", lambda m: setattr(self, "wrench", m), qos_profile_sensor_data)
        self.create_subscription(JointState, "/joint_states", lambda m: setattr(self, "js", m), qos_profile_sensor_data)
        self.force_pub = self.create_publisher(Float64, "/hybrid_smc/force_setpoint", 10)
        self.pos_pub = self.create_publisher(PointStamped, "/hybrid_smc/position_setpoint", 10)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--force", type=float, default=15.0)
    ap.add_argument("--x", type=float, default=0.55)
    ap.add_argument("--y", type=float, default=-0.02)
    ap.add_argument("--timeout", type=float, default=30.0)
    a = ap.parse_args()
    rclpy.init()
    n = Check()
    t_end = time.time() + a.timeout
    while n.state is None or n.wrench is None or n.js is None:
        rclpy.spin_once(n, timeout_sec=0.05)
        if time.time() > t_end:
            print("TIMEOUT: no state/wrench/joint_states", file=sys.stderr)
            return 2
    assert list(n.js.name) == ["base_yaw", "shoulder", "elbow", "wrist_pitch"], n.js.name
    time.sleep(0.5)
    n.force_pub.publish(Float64(data=a.force))
    p = PointStamped()
    p.header.frame_id = "world"
    p.point.x, p.point.y = a.x, a.y
    n.pos_pub.publish(p)
    ok_since = None
    while time.time() < t_end:
        rclpy.spin_once(n, timeout_sec=0.01)
        s = n.state
        fe = abs(s.force - a.force)
        pe = math.hypot(s.tool_position.x - a.x, s.tool_position.y - a.y)
        if fe < 1.0 and pe < 0.005:
            ok_since = ok_since or time.time()
            if time.time() - ok_since > 0.5:
                f = n.wrench.wrench.force
                print(f"PASS: |λ-λd| = {fe:.3f} N, |p-pd| = {pe:.2e} m, |f| = {math.sqrt(f.x**2 + f.y**2 + f.z**2):.3f} N")
                return 0
        else:
            ok_since = None
    print("FAIL: not converged", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
