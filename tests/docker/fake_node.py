#!/usr/bin/env python3
"""A stand-in for the two Rust nodes, used ONLY to test the docker test harness itself
(tests/docker/compose.fake.yaml; `run.sh --fake`): same topics and types, trivial
dynamics. `sim` publishes /joint_states and /wrench (|F| follows the first torque
command); `controller` drives λ to λd with a first-order lag, publishes
/effort_controller/commands and /hybrid_smc/state, goes to phase stale when
/joint_states is older than 0.1 s and back to reaching/sliding when it is fresh again."""
import sys
import time

from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic

import hsmc_dds as m
from hsmc_peer import ROS_DEFAULT, SENSOR, Latest, domain_id

role = sys.argv[1]
dp = DomainParticipant(domain_id())
T = lambda n, t: Topic(dp, "rt" + n, t)
if role == "sim":
    js = DataWriter(dp, T("/joint_states", m.JointState), ROS_DEFAULT)
    wr = DataWriter(dp, T("/wrench", m.WrenchStamped), ROS_DEFAULT)
    cmd = Latest(DataReader(dp, T("/effort_controller/commands", m.Float64MultiArray), ROS_DEFAULT))
    f = 0.0
    while True:
        cmd.poll()
        if cmd.sample is not None and cmd.sample.data:
            f = cmd.sample.data[0]
        js.write(m.JointState(name=["j1", "j2", "j3", "j4"], position=[0.0] * 4, velocity=[0.0] * 4, effort=[0.0] * 4))
        wr.write(m.WrenchStamped(wrench=m.Wrench(force=m.Vector3(z=-f))))
        time.sleep(0.01)
else:
    cmdw = DataWriter(dp, T("/effort_controller/commands", m.Float64MultiArray), ROS_DEFAULT)
    stw = DataWriter(dp, T("/hybrid_smc/state", m.ControllerState), ROS_DEFAULT)
    js = Latest(DataReader(dp, T("/joint_states", m.JointState), SENSOR))
    fsp = Latest(DataReader(dp, T("/hybrid_smc/force_setpoint", m.Float64), ROS_DEFAULT))
    lam, ld, steps = 0.0, 10.0, 0
    while True:
        js.poll(); fsp.poll()
        if fsp.sample is not None:
            ld = fsp.sample.data
        fresh = js.age() < 0.1
        if fresh:
            lam += 0.05 * (ld - lam)
        phase = (2 if abs(ld - lam) < 0.1 else 1) if fresh else (3 if js.t is not None else 0)
        cmdw.write(m.Float64MultiArray(data=[lam if fresh else 0.0, 0.0, 0.0, 0.0]))
        s1 = [0.5 * (ld - lam) / max(ld, 1.0)] * 3 if fresh else [0.0] * 3
        steps += 1
        stw.write(m.ControllerState(phase=phase, phase_name=m.PHASE_NAMES[phase], s1=s1,
                                    force=lam, force_setpoint=ld, steps=steps))
        time.sleep(0.01)
