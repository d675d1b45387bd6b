#!/usr/bin/env python3
"""`ros2 param set` at run time (issue 4 item 5) with real processes. Run under netns-run.

Starts the simulator and the controller (the fault_kill_restart.Rig), waits for
convergence, then drives the controller's parameter services with `hybrid-smc param`
(a ros2-client parameter client, the request layout the node serves):

- get returns the start values; set of live gains (gains.k2, gains.c) → get returns the
  new values, the control thread applied them (/diagnostics params.live_applied) and the
  loop converges again;
- limits.force_max lowered → a force setpoint above it is refused (rejected.setpoint_out_of_limits,
  λd unchanged), one below it is accepted;
- limits.ramp_policy:=refuse with a low limits.force_rate_max → a too-fast force step is
  refused (rejected.setpoint_too_fast, λd unchanged); back to stretch → the same step is
  accepted with its ramp stretched (safety.setpoint_ramp_stretched, λd not there yet after
  the requested 0.3 s, there after the stretched ramp);
- out of range / cross-parameter / start-only values are refused with the reason, and the
  value stays.

Every torque finite and within limits; both nodes exit 0 on SIGINT.
"""
import argparse
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fault_dds as F  # noqa: E402
import fault_kill_restart as K  # noqa: E402


def param(rig, *args):
    r = subprocess.run([rig.args.bin, "param", *args, "--timeout", "10"], capture_output=True, text=True, timeout=30)
    out = {}
    for line in r.stdout.splitlines():
        k, _, v = line.partition(": ")
        out[k] = v
    return r.returncode, out, (r.stdout + r.stderr).strip()


def lambda_d(rig):
    s = rig.dm.latest_state()
    return s[2].force_setpoint if s else None


def fresh_counter(rig, key):
    rig.dm.wait_diag(2.0)
    rig.dm.wait_diag(2.0)
    return rig.dm.counter(key)


def run(rig):
    c = rig.check
    fs = rig.peer.writer("hybrid_smc/force_setpoint", F.Float64)
    if not rig.wait_converged(rig.args.converge_timeout, "initial"):
        return
    rc, out, txt = param(rig, "get", "gains.k2", "limits.force_max", "limits.ramp_policy")
    c(rc == 0 and out.get("gains.k2") == "30.0" and out.get("limits.force_max") == "60.0" and out.get("limits.ramp_policy") == "stretch",
      f"param get returns the start values ({txt!r})")
    # ---- live gains
    applied0 = fresh_counter(rig, "params.live_applied")
    rc, out, txt = param(rig, "set", "gains.k2:=20", "gains.c:=[6.0, 6.0, 6.0]")
    c(rc == 0, f"param set gains.k2, gains.c accepted ({txt!r})")
    rc, out, txt = param(rig, "get", "gains.k2", "gains.c")
    c(out.get("gains.k2") == "20.0" and out.get("gains.c") == "[6.0, 6.0, 6.0]", f"param get returns the new gains ({txt!r})")
    applied = fresh_counter(rig, "params.live_applied")
    c(applied > applied0 >= 0, f"control thread applied the gains between steps (params.live_applied {applied0} → {applied})")
    time.sleep(0.5)
    rig.wait_converged(rig.args.converge_timeout, "with the new gains")
    # ---- a lower force limit refuses a setpoint it accepted before
    rc, _, txt = param(rig, "set", "limits.force_max:=12.0")
    c(rc == 0, f"param set limits.force_max:=12.0 accepted ({txt!r})")
    n0 = fresh_counter(rig, "rejected.setpoint_out_of_limits")
    fs.write(F.Float64(15.0))
    n1 = fresh_counter(rig, "rejected.setpoint_out_of_limits")
    c(n1 == n0 + 1 and abs(lambda_d(rig) - 10.0) < 1e-9,
      f"force setpoint 15 N above the new limit refused (rejected.setpoint_out_of_limits {n0} → {n1}, λd {lambda_d(rig)})")
    fs.write(F.Float64(11.5))
    time.sleep(0.8)
    c(abs(lambda_d(rig) - 11.5) < 1e-9, f"force setpoint 11.5 N below it accepted (λd {lambda_d(rig)})")
    # ---- ramp policy refuse / stretch
    rc, _, txt = param(rig, "set", "limits.ramp_policy:=refuse", "limits.force_rate_max:=5.0")
    c(rc == 0, f"param set limits.ramp_policy:=refuse limits.force_rate_max:=5.0 accepted ({txt!r})")
    t0 = fresh_counter(rig, "rejected.setpoint_too_fast")
    fs.write(F.Float64(10.0))  # 1.5 N in 0.3 s: peak 9.4 N/s > 5
    t1 = fresh_counter(rig, "rejected.setpoint_too_fast")
    c(t1 == t0 + 1 and abs(lambda_d(rig) - 11.5) < 1e-9,
      f"too-fast force step refused with ramp_policy refuse (rejected.setpoint_too_fast {t0} → {t1}, λd {lambda_d(rig)})")
    rc, _, txt = param(rig, "set", "limits.ramp_policy:=stretch")
    c(rc == 0, f"param set limits.ramp_policy:=stretch accepted ({txt!r})")
    s0 = fresh_counter(rig, "safety.setpoint_ramp_stretched")
    t_send = time.monotonic()
    fs.write(F.Float64(10.0))  # stretched to 1.875·1.5/5 = 0.5625 s
    time.sleep(0.3)
    mid = lambda_d(rig)
    time.sleep(0.8)
    end = lambda_d(rig)
    s1 = fresh_counter(rig, "safety.setpoint_ramp_stretched")
    c(s1 >= s0 + 1 and mid is not None and mid > 10.05 and abs(end - 10.0) < 1e-9,
      f"the same step accepted with its ramp stretched (safety.setpoint_ramp_stretched {s0} → {s1}; λd {mid:.3f} N "
      f"{time.monotonic() - t_send - 0.8:.2f} s after sending, then {end})")
    # ---- refusals with reasons; values stay
    for sets, want in ((["gains.k2:=-1.0"], "outside the allowed range"),
                       (["limits.force_min:=50.0"], "above limits.force_max"),
                       (["gains.beta:=[0.5, 0.5, 1.0]"], "element 2 = 1 is outside the allowed range [0.5, 1)"),
                       (["rate_hz:=500.0"], "applied at start only"),
                       (["limits.tau_max:=[1.0, 1.0, 1.0, 1.0]"], "applied at start only")):
        rc, out, txt = param(rig, "set", *sets)
        name = sets[0].split(":=")[0]
        c(rc == 1 and want in out.get(name, ""), f"param set {sets[0]} refused with the reason ({out.get(name)!r})")
    rc, out, txt = param(rig, "get", "gains.k2", "limits.force_min", "rate_hz")
    c(out == {"gains.k2": "20.0", "limits.force_min": "0.0", "rate_hz": "1000.0"}, f"refused values did not change anything ({txt!r})")
    rig.wait_converged(rig.args.converge_timeout, "at the end")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--logdir", default="/tmp")
    a = ap.parse_args()
    # watchdog 0.25 s, not 0.05: this VM freezes now and then for 0.1-0.3 s, which faulted
    # the controller mid-test (the watchdog is fault_kill_restart's subject, not this one's)
    args = argparse.Namespace(bin=a.bin, logdir=a.logdir, max_age=0.25, rearm_topic="hybrid_smc/rearm", force_tol=1.5,
                              rms_tol=4.0, converge_timeout=30.0, sim_arg=[], ctl_arg=[])
    rig = K.Rig(args)
    rig.sim = rig.spawn("sim")
    time.sleep(0.7)  # stagger start-up (ROS2-NOTES: RustDDS port race)
    rig.ctl = rig.spawn("controller")
    try:
        run(rig)
        rig.check(rig.sim.poll() is None and rig.ctl.poll() is None, "both nodes still running")
        rig.check(not rig.tm.bad, f"every torque finite and within limits ({rig.tm.count} checked, {len(rig.tm.bad)} bad)")
    finally:
        rig.shutdown()
    return rig.verdict("live_params")


if __name__ == "__main__":
    sys.exit(main())
