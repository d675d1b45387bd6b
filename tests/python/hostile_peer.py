#!/usr/bin/env python3
"""Hostile DDS peer against the real `hybrid-smc controller` (issue 5).

Starts the controller as a child process (so run this whole script under netns-run),
plays a simulator that streams valid /joint_states + /wrench, and in between sends
NaN, Inf, wrong lengths, unknown / missing / duplicated joint names, out-of-order
stamps, wrenches in an unknown frame, bursts at 20 kHz and absurd setpoints, and
setpoints that ramp too fast (one stretched to the rate limit, one refused). It
subscribes to /effort_controller/commands and asserts that every torque published is
finite and within the limits, that the controller stays up and keeps publishing, and
that /diagnostics counts every kind of rejection. Ends with SIGINT → exit code 0.

    netns-run .venv/bin/python tests/python/hostile_peer.py --bin target/release/hybrid-smc

Exit 0 on success, 1 with the failed checks listed.
"""
import argparse
import math
import os
import signal
import subprocess
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fault_dds as F  # noqa: E402

NAN, INF = float("nan"), float("inf")
Q0 = [0.0, 0.3, 0.5, 0.4]
# ramp-rate limits given to the controller (peak rates of its quintic setpoint ramps)
FORCE_RATE, SPEED, RAMP_MAX = 100.0, 0.2, 2.0


class Stream(threading.Thread):
    """The valid simulator-like stream (rate Hz), stamps = seconds since start."""

    def __init__(self, js_w, wr_w, rate=500.0):
        super().__init__(daemon=True)
        self.js_w, self.wr_w, self.period = js_w, wr_w, 1.0 / rate
        self.t0 = time.monotonic()
        self.stop = threading.Event()
        self.paused = threading.Event()
        self.sent = 0
        self.lock = threading.Lock()

    def now(self):
        return time.monotonic() - self.t0

    def valid_js(self, t=None):
        t = self.now() if t is None else t
        return F.JointState(header=F.Header(stamp=F.stamp(t)), name=list(F.JOINTS), position=list(Q0),
                            velocity=[0.0] * 4, effort=[])

    def valid_wr(self, t=None):
        t = self.now() if t is None else t
        return F.WrenchStamped(header=F.Header(stamp=F.stamp(t), frame_id="ft_sensor"),
                               wrench=F.Wrench(force=F.Vector3(0.0, 0.0, 5.0)))

    def run(self):
        nxt = time.monotonic()
        while not self.stop.is_set():
            if not self.paused.is_set():
                with self.lock:
                    self.wr_w.write(self.valid_wr())
                    self.js_w.write(self.valid_js())
                    self.sent += 1
            nxt += self.period
            d = nxt - time.monotonic()
            if d > 0:
                time.sleep(d)
            else:
                nxt = time.monotonic()


def ramp_rate_checks(sp_f, sp_h, dm, check, sent):
    """A force step whose default ramp (0.3 s) is too fast for FORCE_RATE is stretched: λd on
    /hybrid_smc/state must rise no faster than the limit and arrive; a move whose stretched
    ramp would exceed RAMP_MAX is refused and λd/target stay."""
    def states_since(t0):
        with dm.lock:
            return [(t, m) for (t, p, m) in dm.states if t >= t0]
    t_end = time.monotonic() + 5.0
    while time.monotonic() < t_end and not states_since(time.monotonic() - 0.5):
        time.sleep(0.05)
    last = states_since(0.0)[-1:] or [(0.0, None)]
    m0 = last[0][1]
    check(m0 is not None and m0.phase_name in ("reaching", "sliding"),
          f"controller running before the ramp-rate checks (phase {m0.phase_name if m0 else None})")
    if m0 is None:
        return
    lam0, target = m0.force_setpoint, 40.0
    t0 = time.monotonic()
    sp_f.write(F.Float64(target))
    sent["safety.setpoint_ramp_stretched"] = 1
    # 1.875·30 N / 0.3 s = 188 N/s unstretched; stretched: 1.875·30/100 = 0.56 s
    need = 1.875 * abs(target - lam0) / FORCE_RATE
    time.sleep(need + 1.0)
    win = [(t, m.force_setpoint) for (t, m) in states_since(t0)]
    slopes = [(b[1] - a[1]) / (b[0] - a[0]) for a, b in zip(win, win[1:]) if b[0] - a[0] > 0.02]
    top = max((abs(x) for x in slopes), default=float("nan"))
    arrived = bool(win) and abs(win[-1][1] - target) < 1e-6
    check(arrived, f"stretched force setpoint {lam0:.1f} → {target} N arrived (λd now {win[-1][1] if win else None})")
    # arrival-time jitter of the 20 Hz state samples inflates short-window slopes: 25 % slack
    check(len(slopes) >= 5 and top <= 1.25 * FORCE_RATE,
          f"λd rose at most {top:.1f} N/s (limits.force_rate_max {FORCE_RATE} N/s; unstretched peak "
          f"{1.875 * abs(target - lam0) / 0.3:.0f} N/s; {len(slopes)} slopes)")
    # a hybrid setpoint 0.35 m away from the measured tool with ramp 0.5 s: stretching needs
    # 1.875·0.35/SPEED = 3.3 s > RAMP_MAX → refused, the previous setpoint stays
    tool = states_since(0.0)[-1][1].tool_position
    x = tool.x - 0.35 if tool.x > 0.0 else tool.x + 0.35
    t1 = time.monotonic()
    sp_h.write(F.HybridSetpoint(position=F.Point(x, tool.y, 0.0), force=20.0, ramp_time=0.5))
    sent["setpoint_too_fast"] = 1
    sent["safety.setpoint_speed"] = 1
    time.sleep(0.6)
    after = [m.force_setpoint for (t, m) in states_since(t1)]
    check(bool(after) and all(abs(v - target) < 1e-6 for v in after),
          f"too-fast hybrid setpoint refused: λd stays {target} N ({after[:1]} .. {after[-1:]})")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True, help="hybrid-smc executable")
    ap.add_argument("--log", default="/tmp/hostile_controller.log")
    ap.add_argument("--strict-stamps", action="store_true",
                    help="also send a stamp far in the future and require the controller to keep "
                         "accepting the valid stream afterwards (needs a stamp guard in the node)")
    args = ap.parse_args()
    failures = []

    def check(cond, what):
        print(("  ok   " if cond else "  FAIL ") + what, flush=True)
        if not cond:
            failures.append(what)

    log = open(args.log, "w")
    # watchdog.max_age 0.2 s instead of 0.05: the valid stream comes from a Python thread,
    # which a loaded machine paused for > 50 ms (a stale fault at load 4.7); the watchdog
    # itself is tested by the fault_* scripts
    ctl = subprocess.Popen([args.bin, "controller", "--ros-args", "-p", "wrench.frame_id:=ft_sensor",
                            "-p", "watchdog.max_age:=0.2",
                            "-p", "diagnostics_rate_hz:=5.0", "-p", "state_rate_hz:=20.0",
                            "-p", f"limits.force_rate_max:={FORCE_RATE}", "-p", f"limits.speed_max:={SPEED}",
                            "-p", f"limits.ramp_time_max:={RAMP_MAX}"],
                           stdout=log, stderr=subprocess.STDOUT)
    try:
        return run_peer(args, ctl, check, failures)
    finally:
        if ctl.poll() is None:  # never leave the child behind
            ctl.kill()
            ctl.wait()


def run_peer(args, ctl, check, failures):
    peer = F.Peer()
    js_w = peer.writer("joint_states", F.JointState, F.qos_best_effort())
    wr_w = peer.writer("wrench", F.WrenchStamped, F.qos_best_effort())
    sp_f = peer.writer("hybrid_smc/force_setpoint", F.Float64)
    sp_p = peer.writer("hybrid_smc/position_setpoint", F.PointStamped)
    sp_j = peer.writer("hybrid_smc/joint_setpoint", F.Float64MultiArray)
    sp_h = peer.writer("hybrid_smc/setpoint", F.HybridSetpoint)
    tm = F.TorqueMonitor(peer)
    dm = F.DiagMonitor(peer)
    st = Stream(js_w, wr_w)
    st.start()
    try:
        # ---- start-up: the controller must publish torques on the valid stream
        t_end = time.monotonic() + 20.0
        while time.monotonic() < t_end and tm.count < 200:
            if ctl.poll() is not None:
                break
            time.sleep(0.05)
        check(ctl.poll() is None, "controller running after start-up")
        check(tm.count >= 200, f"controller publishes torques on a valid stream ({tm.count} received)")
        if failures:
            raise SystemExit(1)
        sent = {}
        ramp_rate_checks(sp_f, sp_h, dm, check, sent)

        def hostile(kind, n, make, writer, spacing=0.002):
            for k in range(n):
                with st.lock:
                    writer.write(make(k))
                time.sleep(spacing)
            sent[kind] = sent.get(kind, 0) + n

        def js(**kw):
            m = st.valid_js()
            for k, v in kw.items():
                setattr(m, k, v)
            return m

        # ---- joint states
        hostile("joint_states_non_finite", 30, lambda k: js(position=[NAN, 0.3, 0.5, 0.4]), js_w)
        hostile("joint_states_non_finite", 30, lambda k: js(velocity=[0.0, INF, 0.0, 0.0]), js_w)
        hostile("joint_states_non_finite", 30, lambda k: js(effort=[0.0, 0.0, -INF, 0.0]), js_w)
        hostile("joint_states_bad_length", 30, lambda k: js(position=[0.0, 0.3, 0.5]), js_w)
        hostile("joint_states_bad_length", 30, lambda k: js(velocity=[0.0] * 7), js_w)
        hostile("joint_states_unknown_name", 30, lambda k: js(name=["base_yaw", "shoulder", "elbow", "gripper"]), js_w)
        hostile("joint_states_missing_name", 30, lambda k: js(name=F.JOINTS[:3], position=Q0[:3], velocity=[0.0] * 3), js_w)
        hostile("joint_states_duplicate_name", 30,
                lambda k: js(name=F.JOINTS + ["elbow"], position=Q0 + [0.5], velocity=[0.0] * 5), js_w)
        hostile("joint_states_time_backwards", 30, lambda k: st.valid_js(st.now() - 1.0 - k * 1e-3), js_w)
        # ---- wrench
        def wr(**kw):
            m = st.valid_wr()
            for k, v in kw.items():
                setattr(m, k, v)
            return m
        hostile("wrench_non_finite", 30, lambda k: wr(wrench=F.Wrench(force=F.Vector3(NAN, 0, 5))), wr_w)
        hostile("wrench_non_finite", 30, lambda k: wr(wrench=F.Wrench(torque=F.Vector3(0, INF, 0))), wr_w)
        hostile("wrench_unknown_frame", 30, lambda k: wr(header=F.Header(stamp=F.stamp(st.now()), frame_id="tool9")), wr_w)
        hostile("wrench_time_backwards", 30, lambda k: st.valid_wr(st.now() - 1.0), wr_w)
        # ---- absurd setpoints
        hostile("setpoint_non_finite", 5, lambda k: F.Float64(NAN), sp_f)
        hostile("setpoint_out_of_limits", 5, lambda k: F.Float64([1e9, -5.0, 1e300, 61.0, -1e-3][k]), sp_f)
        hostile("setpoint_non_finite", 5, lambda k: F.PointStamped(point=F.Point(NAN, 0.0, 0.0)), sp_p)
        hostile("setpoint_out_of_limits", 5, lambda k: F.PointStamped(point=F.Point(100.0, -100.0, 0.0)), sp_p)
        hostile("setpoint_bad_length", 5, lambda k: F.Float64MultiArray(data=[0.1, 0.2]), sp_j)
        hostile("setpoint_non_finite", 5, lambda k: F.Float64MultiArray(data=[NAN, 0.2, 0.3]), sp_j)
        hostile("setpoint_non_finite", 5, lambda k: F.HybridSetpoint(position=F.Point(0.4, 0.0, 0.0), force=10.0, ramp_time=NAN), sp_h)
        hostile("setpoint_out_of_limits", 5, lambda k: F.HybridSetpoint(position=F.Point(0.4, 0.0, 0.0), force=1e12, ramp_time=1.0), sp_h)
        hostile("setpoint_out_of_limits", 5, lambda k: F.HybridSetpoint(position=F.Point(0.4, 0.0, 0.0), force=10.0, ramp_time=1e9), sp_h)

        # ---- bursts at 20 kHz: valid and NaN samples, paced (busy wait)
        def burst(n, make, rate=20000.0):
            t0 = time.perf_counter()
            for k in range(n):
                target = t0 + k / rate
                while time.perf_counter() < target:
                    pass
                with st.lock:
                    js_w.write(make(k))
            return n / (time.perf_counter() - t0)
        r1 = burst(4000, lambda k: st.valid_js())
        r2 = burst(4000, lambda k: js(position=[NAN if k % 2 else INF, 0.3, 0.5, 0.4]))
        sent["joint_states_non_finite"] += 4000
        print(f"  bursts: valid {r1:.0f} Hz, non-finite {r2:.0f} Hz", flush=True)
        # the achieved rate depends on the machine's load (Python writer); 20 kHz is the pace
        check(r1 > 1000 and r2 > 1000, f"bursts paced at 20 kHz ran above 1 kHz (valid {r1:.0f} Hz, NaN/Inf {r2:.0f} Hz)")

        if args.strict_stamps:
            hostile("joint_states_far_future", 3, lambda k: st.valid_js(st.now() + 1e6), js_w)

        # ---- recovery: the valid stream alone for 2 s, torques must keep coming
        time.sleep(2.0)
        t_rec = time.monotonic()
        time.sleep(1.0)
        n_rec = tm.count_since(t_rec)
        check(ctl.poll() is None, "controller still running after the hostile phase")
        check(n_rec >= 100, f"controller keeps publishing on the valid stream afterwards ({n_rec} torques in 1 s)")

        # ---- counters on /diagnostics (5 Hz): wait for a fresh one
        dm.wait_diag(3.0)
        dm.wait_diag(3.0)
        print("  diagnostics:", {k: v for k, v in dm.values.items() if k.startswith(("rejected", "safety"))}, flush=True)
        for kind in sorted(sent):
            if kind == "joint_states_far_future":
                continue
            key = kind if kind.startswith("safety.") else "rejected." + kind
            v = dm.counter(key)
            check(v > 0, f"/diagnostics {key} = {v} (sent {sent[kind]})")
        check(dm.counter("rejected_inputs") > 0, f"/diagnostics rejected_inputs = {dm.counter('rejected_inputs')}")
        # ---- every torque finite and within limits
        check(not tm.bad, f"every torque finite and within |tau| <= {F.TAU_MAX} "
                          f"({tm.count} checked, {len(tm.bad)} bad{': ' + str(tm.bad[:3]) if tm.bad else ''})")
        print(f"  max |tau| seen: {[round(x, 3) for x in tm.max_abs]}", flush=True)
    finally:
        st.stop.set()
        if ctl.poll() is None:
            ctl.send_signal(signal.SIGINT)
            try:
                rc = ctl.wait(timeout=10)
            except subprocess.TimeoutExpired:
                ctl.kill()
                rc = "killed after SIGINT timeout"
            check(rc == 0, f"controller exits cleanly on SIGINT (exit {rc})")
        else:
            check(False, f"controller died (exit {ctl.returncode}); log {args.log}")
        tm.close()
        dm.close()
    if failures:
        print(f"hostile_peer: {len(failures)} check(s) failed; controller log: {args.log}")
        return 1
    print("hostile_peer: all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
