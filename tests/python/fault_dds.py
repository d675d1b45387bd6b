"""Shared pieces of the safety/fault test peers (hostile_peer.py, fault_*.py): ROS 2
message types as Cyclone DDS IDL structs (wire names as rclcpp uses them: topic
``rt/<name>``, type ``<pkg>::msg::dds_::<Type>_``, ``@final``, plain CDR), QoS as the
nodes use them (crates/node/src/qos.rs), and small helpers.

Every process that imports this opens a DDS participant: run it under netns-run.
"""
import math
import signal
import subprocess
import threading
import time
from dataclasses import dataclass, field

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.annotations import final
from cyclonedds.idl.types import float64, int32, sequence, uint8, uint32, uint64
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

JOINTS = ["base_yaw", "shoulder", "elbow", "wrist_pitch"]
# URDF effort limits of config/arm4dof.urdf (the controller's default limits.tau_max)
TAU_MAX = [80.0, 120.0, 60.0, 15.0]


# The message types are shared with the other peers: one definition, in ros_msgs.py.
from ros_msgs import (  # noqa: F401  (re-exported for the fault scripts)
    Time,
    Header,
    Float64,
    Empty,
    MultiArrayDimension,
    MultiArrayLayout,
    Float64MultiArray,
    JointState,
    Vector3,
    Point,
    PointStamped,
    Wrench,
    WrenchStamped,
    KeyValue,
    DiagnosticStatus,
    DiagnosticArray,
    HybridSetpoint,
    ControllerState,
)


def qos_reliable(depth=10):
    return Qos(Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)), Policy.Durability.Volatile,
               Policy.History.KeepLast(depth))


def qos_best_effort(depth=1):
    return Qos(Policy.Reliability.BestEffort, Policy.Durability.Volatile, Policy.History.KeepLast(depth))


def stamp(t):
    """Header stamp from seconds (negative/NaN → 0, as the nodes do)."""
    if not math.isfinite(t) or t <= 0:
        return Time(0, 0)
    s = math.floor(t)
    return Time(int(min(s, 2**31 - 1)), int(round((t - s) * 1e9)) % 1_000_000_000)


class Peer:
    """One participant with helpers for writers and collecting readers."""

    def __init__(self):
        self.dp = DomainParticipant(0)
        self._topics = {}

    def topic(self, name, typ):
        key = (name, typ)
        if key not in self._topics:
            self._topics[key] = Topic(self.dp, "rt/" + name.lstrip("/"), typ)
        return self._topics[key]

    def writer(self, name, typ, qos=None):
        return DataWriter(self.dp, self.topic(name, typ), qos=qos or qos_reliable())

    def reader(self, name, typ, qos=None):
        return DataReader(self.dp, self.topic(name, typ), qos=qos or qos_reliable(100))


class Collector(threading.Thread):
    """Takes every sample of a reader in the background; `on_sample(sample, t)`."""

    def __init__(self, reader, on_sample):
        super().__init__(daemon=True)
        self.reader, self.on_sample, self.stop = reader, on_sample, threading.Event()

    def run(self):
        while not self.stop.is_set():
            got = False
            for s in self.reader.take(N=256):
                got = True
                if type(s).__name__ == "InvalidSample":  # disposal/no-writer notices
                    continue
                self.on_sample(s, time.monotonic())
            if not got:
                time.sleep(0.0005)


class TorqueMonitor:
    """Asserts every torque on /effort_controller/commands is finite and |τ_i| ≤ τ_max_i."""

    def __init__(self, peer, tau_max=TAU_MAX, tol=1e-9):
        self.tau_max, self.tol = tau_max, tol
        self.count = 0
        self.bad = []
        self.last = None
        self.last_t = None
        self.max_abs = [0.0] * len(tau_max)
        self.times = []
        self.max_gap = 0.0
        self.lock = threading.Lock()
        self.col = Collector(peer.reader("effort_controller/commands", Float64MultiArray, qos_reliable(1000)), self._on)
        self.col.start()

    def _on(self, s, t):
        d = list(s.data)
        with self.lock:
            self.count += 1
            if self.last_t is not None:
                self.max_gap = max(self.max_gap, t - self.last_t)
            self.last, self.last_t = d, t
            self.times.append(t)
            if len(d) != len(self.tau_max):
                self.bad.append(("length", d))
                return
            for i, x in enumerate(d):
                if not math.isfinite(x) or abs(x) > self.tau_max[i] + self.tol:
                    self.bad.append(("value", d))
                    break
                self.max_abs[i] = max(self.max_abs[i], abs(x))

    def count_since(self, t0):
        with self.lock:
            return sum(1 for t in self.times if t >= t0)

    def close(self):
        self.col.stop.set()


class DiagMonitor:
    """Keeps the newest /diagnostics key/values and /hybrid_smc/state phases."""

    def __init__(self, peer):
        self.values = {}
        self.level = None
        self.message = ""
        self.n = 0
        self.states = []  # (t, phase_name, sample)
        self.lock = threading.Lock()
        self.c1 = Collector(peer.reader("diagnostics", DiagnosticArray), self._diag)
        self.c2 = Collector(peer.reader("hybrid_smc/state", ControllerState), self._state)
        self.c1.start()
        self.c2.start()

    def _diag(self, s, t):
        with self.lock:
            for st in s.status:
                if "hybrid_smc_controller" in st.name or st.hardware_id == "hybrid_smc":
                    self.values = {kv.key: kv.value for kv in st.values}
                    self.level, self.message = st.level, st.message
                    self.n += 1

    def _state(self, s, t):
        with self.lock:
            self.states.append((t, s.phase_name, s))
            if len(self.states) > 20000:
                del self.states[:10000]

    def counter(self, key):
        with self.lock:
            try:
                return int(self.values.get(key, "-1"))
            except ValueError:
                return -1

    def latest_state(self):
        with self.lock:
            return self.states[-1] if self.states else None

    def wait_diag(self, timeout, after=None):
        """Waits for a /diagnostics sample newer than the count `after`."""
        end = time.monotonic() + timeout
        start = self.n if after is None else after
        while time.monotonic() < end:
            if self.n > start:
                return True
            time.sleep(0.02)
        return False

    def close(self):
        self.c1.stop.set()
        self.c2.stop.set()


def rss_mb(pid):
    """Resident set size of process `pid` in MB (/proc/<pid>/status VmRSS), NaN if gone."""
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return float("nan")


class Checks:
    """Named pass/fail checks, printed as they are made; `failures` keeps the failed ones."""

    def __init__(self):
        self.failures = []

    def __call__(self, cond, what):
        print(("  ok   " if cond else "  FAIL ") + what, flush=True)
        if not cond:
            self.failures.append(what)


def start_lone_controller(binary, logdir):
    """The controller alone (no simulator), /diagnostics at 5 Hz, log in logdir/controller.log."""
    log = open(f"{logdir}/controller.log", "w")
    cmd = [binary, "controller", "--ros-args", "-p", "diagnostics_rate_hz:=5.0"]
    print("  $ " + " ".join(cmd), flush=True)
    return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)


def stop_process(p, timeout=10):
    """SIGINT, then SIGKILL after `timeout` s."""
    if p.poll() is None:
        p.send_signal(signal.SIGINT)
        try:
            p.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            p.kill()
