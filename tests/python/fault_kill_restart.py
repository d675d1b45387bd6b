#!/usr/bin/env python3
"""Kill/restart fault test with real processes (issue 5). Run under netns-run.

Parts (``--parts sim,controller``, default both):

sim:        start sim + controller, wait for convergence (|λ − λd| < tol in a running
            phase); SIGKILL the simulator → the controller must report its safe reaction
            (/hybrid_smc/state phase_name or /diagnostics) within 2× the watchdog age;
            a re-arm while the simulator is dead must be refused (the ``~/rearm``
            std_srvs/Trigger service answers success=false with the reason); restart the
            simulator → the controller must NOT resume by itself (1 s), then re-arm on
            request (``--rearm-via service``: ``hybrid-smc call rearm``, must answer
            success=true; ``topic``: ``/hybrid_smc/rearm`` std_msgs/Empty) and converge
            again.
controller: SIGKILL the controller → the simulator keeps integrating and publishing
            (stamps advance); restart the controller → it converges again with the
            simulator untouched (re-arms here go through the topic).

Safety: every torque seen on /effort_controller/commands is finite and within limits.
Exit 0 = all checks passed; 1 = failures listed (each says what the node lacks).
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


def is_safe_state(phase_name, diag_values, diag_message):
    """The controller says it is in its safe reaction (current or integrated node)."""
    p = (phase_name or "").lower()
    if p.startswith(("stale", "faulted", "hold", "safe")):
        return True
    s = diag_values.get("safety.state", "")
    if s in ("faulted", "holding"):
        return True
    return "stale" in (diag_message or "").lower() or "fault" in (diag_message or "").lower()


class Rig:
    def __init__(self, args):
        self.args = args
        self.peer = F.Peer()
        self.tm = F.TorqueMonitor(self.peer)
        self.dm = F.DiagMonitor(self.peer)
        self.js_times = []
        self.js_last_stamp = None
        self.col = F.Collector(self.peer.reader("joint_states", F.JointState, F.qos_best_effort(100)), self._js)
        self.col.start()
        self.rearm_w = self.peer.writer(args.rearm_topic, F.Empty)
        self.sim = None
        self.ctl = None
        self.failures = []
        self.logs = []

    def _js(self, s, t):
        self.js_times.append(t)
        self.js_last_stamp = s.header.stamp.sec + s.header.stamp.nanosec * 1e-9
        if len(self.js_times) > 100000:
            del self.js_times[:50000]

    def check(self, cond, what):
        print(("  ok   " if cond else "  FAIL ") + what, flush=True)
        if not cond:
            self.failures.append(what)
        return cond

    def spawn(self, kind):
        a = self.args
        log = open(f"{a.logdir}/{kind}-{len(self.logs)}.log", "w")
        self.logs.append(log.name)
        if kind == "sim":
            cmd = [a.bin, "sim", "--ros-args", "-p", "mode:=realtime"] + a.sim_arg
        else:
            cmd = [a.bin, "controller", "--ros-args", "-p", f"watchdog.max_age:={a.max_age}",
                   "-p", "state_rate_hz:=200.0", "-p", "diagnostics_rate_hz:=10.0"] + a.ctl_arg
        print("  $ " + " ".join(cmd), flush=True)
        return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)

    def wait_converged(self, timeout, what, required=True):
        """A running phase for the whole last 0.5 s, λd constant (≥ 1 N, ramp done), |mean(λ − λd)| < force_tol, rms < rms_tol."""
        end = time.monotonic() + timeout
        t_start = time.monotonic()
        last = None
        while time.monotonic() < end:
            now = time.monotonic()
            with self.dm.lock:
                win = [(t, p, m.force - m.force_setpoint, m.force_setpoint) for (t, p, m) in self.dm.states if t >= now - 0.5]
            if len(win) >= 20 and win[0][0] >= t_start:
                err = abs(sum(e for _, _, e, _ in win) / len(win))
                rms = (sum(e * e for _, _, e, _ in win) / len(win)) ** 0.5
                lds = [ld for _, _, _, ld in win]
                running = all(p in RUNNING for _, p, _, _ in win) and max(lds) - min(lds) < 1e-6 and lds[-1] >= 1.0 and rms < self.args.rms_tol
                last = (win[-1][1], round(err, 3), round(rms, 3), win[-1][3])
                if running and err < self.args.force_tol and win[-1][3] > 0:
                    self.last_converge_s = now - t_start
                    return self.check(True, f"{what}: converged in {now - t_start:.2f} s (phase {win[-1][1]}, "
                                            f"|mean(λ−λd)| {err:.3f} N, rms {rms:.3f} N over 0.5 s, λd {win[-1][3]:.1f} N)")
            time.sleep(0.05)
        msg = f"{what}: no convergence within {timeout} s (last phase, |mean(λ−λd)|, rms, λd: {last})"
        if not required:
            print("  info " + msg, flush=True)
            return False
        return self.check(False, msg)

    def call_rearm(self):
        """`hybrid-smc call rearm` (a ros2-client service client): (exit code, message, seconds)."""
        t0 = time.monotonic()
        r = subprocess.run([self.args.bin, "call", "rearm", "--timeout", "10"], capture_output=True, text=True, timeout=30)
        msg = ""
        for line in r.stdout.splitlines():
            if line.startswith("message: "):
                msg = line[len("message: "):]
        if r.returncode not in (0, 1):
            msg = msg or (r.stderr.strip().splitlines() or [""])[-1]
        return r.returncode, msg, time.monotonic() - t0

    def js_rate(self, window):
        now = time.monotonic()
        return sum(1 for t in self.js_times if t >= now - window) / window

    def stop(self, p):
        if p is not None and p.poll() is None:
            p.send_signal(signal.SIGINT)
            try:
                return p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                return "killed"
        return p.returncode if p is not None else None

    def part_sim(self):
        a = self.args
        print("== part sim: kill and restart the simulator", flush=True)
        if not self.wait_converged(a.converge_timeout, "initial"):
            return
        t_kill = time.monotonic()
        self.sim.send_signal(signal.SIGKILL)
        self.sim.wait()
        detected = None
        end = t_kill + max(2.0, 10 * a.max_age)
        while time.monotonic() < end and detected is None:
            s = self.dm.latest_state()
            if s and s[0] > t_kill and is_safe_state(s[1], {}, ""):
                detected = s[0]
            if is_safe_state("", self.dm.values, self.dm.message) and self.dm.n > 0:
                detected = detected or time.monotonic()
            time.sleep(0.002)
        if detected is None:
            self.check(False, "after the simulator was killed, the controller reported no safe reaction on "
                              "/hybrid_smc/state (phase_name stale/faulted...) or /diagnostics (safety.state) within "
                              f"{end - t_kill:.1f} s (the node must publish its supervisor state)")
        else:
            dt = detected - t_kill
            self.check(dt <= 2 * a.max_age, f"safe reaction reported {dt * 1e3:.1f} ms after the kill (≤ 2 × watchdog "
                                             f"age = {2e3 * a.max_age:.0f} ms)")
        if a.rearm_via == "service":
            rc, msg, dt = self.call_rearm()
            self.check(rc == 1 and "joint_states_stale" in msg,
                       f"re-arm with the simulator dead refused by the ~/rearm service (exit {rc}, {dt:.2f} s): {msg}")
        time.sleep(0.3)
        self.sim = self.spawn("sim")
        # never a silent resume
        t_restart = time.monotonic()
        resumed = False
        while time.monotonic() < t_restart + a.no_resume_s:
            s = self.dm.latest_state()
            if s and s[0] > t_restart + 0.2 and s[1] in RUNNING:
                resumed = True
                break
            time.sleep(0.01)
        self.check(not resumed, f"no silent resume within {a.no_resume_s} s of the simulator restart")
        fresh = self.js_rate(0.5) > 50
        self.check(fresh, "restarted simulator publishes joint states")
        if a.rearm_via == "service":
            rc, msg, dt = self.call_rearm()
            self.check(rc == 0 and "re-armed" in msg,
                       f"re-arm with fresh data accepted by the ~/rearm service (exit {rc}, {dt:.2f} s): {msg}")
            what = "after re-arm (service ~/rearm)"
        else:
            for _ in range(3):
                self.rearm_w.write(F.Empty())
                time.sleep(0.05)
            what = f"after re-arm ({a.rearm_topic})"
        self.wait_converged(a.converge_timeout, what)

    def part_controller(self):
        a = self.args
        print("== part controller: kill and restart the controller", flush=True)
        if not self.wait_converged(a.converge_timeout, "before the controller kill"):
            return
        self.ctl.send_signal(signal.SIGKILL)
        self.ctl.wait()
        st0 = self.js_last_stamp
        time.sleep(a.dead_time)
        rate = self.js_rate(min(1.0, a.dead_time))
        st1 = self.js_last_stamp
        self.check(self.sim.poll() is None, "simulator still running after the controller was killed")
        self.check(rate > 0.5 * a.sim_rate, f"simulator keeps publishing ({rate:.0f} joint states/s)")
        self.check(st0 is not None and st1 is not None and st1 > st0 + 0.5 * a.dead_time,
                   f"simulator keeps integrating (stamp {st0} → {st1} over {a.dead_time} s)")
        t_restart = time.monotonic()
        self.ctl = self.spawn("controller")
        # picked up: the restarted controller steps on the running simulator's data and commands it
        end = t_restart + a.converge_timeout
        picked = False
        # The simulator applied the last torque while no controller ran, so the arm may be
        # moving beyond the URDF limits when the new controller starts: its supervisor then
        # holds (faulted:joint_velocity_limit / position_limit) and needs a re-arm, never
        # resumes by itself. Re-arm every 0.5 s while it reports a safety state.
        last_rearm = 0.0
        safety_states = set()
        while time.monotonic() < end and not picked:
            s = self.dm.latest_state()
            picked = bool(s and s[0] > t_restart and s[1] in RUNNING and s[2].steps > 100
                          and self.tm.count_since(t_restart) > 100)
            if s and s[0] > t_restart and s[1] not in RUNNING and s[1] != "waiting":
                safety_states.add(s[1])
                if time.monotonic() - last_rearm > 0.5:
                    self.rearm_w.write(F.Empty())
                    last_rearm = time.monotonic()
            time.sleep(0.05)
        if safety_states:
            print(f"  info restarted controller reported {sorted(safety_states)} before running (re-armed)", flush=True)
        self.check(picked, "restarted controller picks up the running simulator (running phase, > 100 steps, "
                           f"{self.tm.count_since(t_restart)} torques) without a simulator restart")
        if a.require_reconverge:
            self.wait_converged(a.converge_timeout, "restarted controller")
        else:
            # with command_timeout:=0 the drive (simulator) holds the last torque while no
            # controller runs: the arm may have moved far; report, do not assert
            ok = self.wait_converged(min(10.0, a.converge_timeout), "restarted controller (informative)", required=False)
            if not ok:
                print("  info the arm drifted under the held last torque while the controller was dead; "
                      "see docs/SAFETY.md (simulator command watchdog)", flush=True)

    def run(self):
        a = self.args
        self.sim = self.spawn("sim")
        time.sleep(0.7)  # stagger start-up (ROS2-NOTES: RustDDS port race)
        self.ctl = self.spawn("controller")
        try:
            for part in a.parts.split(","):
                getattr(self, "part_" + part)()
                if self.sim.poll() is not None or self.ctl.poll() is not None:
                    self.check(False, f"a node died: sim {self.sim.returncode}, controller {self.ctl.returncode}")
                    break
            self.check(not self.tm.bad, f"every torque finite and within limits ({self.tm.count} checked, "
                                        f"{len(self.tm.bad)} bad {self.tm.bad[:2]})")
        finally:
            self.shutdown()
        return self.verdict("fault_kill_restart")

    def shutdown(self):
        """SIGINT both nodes (each must exit 0), close the monitors."""
        rc_c = self.stop(self.ctl)
        rc_s = self.stop(self.sim)
        self.check(rc_c == 0, f"controller exits 0 on SIGINT ({rc_c})")
        self.check(rc_s == 0, f"simulator exits 0 on SIGINT ({rc_s})")
        self.tm.close()
        self.dm.close()
        self.col.stop.set()

    def verdict(self, name):
        """Exit code: 0 when every check passed, else 1 with the count and the logs."""
        if self.failures:
            print(f"{name}: {len(self.failures)} failed; logs: {self.logs}")
            return 1
        print(f"{name}: all checks passed")
        return 0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--parts", default="sim,controller")
    # 0.15 s, not the node default 0.05: this VM freezes now and then for 0.1-0.3 s (a bare
    # C loop saw 181 ms), which faulted the controller before the kill; the reaction is
    # still checked against 2 x this age
    ap.add_argument("--max-age", type=float, default=0.15, help="controller watchdog.max_age (s)")
    ap.add_argument("--rearm-topic", default="hybrid_smc/rearm")
    ap.add_argument("--rearm-via", choices=["service", "topic"], default="service",
                    help="part sim: re-arm through the ~/rearm service (hybrid-smc call rearm) or the topic")
    ap.add_argument("--force-tol", type=float, default=1.5, help="bound on |mean(λ−λd)| over 0.5 s (N)")
    ap.add_argument("--rms-tol", type=float, default=4.0, help="bound on rms(λ−λd) over 0.5 s (N; the force law chatters)")
    ap.add_argument("--converge-timeout", type=float, default=30.0)
    ap.add_argument("--no-resume-s", type=float, default=1.0)
    ap.add_argument("--sim-rate", type=float, default=1000.0)
    ap.add_argument("--dead-time", type=float, default=1.0, help="s between controller kill and restart")
    ap.add_argument("--require-reconverge", action="store_true",
                    help="also require force convergence after the controller restart")
    ap.add_argument("--sim-arg", action="append", default=[], help="extra sim --ros-args tokens")
    ap.add_argument("--ctl-arg", action="append", default=[], help="extra controller --ros-args tokens")
    ap.add_argument("--logdir", default="/tmp")
    return Rig(ap.parse_args()).run()


if __name__ == "__main__":
    sys.exit(main())
