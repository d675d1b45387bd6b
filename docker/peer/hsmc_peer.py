"""A small Cyclone DDS peer for hybrid-smc: reads the nodes' topics, publishes
setpoints exactly as ``ros2 topic pub`` would (reliable, volatile, keep-last 10, on
``rt/<topic>`` with the ROS 2 DDS type name). Used by monitor.py and by the docker
compose test (tests/docker/)."""
import math
import os
import time

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader, InvalidSample
from cyclonedds.topic import Topic
from cyclonedds.util import duration

import hsmc_dds as m

# ros2 topic pub / rclpy default profile: reliable, volatile, keep-last 10
ROS_DEFAULT = Qos(Policy.Reliability.Reliable(duration(milliseconds=100)),
                  Policy.Durability.Volatile, Policy.History.KeepLast(10))
# a best-effort reader matches reliable and best-effort writers alike
SENSOR = Qos(Policy.Reliability.BestEffort, Policy.Durability.Volatile, Policy.History.KeepLast(10))


def domain_id():
    return int(os.environ.get("ROS_DOMAIN_ID", "0"))


class Latest:
    """Newest sample of one topic, with its arrival time (monotonic) and a count."""

    def __init__(self, reader):
        self.reader = reader
        self.sample = None
        self.t = None
        self.count = 0

    def poll(self, on_sample=None):
        for s in self.reader.take(64):
            if isinstance(s, InvalidSample):  # a writer went away (dispose/unregister)
                continue
            self.sample, self.t = s, time.monotonic()
            self.count += 1
            if on_sample:
                on_sample(s)

    def age(self):
        return math.inf if self.t is None else time.monotonic() - self.t


class Peer:
    def __init__(self, ns=""):
        self.dp = DomainParticipant(domain_id())
        t = lambda name, typ: Topic(self.dp, "rt" + ns + name, typ)
        self.state = Latest(DataReader(self.dp, t("/hybrid_smc/state", m.ControllerState), SENSOR))
        self.wrench = Latest(DataReader(self.dp, t("/wrench", m.WrenchStamped), SENSOR))
        self.joints = Latest(DataReader(self.dp, t("/joint_states", m.JointState), SENSOR))
        self.diag = Latest(DataReader(self.dp, t("/diagnostics", m.DiagnosticArray), SENSOR))
        self.cmd = Latest(DataReader(self.dp, t("/effort_controller/commands", m.Float64MultiArray), SENSOR))
        self.force_writer = DataWriter(self.dp, t("/hybrid_smc/force_setpoint", m.Float64), ROS_DEFAULT)
        self._ns = ns
        self._extra = {}

    def writer(self, name, typ, qos=ROS_DEFAULT):
        key = (name, typ)
        if key not in self._extra:
            self._extra[key] = DataWriter(self.dp, Topic(self.dp, "rt" + self._ns + name, typ), qos)
        return self._extra[key]

    def poll(self, on_diag=None, on_state=None, on_cmd=None):
        self.state.poll(on_state)
        self.wrench.poll()
        self.joints.poll()
        self.diag.poll(on_diag)
        self.cmd.poll(on_cmd)

    def publish_force(self, newtons, wait_match_s=10.0):
        """Publish /hybrid_smc/force_setpoint like `ros2 topic pub --once`: wait until a
        reader matched, then write. Returns the number of matched readers."""
        end = time.monotonic() + wait_match_s
        while self.force_writer.get_publication_matched_status().current_count == 0:
            if time.monotonic() > end:
                return 0
            time.sleep(0.05)
        self.force_writer.write(m.Float64(data=float(newtons)))
        return self.force_writer.get_publication_matched_status().current_count


def wrench_force(w):
    """|F| of a WrenchStamped: the contact force, whatever the sensor frame."""
    f = w.wrench.force
    return math.sqrt(f.x * f.x + f.y * f.y + f.z * f.z)


def running(st):
    """The controller is closing the loop (not waiting for data, not in a safe state)."""
    return st.phase_name in m.RUNNING_PHASES


def s1_max(st):
    return max((abs(x) for x in st.s1), default=math.nan)


def diag_summary(d):
    """(worst level, 'name: message; ...') of a DiagnosticArray."""
    if d is None or not d.status:
        return None, ""
    lvl = max(s.level for s in d.status)
    return lvl, "; ".join(f"{s.name}: {s.message}" for s in d.status)


def position_error(st):
    """|tool − setpoint| on the plane (x, y), m; None when the setpoint is NaN (joint space)."""
    sp, tp = st.position_setpoint, st.tool_position
    if not (math.isfinite(sp.x) and math.isfinite(sp.y)):
        return None
    return math.hypot(tp.x - sp.x, tp.y - sp.y)


class Convergence:
    """Converged = phase reaching/sliding, |λ − λd| < max(rel·λd, abs_n) (issue 3's force
    band), the tool within pos_tol of the position setpoint (when there is one) and
    max|s1_i| < s1_tol, all continuously for `hold` seconds (wall clock). s1_tol is looser
    than issue 3's 1e-2 settle bound: in real time on a loaded machine, sensor noise lifts
    max|s1| just over 1e-2 now and then while force and position stay put."""

    def __init__(self, s1_tol=5e-2, rel=0.05, abs_n=0.5, pos_tol=0.01, hold=1.0, target=None):
        self.s1_tol, self.rel, self.abs_n, self.pos_tol = s1_tol, rel, abs_n, pos_tol
        self.hold, self.target = hold, target
        self.since = None

    def force_tol(self, ld):
        return max(self.rel * abs(ld), self.abs_n)

    def ok(self, st):
        ld = st.force_setpoint if self.target is None else self.target
        if self.target is not None and abs(st.force_setpoint - self.target) > 1e-6 * max(1.0, abs(self.target)):
            return False  # the controller has not taken the new setpoint (yet)
        pe = position_error(st)
        return (running(st) and s1_max(st) < self.s1_tol
                and abs(st.force - ld) < self.force_tol(ld)
                and (pe is None or pe < self.pos_tol))

    def update(self, st, now=None):
        now = time.monotonic() if now is None else now
        if st is not None and self.ok(st):
            if self.since is None:
                self.since = now
            return now - self.since >= self.hold
        self.since = None
        return False
