#!/usr/bin/env python3
"""The docker compose test's DDS peer (runs in its own container, hybrid-smc/pypeer):
one phase per call, driven by tests/docker/run.sh, one JSON line of findings at the end.

  converge --force N   the stack converges at its initial setpoint; then publish
                       /hybrid_smc/force_setpoint N exactly as `ros2 topic pub` would
                       (std_msgs::msg::dds_::Float64_, reliable) and check that the
                       controller takes it, converges, and the simulated wrench |F| follows
  safe                 (sim stopped) the controller keeps publishing and shows a safe
                       state: phase not reaching/sliding (stale, ...) on /hybrid_smc/state, or a /diagnostics
                       status at ERROR/STALE level
  recover --force N    (sim started again) running and converged again at N, |F| ≈ N
exit 0 pass, 1 fail, 3 (safe only) controller alive but no safe state visible."""
import argparse
import json
import math
import sys
import time

from hsmc_peer import Convergence, Peer, diag_summary, position_error, running, s1_max, wrench_force
import hsmc_dds as m

FINDINGS = {}


def say(msg):
    print(f"[peer {time.strftime('%H:%M:%S')}] {msg}", flush=True)


def done(code, **kw):
    FINDINGS.update(kw)
    FINDINGS["pass"] = code == 0
    print("RESULT " + json.dumps(FINDINGS, sort_keys=True), flush=True)
    sys.exit(code)


def fmt_state(st):
    if st is None:
        return "no state"
    pe = position_error(st)
    return (f"phase {st.phase}/{st.phase_name} lambda {st.force:.3f} lambda_d {st.force_setpoint:.3f} "
            f"max|s1| {s1_max(st):.2e} |p-pd| {'n/a' if pe is None else f'{pe * 1e3:.1f} mm'} steps {st.steps}")


def wait_for(p, pred, timeout, label, every=2.0):
    """Poll until pred() is truthy; progress lines every `every` s. Returns the value or None."""
    t0 = time.monotonic()
    nxt = t0
    while time.monotonic() - t0 < timeout:
        p.poll()
        v = pred()
        if v:
            return v
        if time.monotonic() >= nxt:
            w = p.wrench.sample
            say(f"{label}: {fmt_state(p.state.sample)}; |F| "
                f"{wrench_force(w) if w is not None else math.nan:.3f}; samples state {p.state.count} "
                f"wrench {p.wrench.count} joints {p.joints.count}")
            nxt += every
        time.sleep(0.02)
    return None


def converged_with_wrench(p, conv, target, wrench_tol):
    """Convergence on /hybrid_smc/state AND the sim's /wrench |F| within tol of target."""
    st = p.state.sample if p.state.age() < 0.5 else None
    w = p.wrench.sample if p.wrench.age() < 0.5 else None
    if w is not None and target is not None and abs(wrench_force(w) - target) > wrench_tol:
        conv.update(None)
        return False
    return conv.update(st) and (target is None or w is not None)


def phase_converge(p, a):
    t0 = time.monotonic()
    if not wait_for(p, lambda: p.state.count > 0 and p.wrench.count > 0 and p.joints.count > 0,
                    a.timeout, "discovery"):
        done(1, error="no samples on rt/hybrid_smc/state, rt/wrench, rt/joint_states",
             counts=[p.state.count, p.wrench.count, p.joints.count])
    FINDINGS["discovery_s"] = round(time.monotonic() - t0, 2)
    conv = Convergence(hold=a.hold)
    if not wait_for(p, lambda: conv.update(p.state.sample if p.state.age() < 0.5 else None),
                    a.timeout, "initial convergence"):
        done(1, error="no convergence at the initial setpoint", last=fmt_state(p.state.sample))
    st = p.state.sample
    FINDINGS["initial"] = {"s": round(time.monotonic() - t0, 2), "lambda": st.force, "lambda_d": st.force_setpoint,
                           "wrench_F": wrench_force(p.wrench.sample), "pos_err_m": position_error(st)}
    say(f"converged at the initial setpoint: {fmt_state(st)}")
    n = p.publish_force(a.force)
    if n == 0:
        done(1, error="no reader matched rt/hybrid_smc/force_setpoint (reliable Float64_)")
    say(f"published rt/hybrid_smc/force_setpoint data={a.force} (reliable) to {n} reader(s)")
    t1 = time.monotonic()
    # a later duplicate write is harmless (same setpoint) and covers a lost first sample
    # the way `ros2 topic pub` at 1 Hz would
    resent = [False]

    def taken():
        if not resent[0] and time.monotonic() - t1 > 2.0:
            p.force_writer.write(m.Float64(data=a.force))
            resent[0] = True
        st = p.state.sample
        return st is not None and abs(st.force_setpoint - a.force) < 1e-6 * max(1.0, abs(a.force))

    if not wait_for(p, taken, a.timeout, "setpoint taken"):
        done(1, error="controller did not take the new force setpoint", last=fmt_state(p.state.sample))
    FINDINGS["setpoint_taken_s"] = round(time.monotonic() - t1, 2)
    conv = Convergence(hold=a.hold, target=a.force)
    if not wait_for(p, lambda: converged_with_wrench(p, conv, a.force, a.wrench_tol), a.timeout,
                    f"convergence at {a.force} N"):
        done(1, error="no convergence at the new force setpoint", last=fmt_state(p.state.sample),
             wrench_F=wrench_force(p.wrench.sample) if p.wrench.sample else None)
    st, w = p.state.sample, p.wrench.sample
    FINDINGS["new_setpoint"] = {"s": round(time.monotonic() - t1, 2), "lambda": st.force,
                                "lambda_d": st.force_setpoint, "wrench_F": wrench_force(w), "pos_err_m": position_error(st)}
    say(f"converged at {a.force} N: {fmt_state(st)}, |F| {wrench_force(w):.3f} N")
    done(0)


def phase_safe(p, a):
    """Started while the stack runs: prints READY once it sees the loop running with fresh
    wrench samples; run.sh then stops the sim container. Measures the reaction from the
    last /wrench sample that arrived to the first state that is not reaching/sliding."""
    seen = {"phases": set(), "diag_levels": set(), "diag_msgs": set(), "tau_max_after_stop": 0.0,
            "tau_finite": True, "torque_msgs_after_stop": 0}
    stopped = [False]

    def on_state(st):
        seen["phases"].add(f"{st.phase}/{st.phase_name}")

    def on_diag(d):
        lvl, msg = diag_summary(d)
        if lvl is not None:
            seen["diag_levels"].add(int(lvl))
            if lvl >= 1:
                seen["diag_msgs"].add(msg[:200])

    def on_cmd(c):
        for x in c.data:
            if not math.isfinite(x):
                seen["tau_finite"] = False
            elif stopped[0]:
                seen["tau_max_after_stop"] = max(seen["tau_max_after_stop"], abs(x))
        if stopped[0]:
            seen["torque_msgs_after_stop"] += 1

    if not wait_for(p, lambda: p.state.sample is not None and running(p.state.sample)
                    and p.wrench.age() < 0.2, a.timeout, "ready"):
        done(1, error="stack not running before the stop", last=fmt_state(p.state.sample))
    seen["phases"].clear()
    print("READY", flush=True)
    t0 = time.monotonic()
    how = None
    while time.monotonic() - t0 < a.timeout and how is None:
        p.poll(on_diag=on_diag, on_state=on_state, on_cmd=on_cmd)
        if p.wrench.age() > 0.05:  # several sim periods without a sample
            stopped[0] = True
        st = p.state.sample
        if stopped[0] and st is not None and p.state.age() < 1.0 and not running(st):
            how = f"state phase {st.phase}/{st.phase_name}"
        d = p.diag.sample
        lvl, msg = diag_summary(d)
        if stopped[0] and how is None and d is not None and p.diag.age() < 3.0 and lvl is not None and lvl >= 2:
            how = f"diagnostics level {lvl}: {msg[:200]}"
        time.sleep(0.005)
    # reaction measured from the last wrench sample that arrived
    reaction = None if how is None or p.wrench.t is None else time.monotonic() - p.wrench.t
    # observe a little longer: does the controller keep publishing while safe?
    c0, d0 = p.state.count, p.diag.count
    end = time.monotonic() + 2.5
    while time.monotonic() < end:
        p.poll(on_diag=on_diag, on_state=on_state, on_cmd=on_cmd)
        time.sleep(0.02)
    alive = p.state.count > c0 or p.diag.count > d0
    seen["state_msgs_last_2.5s"] = p.state.count - c0
    seen["diag_msgs_last_2.5s"] = p.diag.count - d0
    out = {k: sorted(v) if isinstance(v, set) else v for k, v in seen.items()}
    st = p.state.sample
    out.update(controller_publishing=alive, last=fmt_state(st), sim_stopped=stopped[0],
               measurement_age_s=None if st is None else st.measurement_age)
    if how:
        say(f"safe reaction {reaction:.3f} s after the last /wrench sample: {how}")
        done(0, safe=how, reaction_s=round(reaction, 3), **out)
    if not stopped[0]:
        done(1, safe=None, error="wrench kept arriving: the sim did not stop", **out)
    if alive:
        say("controller still publishing but shows no safe state")
        done(3, safe=None, **out)
    done(1, safe=None, error="controller silent", **out)


def phase_recover(p, a):
    t0 = time.monotonic()
    rearms = [0, 0.0]  # requests sent, time of the last one

    def ok():
        st = p.state.sample
        now = time.monotonic()
        if (a.rearm_topic and st is not None and not running(st) and p.wrench.age() < 0.5
                and now - rearms[1] > 2.0):
            # fresh data again but still in a safe state: re-arm explicitly (never a
            # silent resume), again every 2 s while refused
            w = p.writer(a.rearm_topic, m.Empty)
            if w.get_publication_matched_status().current_count > 0:
                w.write(m.Empty())
                rearms[0] += 1
                say(f"fresh data, phase {st.phase_name}: published {a.rearm_topic} (#{rearms[0]})")
            rearms[1] = now
        return converged_with_wrench(p, conv, a.force, a.wrench_tol)

    conv = Convergence(hold=a.hold, target=a.force)
    if not wait_for(p, ok, a.timeout, "recovery"):
        lvl, msg = diag_summary(p.diag.sample)
        done(1, error="no recovery", last=fmt_state(p.state.sample), rearm_sent=rearms[0],
             state_age_s=None if p.state.t is None else round(p.state.age(), 2),
             wrench_age_s=None if p.wrench.t is None else round(p.wrench.age(), 2),
             diagnostics=None if lvl is None else f"level {lvl}: {msg[:300]}",
             diagnostics_values=None if p.diag.sample is None else
             {kv.key: kv.value for st in p.diag.sample.status for kv in st.values[:40]})
    st = p.state.sample
    say(f"recovered: {fmt_state(st)}, |F| {wrench_force(p.wrench.sample):.3f} N")
    done(0, recovered_s=round(time.monotonic() - t0, 2), rearm_sent=rearms[0], lambda_=st.force,
         wrench_F=wrench_force(p.wrench.sample))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("phase", choices=["converge", "safe", "recover"])
    ap.add_argument("--force", type=float, default=15.0)
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--hold", type=float, default=1.0)
    ap.add_argument("--wrench-tol", type=float, default=0.75, help="N, |F| vs the force setpoint")
    ap.add_argument("--rearm-topic", default="", help="std_msgs/Empty topic that re-arms the controller")
    a = ap.parse_args()
    FINDINGS["phase"] = a.phase
    p = Peer()
    {"converge": phase_converge, "safe": phase_safe, "recover": phase_recover}[a.phase](p, a)


if __name__ == "__main__":
    main()
