#!/usr/bin/env python3
"""Prints the convergence of a running hybrid-smc stack (the compose `demo` profile):
one line a second from /hybrid_smc/state, /wrench and /joint_states, then
"CONVERGED ..." once the controller has settled; optionally publishes a new force
setpoint and waits for that too.

  monitor.py [--timeout S] [--then-force N] [--follow]
exit 0 when converged (and, with --then-force, converged again at N), 1 on timeout."""
import argparse
import sys
import time

from hsmc_peer import Convergence, Peer, diag_summary, s1_max, wrench_force
from hsmc_dds import PHASE_NAMES


def line(p, t0):
    st, w = p.state.sample, p.wrench.sample
    if st is None:
        return (f"[{time.monotonic() - t0:6.1f} s] waiting for /hybrid_smc/state "
                f"(joint_states {p.joints.count}, wrench {p.wrench.count} samples so far)")
    f = f"{wrench_force(w):7.3f}" if w is not None else "    n/a"
    phase = st.phase_name or PHASE_NAMES.get(st.phase, "?")
    return (f"[{time.monotonic() - t0:6.1f} s] {phase:8s}"
            f" lambda {st.force:7.3f} N  lambda_d {st.force_setpoint:7.3f} N  |F| {f} N"
            f"  max|s1| {s1_max(st):.2e}  tool ({st.tool_position.x:+.4f}, {st.tool_position.y:+.4f})"
            f" -> ({st.position_setpoint.x:+.4f}, {st.position_setpoint.y:+.4f})")


def wait_converged(p, conv, timeout, t0, label):
    end = time.monotonic() + timeout
    next_print = 0.0
    while time.monotonic() < end:
        p.poll()
        now = time.monotonic()
        if now >= next_print:
            print(line(p, t0), flush=True)
            next_print = now + 1.0
        if conv.update(p.state.sample if p.state.age() < 0.5 else None, now):
            st = p.state.sample
            print(f"CONVERGED ({label}) after {now - t0:.1f} s: lambda {st.force:.3f} N "
                  f"(lambda_d {st.force_setpoint:.3f} N), max|s1| {s1_max(st):.2e}", flush=True)
            return True
        time.sleep(0.02)
    print(f"NOT CONVERGED ({label}) within {timeout:.0f} s", flush=True)
    lvl, msg = diag_summary(p.diag.sample)
    if lvl is not None:
        print(f"  /diagnostics level {lvl}: {msg}", flush=True)
    return False


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--timeout", type=float, default=120.0)
    ap.add_argument("--then-force", type=float, default=None, help="then publish this force setpoint (N)")
    ap.add_argument("--follow", action="store_true", help="keep printing after convergence")
    ap.add_argument("--hold", type=float, default=1.0)
    a = ap.parse_args()
    p = Peer()
    t0 = time.monotonic()
    ok = wait_converged(p, Convergence(hold=a.hold), a.timeout, t0, "initial setpoint")
    if ok and a.then_force is not None:
        n = p.publish_force(a.then_force)
        print(f"published /hybrid_smc/force_setpoint {a.then_force} N to {n} reader(s)", flush=True)
        ok = wait_converged(p, Convergence(hold=a.hold, target=a.then_force), a.timeout, t0,
                            f"force {a.then_force} N")
    while a.follow:
        p.poll()
        print(line(p, t0), flush=True)
        time.sleep(1.0)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
