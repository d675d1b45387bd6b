#!/usr/bin/env python3
"""CI twin of tests/rclpy/check_convergence.py: a Cyclone DDS peer (no ROS 2 needed) that
talks to the running `hybrid-smc sim` + `hybrid-smc controller` exactly as `ros2 topic
pub` / rclpy would (topics rt/..., types pkg::msg::dds_::Type_, reliable keep-last-10
setpoints), and asserts:

  1. /joint_states (URDF names), /wrench and /hybrid_smc/state arrive;
  2. after a force setpoint on /hybrid_smc/force_setpoint (std_msgs/Float64) and a
     position setpoint on /hybrid_smc/position_setpoint (geometry_msgs/PointStamped),
     λ from /wrench and the tool position from /hybrid_smc/state converge;
  3. with --hostile: NaN / out-of-limit setpoints and bad joint states are rejected
     (counters in /hybrid_smc/state rise), every torque on /effort_controller/commands
     stays finite, and the loop keeps converging.

Exit 0 on success, 1 on a failed assertion, 2 on a timeout waiting for data.
"""
import argparse
import math
import sys
import time

from cyclonedds.core import Qos, Policy
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

import ros_msgs as m

# rclpy / `ros2 topic pub` default: reliable, volatile, keep-last 10
ROS_DEFAULT = Qos(Policy.Reliability.Reliable(duration(milliseconds=100)), Policy.Durability.Volatile,
                  Policy.History.KeepLast(10))
SENSOR = Qos(Policy.Reliability.BestEffort, Policy.Durability.Volatile, Policy.History.KeepLast(10))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--force", type=float, default=15.0)
    ap.add_argument("--x", type=float, default=0.55)
    ap.add_argument("--y", type=float, default=-0.02)
    ap.add_argument("--settle", type=float, default=4.0, help="seconds of sim time allowed to converge")
    ap.add_argument("--force-tol", type=float, default=None,
                    help="N; default the README's band max(5 %% λd, 0.5 N) (crates/control/src/convergence.rs)")
    ap.add_argument("--pos-tol", type=float, default=0.005)
    ap.add_argument("--hostile", action="store_true")
    ap.add_argument("--timeout", type=float, default=60.0)
    a = ap.parse_args()

    dp = DomainParticipant(0)
    rd = lambda name, ty, q: DataReader(dp, Topic(dp, "rt/" + name, ty), qos=q)
    wr = lambda name, ty: DataWriter(dp, Topic(dp, "rt/" + name, ty), qos=ROS_DEFAULT)
    js_r = rd("joint_states", m.JointState, SENSOR)
    w_r = rd("wrench", m.WrenchStamped, SENSOR)
    st_r = rd("hybrid_smc/state", m.ControllerState, ROS_DEFAULT)
    cmd_r = rd("effort_controller/commands", m.Float64MultiArray, SENSOR)
    diag_r = rd("diagnostics", m.DiagnosticArray, ROS_DEFAULT)
    f_w = wr("hybrid_smc/force_setpoint", m.Float64)
    p_w = wr("hybrid_smc/position_setpoint", m.PointStamped)
    js_w = DataWriter(dp, Topic(dp, "rt/joint_states", m.JointState), qos=ROS_DEFAULT)

    t_end = time.time() + a.timeout
    last = {"js": None, "w": None, "st": None}
    bad_torques = 0
    torques = 0

    def pump():
        nonlocal bad_torques, torques
        for s in js_r.take(N=100):
            last["js"] = s
        for s in w_r.take(N=100):
            last["w"] = s
        for s in st_r.take(N=100):
            last["st"] = s
        for s in cmd_r.take(N=1000):
            torques += 1
            if not all(math.isfinite(x) for x in s.data):
                bad_torques += 1

    print("peer: waiting for /joint_states, /wrench, /hybrid_smc/state ...", flush=True)
    while not all(last.values()):
        if time.time() > t_end:
            print(f"peer: TIMEOUT, got {[k for k, v in last.items() if v]}", file=sys.stderr)
            return 2
        pump()
        time.sleep(0.01)
    names = list(last["js"].name)
    print(f"peer: joint names {names}; state phase {last['st'].phase_name}", flush=True)
    if names != ["base_yaw", "shoulder", "elbow", "wrist_pitch"]:
        print(f"peer: FAIL unexpected joint names {names}", file=sys.stderr)
        return 1
    time.sleep(0.5)  # matching of the setpoint writers (first samples must not be lost)

    rej0 = last["st"].rejected_inputs
    if a.hostile:
        print("peer: hostile inputs", flush=True)
        f_w.write(m.Float64(data=float("nan")))
        f_w.write(m.Float64(data=1e6))
        p_w.write(m.PointStamped(point=m.Point(x=float("inf"), y=0.0, z=0.0)))
        p_w.write(m.PointStamped(point=m.Point(x=50.0, y=0.0, z=0.0)))
        bad = m.JointState(name=["base_yaw", "shoulder", "nope", "wrist_pitch"], position=[0.0] * 4, velocity=[0.0] * 4)
        js_w.write(bad)
        js_w.write(m.JointState(name=names, position=[float("nan")] * 4, velocity=[0.0] * 4))
        js_w.write(m.JointState(name=names, position=[0.0] * 3, velocity=[0.0] * 4))
        time.sleep(0.5)

    pump()  # newest state before the setpoints (the reader queued samples while we slept)
    f_w.write(m.Float64(data=a.force))
    p_w.write(m.PointStamped(header=m.Header(frame_id="world"), point=m.Point(x=a.x, y=a.y, z=0.0)))
    t_sp = last["st"].header.stamp.sec + last["st"].header.stamp.nanosec * 1e-9
    print(f"peer: setpoints force {a.force} N, position ({a.x}, {a.y}) at sim t = {t_sp:.3f}", flush=True)
    wall_sp = time.time()
    if a.force_tol is None:
        a.force_tol = max(0.05 * abs(a.force), 0.5)
    ok_since = None
    while True:
        if time.time() > t_end:
            print("peer: TIMEOUT waiting for convergence", file=sys.stderr)
            return 2
        pump()
        st, w = last["st"], last["w"]
        t = st.header.stamp.sec + st.header.stamp.nanosec * 1e-9
        lam = st.force  # the controller's λ (sensor frame rotated there); /wrench checked below
        fe = abs(lam - a.force)
        pe = math.hypot(st.tool_position.x - a.x, st.tool_position.y - a.y)
        good = fe < a.force_tol and pe < a.pos_tol and st.force_setpoint == a.force
        if good and ok_since is None:
            ok_since = t
        if not good:
            ok_since = None
        if ok_since is not None and t - ok_since > 0.5:
            break
        if t - t_sp > a.settle and time.time() - wall_sp > a.settle:
            print(f"peer: FAIL not converged after {a.settle} s: |λ-λd| = {fe:.3f} N, |p-pd| = {pe:.2e} m, phase {st.phase_name}",
                  file=sys.stderr)
            return 1
        time.sleep(0.01)
    # the wrench stream itself agrees (|f| ≈ λ for a frictionless plane)
    w = last["w"].wrench.force
    fmag = math.sqrt(w.x ** 2 + w.y ** 2 + w.z ** 2)
    print(f"peer: converged at sim t = {ok_since - t_sp:.3f} s after the setpoints: λ = {st.force:.3f} N, |f_wrench| = {fmag:.3f} N,"
          f" tool = ({st.tool_position.x:.4f}, {st.tool_position.y:.4f}), torques seen {torques}", flush=True)
    if abs(fmag - a.force) > 2 * a.force_tol:
        print(f"peer: FAIL /wrench magnitude {fmag:.3f} N far from λd {a.force}", file=sys.stderr)
        return 1
    if bad_torques:
        print(f"peer: FAIL {bad_torques} non-finite torque commands", file=sys.stderr)
        return 1
    if a.hostile:
        rej = st.rejected_inputs - rej0
        print(f"peer: rejected inputs counted: {rej}", flush=True)
        if rej < 7:
            print(f"peer: FAIL expected >= 7 rejections, counted {rej}", file=sys.stderr)
            return 1
    print("peer: PASS", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
