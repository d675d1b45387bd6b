#!/usr/bin/env python3
"""A dead reliable command subscriber must not stall the torque stream (issue 11). Run
under netns-run.

Nodes: simulator + controller (1 kHz timer), this peer's reliable reader of
/effort_controller/commands (the "other reader", counting what arrives) and the
/diagnostics + /hybrid_smc/state monitor.

Parts (``--parts cyclone,sim``):

cyclone: a second Cyclone DDS process subscribes /effort_controller/commands reliably,
         takes a few samples, and is SIGKILLed (it never unregisters; its participant
         lease is Cyclone's default 10 s). For ``--observe`` seconds (default 12 s: past
         the 8.2 s at which RustDDS's 8192-sample window used to fill) the commands
         reaching this peer must keep ≥ 95 % of the control periods, no gap > 100 ms, the
         controller must stay running, report no failed publish and latch no fault.
sim:     the simulator (the drive, a RustDDS reliable subscriber that announced a 50 s
         lease) is SIGKILLed. The controller latches joint_states_stale (its joint states
         come from the sim) and its hold torque keeps reaching this peer at ≥ 95 % of the
         periods for ``--observe`` seconds; no limit fault, no failed publish.

Exit 0 = all checks passed; 1 = failures listed. With RUSTDDS_KEEP_LAST_REPLACE=0 (the
upstream writer) the cyclone part fails: the stream stops ~8 s after the kill.
"""
import argparse
import os
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fault_dds as F  # noqa: E402

from ros_msgs import RUNNING_PHASES as RUNNING  # noqa: E402

CHILD_FLAG = "--dead-reader-child"


def child_reader():
    """The subscriber that will be SIGKILLed: reliable, takes, says READY once."""
    peer = F.Peer()
    r = peer.reader("effort_controller/commands", F.Float64MultiArray, F.qos_reliable(10))
    said = False
    while True:
        for s in r.take(N=64):
            if not said and type(s).__name__ != "InvalidSample":
                print("READY", flush=True)
                said = True
        time.sleep(0.002)


class Rig:
    def __init__(self, a):
        self.a = a
        self.peer = F.Peer()
        self.tm = F.TorqueMonitor(self.peer)
        self.dm = F.DiagMonitor(self.peer)
        self.failures = []
        self.logs = []
        self.sim = self.ctl = None

    def check(self, cond, what):
        print(("  ok   " if cond else "  FAIL ") + what, flush=True)
        if not cond:
            self.failures.append(what)
        return cond

    def spawn(self, kind):
        a = self.a
        log = open(f"{a.logdir}/{kind}-{len(self.logs)}.log", "w")
        self.logs.append(log.name)
        if kind == "sim":
            cmd = [a.bin, "sim", "--ros-args", "-p", "mode:=realtime"]
        else:
            cmd = [a.bin, "controller", "--ros-args", "-p", "state_rate_hz:=100.0", "-p", "diagnostics_rate_hz:=5.0"]
        print("  $ " + " ".join(cmd), flush=True)
        return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)

    def wait_running(self, timeout):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            s = self.dm.latest_state()
            if s and s[1] in RUNNING and s[2].steps > 500 and self.tm.count > 500:
                return True
            time.sleep(0.05)
        return False

    def observe(self, what, t0, expect_running):
        """Counts the commands reaching this peer over --observe s from t0, and the
        controller's state, faults and failed publishes meanwhile."""
        a = self.a
        phases = set()
        end = t0 + a.observe
        steps = []
        while time.monotonic() < end:
            s = self.dm.latest_state()
            if s and s[0] >= t0:
                phases.add(s[1])
                steps.append(s[2].steps)
            time.sleep(0.02)
        time.sleep(0.3)  # in flight
        with self.tm.lock:
            times = [t for t in self.tm.times if t0 <= t < end]
        got = len(times)
        # the periods in which the controller had a torque to send: while running one per
        # new joint sample (its steps; a late sample is a period without a new command),
        # while faulted every period (the hold)
        stepped = steps[-1] - steps[0] if len(steps) >= 2 else 0
        all_running = bool(phases) and all(p in RUNNING for p in phases)
        want = stepped if expect_running and all_running and stepped > 0 else a.rate * a.observe
        gaps = [b - x for x, b in zip([t0] + times, times + [end])]
        max_gap = max(gaps) if gaps else a.observe
        if gaps:
            i = gaps.index(max_gap)
            at = ([t0] + times)[i] - t0
            print(f"  info {what}: longest gap starts {at:.2f} s after the kill", flush=True)
        self.check(got >= 0.95 * want, f"{what}: {got} commands reached the other reader in {a.observe:.0f} s "
                                       f"({100.0 * got / want:.1f} % of {want:.0f} periods with a torque to send; ≥ 95 %)")
        self.check(max_gap <= 0.1, f"{what}: longest gap between commands {max_gap * 1e3:.1f} ms (≤ 100 ms)")
        pf = self.dm.counter("command_publish_failures")
        self.check(pf == 0, f"{what}: /diagnostics command_publish_failures = {pf} (0: no publish failed)")
        limit = [p for p in phases if "limit" in p]
        self.check(not limit, f"{what}: no limit fault latched (phases seen: {sorted(phases)})")
        if expect_running:
            self.check(phases and all(p in RUNNING for p in phases), f"{what}: the controller stayed running (phases {sorted(phases)})")
        else:
            self.check("faulted:joint_states_stale" in phases,
                       f"{what}: the controller latched joint_states_stale (its data came from the killed sim; phases {sorted(phases)})")

    def part_cyclone(self):
        print("== part cyclone: SIGKILL a reliable Cyclone subscriber of the commands", flush=True)
        child = subprocess.Popen([sys.executable, os.path.abspath(__file__), CHILD_FLAG], stdout=subprocess.PIPE, text=True)
        line = ""
        end = time.monotonic() + 20
        while time.monotonic() < end and "READY" not in line:
            line = child.stdout.readline()
        if not self.check("READY" in line, "the Cyclone subscriber matched and received commands"):
            child.kill()
            return
        # let the joining participant's discovery settle first: it is not what this
        # part measures (on main e01e300 a joining Cyclone participant was seen to stall
        # both nodes ≈ 0.2 s; docs/SAFETY.md)
        join_phases = set()
        end_join = time.monotonic() + 3.0
        while time.monotonic() < end_join:
            s = self.dm.latest_state()
            if s:
                join_phases.add(s[1])
            time.sleep(0.02)
        print(f"  info phases while the subscriber joined: {sorted(join_phases)}", flush=True)
        t0 = time.monotonic()
        child.send_signal(signal.SIGKILL)
        child.wait()
        self.observe("after SIGKILL of the Cyclone subscriber", t0, True)

    def part_sim(self):
        print("== part sim: SIGKILL the simulator (the drive's reliable subscriber)", flush=True)
        t0 = time.monotonic()
        self.sim.send_signal(signal.SIGKILL)
        self.sim.wait()
        self.observe("after SIGKILL of the simulator", t0, False)

    def run(self):
        a = self.a
        self.sim = self.spawn("sim")
        time.sleep(0.7)  # stagger start-up (RustDDS port race)
        self.ctl = self.spawn("controller")
        try:
            if self.check(self.wait_running(30), "controller running, commands reaching this peer"):
                for part in a.parts.split(","):
                    getattr(self, "part_" + part)()
                    if self.ctl.poll() is not None:
                        self.check(False, f"the controller died: {self.ctl.returncode}")
                        break
            self.check(not self.tm.bad, f"every torque finite and within limits ({self.tm.count} checked)")
        finally:
            for p in (self.ctl, self.sim):
                if p is not None and p.poll() is None:
                    p.send_signal(signal.SIGINT)
                    try:
                        p.wait(timeout=10)
                    except subprocess.TimeoutExpired:
                        p.kill()
            self.tm.close()
            self.dm.close()
        if self.failures:
            print(f"dead_reader: {len(self.failures)} check(s) failed:")
            for f in self.failures:
                print("  - " + f)
            return 1
        print("dead_reader: all checks passed")
        return 0


def main():
    if CHILD_FLAG in sys.argv:
        child_reader()
        return 0
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", required=True)
    ap.add_argument("--logdir", required=True)
    ap.add_argument("--parts", default="cyclone,sim")
    ap.add_argument("--observe", type=float, default=12.0)
    ap.add_argument("--rate", type=float, default=1000.0, help="the controller's rate_hz")
    return Rig(ap.parse_args()).run()


if __name__ == "__main__":
    sys.exit(main())
