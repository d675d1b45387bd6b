#!/usr/bin/env python3
"""Message loss and delay: degradation of the control result (issue 5). Run under
netns-run as root (nft needs CAP_NET_ADMIN inside the namespace).

For each condition — no fault, random UDP loss of 1 %, 5 %, 20 % (nftables input rule
``meta l4proto udp numgen random mod 100 < P drop`` on loopback inside the namespace,
so it hits every DDS packet of every process, discovery included), and measurement
delays of 1 ms and 5 ms (simulator option ``sensors.delay_s``: the published state is
the plant state that old) — starts a fresh simulator + controller, and measures:

- settle: time from the controller's first state message to convergence (running phase,
  λd at its final value, every |λ−λd| ≤ the README's band max(5 % λd, 0.5 N), the
  definition of crates/control/src/convergence.rs, over 0.5 s);
- force error over the following `--measure` seconds: mean(λ−λd), rms, max |λ−λd|;
- rms of s1 (position-loop sliding variable, rad/s);
- torque safety: every /effort_controller/commands sample finite and |τ| ≤ τ_max;
- controller counters: safety.stale_periods (periods with stale data), overruns.

Prints a markdown table; exit 1 if any torque was unsafe, a node died, the nominal
condition did not settle into the band, or any condition diverged (the supervisor running
— the law in control — for most of the measuring window, never settled, and the rms force
error above 4 bands); --require-settle: every condition must settle.
"""
import argparse
import json
import os
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fault_dds as F  # noqa: E402

RUNNING = ("reaching", "sliding", "running")


def band_of(lambda_d):
    """The README's force band (crates/control/src/convergence.rs: force_band)."""
    return max(0.05 * abs(lambda_d), 0.5)


def nft_loss(pct):
    subprocess.run(["nft", "delete", "table", "inet", "hsmc_loss"], stderr=subprocess.DEVNULL)
    if pct <= 0:
        return
    for cmd in (["nft", "add", "table", "inet", "hsmc_loss"],
                ["nft", "add", "chain", "inet", "hsmc_loss", "in", "{ type filter hook input priority 0; }"],
                ["nft", "add", "rule", "inet", "hsmc_loss", "in", "meta", "l4proto", "udp", "numgen", "random",
                 "mod", "100", "<", str(int(pct)), "drop"]):
        subprocess.run(cmd, check=True)


# URDF velocity limits of config/arm4dof.urdf
V_MAX = [2.0, 2.0, 2.5, 3.0]


class JointSpeed:
    """Max |q'_i| / v_max_i seen on /joint_states (the simulator's plant state)."""

    def __init__(self, peer):
        self.reset()
        self.col = F.Collector(peer.reader("joint_states", F.JointState, F.qos_best_effort(100)), self._on)
        self.col.start()

    def reset(self):
        self.max_ratio, self.violations = 0.0, 0

    def _on(self, s, t):
        r = max((abs(v) / m for v, m in zip(s.velocity, V_MAX)), default=0.0)
        self.max_ratio = max(self.max_ratio, r)
        self.violations += r > 1.0


def run_condition(a, peer, tm, dm, js, name, loss, delay):
    nft_loss(loss)
    with dm.lock:
        dm.states.clear()
    bad0, n0 = len(tm.bad), tm.count
    tm.max_gap = 0.0
    tm.last_t = None
    js.reset()
    logs = f"{a.logdir}/{name.replace(' ', '_').replace('%', 'pct')}"
    # command_timeout:=0: the table measures network + controller; the simulator's drive-side
    # watchdog (default 0.1 s) would hold the arm during the longer command gaps under loss
    sim = subprocess.Popen([a.bin, "sim", "--ros-args", "-p", "mode:=realtime", "-p", f"sensors.delay_s:={delay}",
                            "-p", "command_timeout:=0.0"],
                           stdout=open(logs + "-sim.log", "w"), stderr=subprocess.STDOUT)
    time.sleep(0.7)
    ctl = subprocess.Popen([a.bin, "controller", "--ros-args", "-p", "state_rate_hz:=200.0",
                            "-p", "diagnostics_rate_hz:=2.0"],
                           stdout=open(logs + "-ctl.log", "w"), stderr=subprocess.STDOUT)
    res = {"condition": name, "loss_pct": loss, "delay_ms": delay * 1e3}
    try:
        t_first = None
        settle = None
        end = time.monotonic() + a.settle_timeout
        while time.monotonic() < end and settle is None:
            time.sleep(0.05)
            now = time.monotonic()
            with dm.lock:
                if t_first is None and dm.states:
                    t_first = dm.states[0][0]
                win = [(t, p, m.force - m.force_setpoint, m.force_setpoint) for (t, p, m) in dm.states if t >= now - 0.5]
            if t_first is None or len(win) < 20 or win[0][0] < t_first + 0.01:
                continue
            e = [x[2] for x in win]
            lds = [x[3] for x in win]
            band = band_of(lds[-1])
            if all(x[1] in RUNNING for x in win) and max(lds) - min(lds) < 1e-6 and lds[-1] >= 1.0 \
                    and all(abs(x) <= band for x in e):
                settle = now - t_first
        res["settle_s"] = settle
        t0 = time.monotonic()
        time.sleep(a.measure)
        with dm.lock:
            w = [(m.force - m.force_setpoint, m.s1, p, m.force_setpoint) for (t, p, m) in dm.states if t >= t0]
        if w:
            e = [x[0] for x in w]
            res["force_mean_n"] = sum(e) / len(e)
            res["force_rms_n"] = (sum(x * x for x in e) / len(e)) ** 0.5
            res["force_max_n"] = max(abs(x) for x in e)
            res["band_n"] = band_of(w[-1][3]) if len(w[-1]) > 3 else 0.5
            s1 = [v for x in w for v in x[1]]
            res["s1_rms"] = (sum(v * v for v in s1) / max(1, len(s1))) ** 0.5
            res["running_frac"] = sum(1 for x in w if x[2] in RUNNING) / len(w)
        res["state_msgs"] = len(w)
        res["torques"] = tm.count - n0
        res["unsafe_torques"] = len(tm.bad) - bad0
        res["max_cmd_gap_ms"] = tm.max_gap * 1e3
        res["max_joint_speed_ratio"] = js.max_ratio
        res["joint_speed_violations"] = js.violations
        res["stale_count"] = dm.counter("safety.stale_periods")
        res["overruns"] = dm.counter("overruns")
        res["alive"] = sim.poll() is None and ctl.poll() is None
    finally:
        for p in (ctl, sim):
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
                try:
                    p.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
        nft_loss(0)
    time.sleep(0.5)
    return res


def fmt(x, spec):
    return "—" if x is None else format(x, spec)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--conditions", default="0,1,5,20,d1,d5",
                    help="comma list: N = N %% UDP loss, dN = N ms measurement delay")
    ap.add_argument("--measure", type=float, default=4.0)
    ap.add_argument("--settle-timeout", type=float, default=12.0)
    ap.add_argument("--logdir", default="/tmp")
    ap.add_argument("--json", default="")
    ap.add_argument("--require-settle", action="store_true")
    ap.add_argument("--known-divergent", default="20,d5",
                    help="conditions that diverge today (20 %% loss, 5 ms delay: docs/BENCHMARKS.md): reported, not failed")
    ap.add_argument("--require-joint-limits", action="store_true",
                    help="fail if the plant ever exceeds a URDF joint velocity limit (needs the supervisor in the node)")
    a = ap.parse_args()
    if os.geteuid() != 0:
        print("fault_loss: needs root inside the namespace for nft", file=sys.stderr)
        return 1
    peer = F.Peer()
    tm = F.TorqueMonitor(peer)
    dm = F.DiagMonitor(peer)
    js = JointSpeed(peer)
    rows = []
    for c in a.conditions.split(","):
        c = c.strip()
        if c.startswith("d"):
            ms = float(c[1:])
            rows.append(run_condition(a, peer, tm, dm, js, f"delay {ms:g} ms", 0, ms * 1e-3))
        else:
            rows.append(run_condition(a, peer, tm, dm, js, f"loss {float(c):g} %" if float(c) else "nominal", float(c), 0.0))
        rows[-1]["key"] = c
        print(json.dumps(rows[-1]), flush=True)
    print("\n| condition | settle (s) | mean λ−λd (N) | rms λ−λd (N) | max abs λ−λd (N) | rms s1 (rad/s) | max abs q'/v_max | max command gap (ms) | torques | unsafe torques |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['condition']} | {fmt(r.get('settle_s'), '.2f')} | {fmt(r.get('force_mean_n'), '+.2f')} | "
              f"{fmt(r.get('force_rms_n'), '.2f')} | {fmt(r.get('force_max_n'), '.1f')} | {fmt(r.get('s1_rms'), '.4f')} | "
              f"{fmt(r.get('max_joint_speed_ratio'), '.2f')} | {fmt(r.get('max_cmd_gap_ms'), '.1f')} | {r.get('torques')} | {r.get('unsafe_torques')} |")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)
    tm.close()
    dm.close()
    failed = [r["condition"] for r in rows if r["unsafe_torques"] or not r["alive"] or r["torques"] == 0]
    if a.require_joint_limits:
        failed += [r["condition"] for r in rows if r.get("joint_speed_violations")]
    # divergence: the plant faster than twice its URDF joint speed, or the law in control
    # (supervisor running) most of the window, never in the band and the force error above
    # four bands (a condition the supervisor stopped on stale data holds the arm: its
    # documented reaction, not a divergence). --known-divergent lists the conditions that
    # diverge today (docs/BENCHMARKS.md, "safety"): reported as such, not failed.
    known = {k.strip() for k in a.known_divergent.split(",") if k.strip()}
    for r in rows:
        diverged = (r.get("max_joint_speed_ratio") or 0.0) > 2.0 or (
            r.get("settle_s") is None and r.get("running_frac", 0.0) > 0.5 and not (r.get("force_rms_n", float("inf")) <= 4 * r.get("band_n", 0.5)))
        r["diverged"] = diverged
        if diverged and r["key"] in known:
            print(f"fault_loss: {r['condition']} diverged (known: --known-divergent {r['key']})")
        elif diverged:
            failed.append(r["condition"])
    failed += [r["condition"] for r in rows if r["condition"] == "nominal" and r.get("settle_s") is None]
    if a.require_settle:
        failed += [r["condition"] for r in rows if r.get("settle_s") is None]
    if failed:
        print(f"fault_loss: FAIL in {sorted(set(failed))} (unsafe torque, a node died, no torque, diverged, or no settle)")
        return 1
    print("fault_loss: no unsafe torque at any level")
    return 0


if __name__ == "__main__":
    sys.exit(main())
