"""Shared by the rclpy scripts in this folder: a node that follows the controller and the
simulator (/hybrid_smc/state, /wrench, /joint_states) and publishes setpoints the way a
user's node would (rclpy defaults: reliable, volatile, keep-last 10).

    from hsmc_rclpy import Monitor, band
    rclpy.init(); n = Monitor("my_check"); n.wait_ready(20)
    n.force(15.0); n.position(0.55, -0.02)
    ok, why = n.wait_converged(15.0, 0.55, -0.02, timeout=10)
"""
import math
import time

import rclpy
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from geometry_msgs.msg import PointStamped, WrenchStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from hybrid_smc_msgs.msg import ControllerState, HybridSetpoint

JOINTS = ["base_yaw", "shoulder", "elbow", "wrist_pitch"]  # config/arm4dof.urdf, URDF order


def band(force):
    """The README's convergence band for the force: max(5 % of the setpoint, 0.5 N)."""
    return max(0.05 * abs(force), 0.5)


class Monitor(Node):
    def __init__(self, name, **kw):
        super().__init__(name, **kw)
        self.state = None
        self.wrench = None
        self.js = None
        self.states = 0
        self.on_state = None  # optional callback(state), e.g. to record a trace
        self.create_subscription(ControllerState, "/hybrid_smc/state", self._state, 10)
        self.create_subscription(WrenchStamped, "/wrench", lambda m: setattr(self, "wrench", m), qos_profile_sensor_data)
        self.create_subscription(JointState, "/joint_states", lambda m: setattr(self, "js", m), qos_profile_sensor_data)
        self.force_pub = self.create_publisher(Float64, "/hybrid_smc/force_setpoint", 10)
        self.pos_pub = self.create_publisher(PointStamped, "/hybrid_smc/position_setpoint", 10)
        self.sp_pub = self.create_publisher(HybridSetpoint, "/hybrid_smc/setpoint", 10)

    def _state(self, m):
        self.state = m
        self.states += 1
        if self.on_state:
            self.on_state(m)

    def spin_for(self, secs):
        t_end = time.time() + secs
        while time.time() < t_end:
            rclpy.spin_once(self, timeout_sec=0.01)

    def wait_ready(self, timeout):
        """Until state, wrench and joint states arrived and the setpoint publishers are
        matched by the controller (a sample published before the match would be lost)."""
        t_end = time.time() + timeout
        while time.time() < t_end:
            rclpy.spin_once(self, timeout_sec=0.05)
            if (self.state is not None and self.wrench is not None and self.js is not None
                    and self.force_pub.get_subscription_count() > 0 and self.pos_pub.get_subscription_count() > 0
                    and self.sp_pub.get_subscription_count() > 0):
                if list(self.js.name) != JOINTS:
                    raise SystemExit(f"FAIL: /joint_states names {list(self.js.name)} != {JOINTS}")
                return
        raise SystemExit(f"TIMEOUT: after {timeout} s: state {self.state is not None}, wrench {self.wrench is not None}, "
                         f"joint_states {self.js is not None}, setpoint subscribers "
                         f"{self.force_pub.get_subscription_count()}/{self.pos_pub.get_subscription_count()}/"
                         f"{self.sp_pub.get_subscription_count()}")

    def force(self, f):
        self.force_pub.publish(Float64(data=float(f)))

    def position(self, x, y):
        p = PointStamped()
        p.header.frame_id = "world"
        p.point.x, p.point.y = float(x), float(y)
        self.pos_pub.publish(p)

    def setpoint(self, x, y, f, ramp_time=0.0):
        s = HybridSetpoint()
        s.header.frame_id = "world"
        s.position.x, s.position.y = float(x), float(y)
        s.force = float(f)
        s.ramp_time = float(ramp_time)
        self.sp_pub.publish(s)

    def errors(self, f, x, y):
        s = self.state
        return abs(s.force - f), math.hypot(s.tool_position.x - x, s.tool_position.y - y)

    def wait_converged(self, f, x, y, timeout, hold=0.5, force_tol=None, pos_tol=0.005):
        """Until the state shows the setpoint taken (force_setpoint == f) and
        |force - f| <= force_tol (default: the README's band) and the tool within pos_tol
        of (x, y), held for `hold` s. Returns (True, seconds to get there) or (False, why)."""
        force_tol = band(f) if force_tol is None else force_tol
        t0 = time.time()
        ok_since = None
        while time.time() - t0 < timeout:
            rclpy.spin_once(self, timeout_sec=0.01)
            s = self.state
            fe, pe = self.errors(f, x, y)
            good = s.force_setpoint == f and fe <= force_tol and pe <= pos_tol
            if good:
                ok_since = ok_since or time.time()
                if time.time() - ok_since >= hold:
                    return True, ok_since - t0
            else:
                ok_since = None
        s = self.state
        fe, pe = self.errors(f, x, y)
        return False, (f"not converged in {timeout} s: force {s.force:.3f} N (setpoint {s.force_setpoint}), "
                       f"|f - fd| = {fe:.3f} N (tol {force_tol:.3f}), |p - pd| = {pe:.2e} m (tol {pos_tol}), "
                       f"phase {s.phase_name}")
