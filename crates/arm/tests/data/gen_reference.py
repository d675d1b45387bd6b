#!/usr/bin/env python3
"""Pinocchio reference values for the real arm descriptions in config/robots/ (issue 14).

The oracle of crates/arm/tests/pinocchio_robots.rs. Nothing here uses the project's code:
Pinocchio loads the FULL URDF (fingers and all), `buildReducedModel` locks every joint off
the chain from the root to the tool frame at its configured position (default 0), and the
reduced model is evaluated at seeded random states.

Regenerate (from the repository root; versions used for the committed files in each
JSON's `meta`: pin 4.1.0, numpy 2.4.6, Python 3.11.7):

    python3 -m venv /tmp/erd-venv
    /tmp/erd-venv/bin/pip install pin==4.1.0 example-robot-data==6.0.0
    /tmp/erd-venv/bin/python crates/arm/tests/data/gen_reference.py

It writes crates/arm/tests/data/pinocchio_<case>.json. Per sample: q, v, a (our joint
coordinates: one angle per revolute/continuous joint — Pinocchio's continuous joints take
(cos, sin), converted here), M (full, symmetric), nle = C(q,v)v + g(q), g, tau_rnea = M a +
nle, ddq_aba (forward dynamics for tau_in), tool position and rotation (world), the 6×n
frame Jacobian in LOCAL_WORLD_ALIGNED (rows 0..3 linear, 3..6 angular), the drift
J'(q,v)v at q'' = 0 (classical acceleration: linear, then angular), J' (6×n,
getFrameJacobianTimeVariation), the Coriolis matrix C(q,v) (computeCoriolisMatrix) and the
world positions of extra frames (e.g. the locked fingers). Gravity (0, 0, −9.81), SI units.
"""
import hashlib
import json
import math
import os
import platform
import sys

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", "..", "..", ".."))
N_SAMPLES = 25

# name, URDF (repo-relative), tool frame, locked positions of off-chain joints (others 0),
# extra frames whose world position is recorded.
CASES = [
    # Panda with its hand: the fingers (panda_finger_joint2 mimics joint1) are locked
    # 2 cm open; their links are lumped into panda_link7's body.
    ("panda", "config/robots/panda/panda.urdf", "panda_hand_tcp",
     {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02},
     ["panda_leftfinger", "panda_rightfinger", "panda_link8"]),
    # The same description cut at link 5: joints 6 and 7 (after the tool) are locked at
    # non-zero angles as well — a large lumped subtree.
    ("panda_link5", "config/robots/panda/panda.urdf", "panda_link5",
     {"panda_joint6": 1.2, "panda_joint7": -0.4, "panda_finger_joint1": 0.01, "panda_finger_joint2": 0.01},
     ["panda_hand_tcp", "panda_leftfinger"]),
    # Kinova Jaco2 (j2s6s200): continuous joints 1, 4 and 6; fixed fingers.
    ("kinova", "config/robots/kinova/kinova.urdf", "j2s6s200_end_effector", {}, ["j2s6s200_link_finger_tip_1"]),
    # UR5: a `world` root link and fixed base joints.
    ("ur5", "config/robots/ur5/ur5_robot.urdf", "tool0", {}, ["ee_link"]),
]


def sha256(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def to_pin_q(model, angles):
    """Our coordinates (one per joint) -> Pinocchio configuration (cos, sin for continuous)."""
    q = []
    for j in range(1, model.njoints):
        x = angles[model.joints[j].idx_v]
        if model.joints[j].nq == 2:
            q += [math.cos(x), math.sin(x)]
        else:
            q.append(x)
    return np.array(q)


def build_case(name, urdf_rel, tool, locked_cfg, extra_frames, seed):
    urdf = os.path.join(ROOT, urdf_rel)
    full = pin.buildModelFromUrdf(urdf)  # mimic=False: a mimic joint is a joint of its own
    fid = full.getFrameId(tool)
    assert fid < full.nframes, f"no frame {tool}"
    chain = set(full.supports[full.frames[fid].parentJoint])
    q_ref = pin.neutral(full)
    lock_ids, locked = [], {}
    for j in range(1, full.njoints):
        if j in chain:
            continue
        val = locked_cfg.get(full.names[j], 0.0)
        jm = full.joints[j]
        if jm.nq == 2:
            q_ref[jm.idx_q:jm.idx_q + 2] = [math.cos(val), math.sin(val)]
        else:
            q_ref[jm.idx_q] = val
        lock_ids.append(j)
        locked[full.names[j]] = val
    unknown = set(locked_cfg) - set(locked)
    assert not unknown, f"configured locks not off-chain: {unknown}"
    model = pin.buildReducedModel(full, lock_ids, q_ref)
    data = model.createData()
    n = model.nv
    names = [model.names[j] for j in range(1, model.njoints)]
    continuous = [model.joints[j].nq == 2 for j in range(1, model.njoints)]
    assert all(model.joints[j].nv == 1 for j in range(1, model.njoints))
    tid = model.getFrameId(tool)
    extra_ids = [model.getFrameId(f) for f in extra_frames]
    lower = [float(model.lowerPositionLimit[model.joints[j].idx_q]) for j in range(1, model.njoints)]
    upper = [float(model.upperPositionLimit[model.joints[j].idx_q]) for j in range(1, model.njoints)]

    rng = np.random.default_rng(seed)
    samples = []
    for k in range(N_SAMPLES):
        ang = np.zeros(n)
        for i in range(n):
            if continuous[i]:
                ang[i] = rng.uniform(-math.pi, math.pi)
            else:
                ang[i] = rng.uniform(lower[i], upper[i])
        v = rng.uniform(-2.0, 2.0, n)
        a = rng.uniform(-3.0, 3.0, n)
        tau_in = rng.uniform(-5.0, 5.0, n)
        q = to_pin_q(model, ang)
        pin.computeAllTerms(model, data, q, v)
        M = np.array(data.M)
        M = np.triu(M) + np.triu(M, 1).T
        nle = np.array(data.nle)
        g = np.array(pin.computeGeneralizedGravity(model, data, q))
        tau = np.array(pin.rnea(model, data, q, v, a))
        ddq = np.array(pin.aba(model, data, q, v, tau_in))
        pin.forwardKinematics(model, data, q, v, np.zeros(n))
        pin.updateFramePlacements(model, data)
        pos = np.array(data.oMf[tid].translation)
        rot = np.array(data.oMf[tid].rotation)
        acc = pin.getFrameClassicalAcceleration(model, data, tid, pin.LOCAL_WORLD_ALIGNED)
        drift = np.concatenate([acc.linear, acc.angular])
        extra = {f: np.array(data.oMf[i].translation).tolist() for f, i in zip(extra_frames, extra_ids)}
        pin.computeJointJacobians(model, data, q)
        J = np.array(pin.getFrameJacobian(model, data, tid, pin.LOCAL_WORLD_ALIGNED))
        pin.computeJointJacobiansTimeVariation(model, data, q, v)
        dJ = np.array(pin.getFrameJacobianTimeVariation(model, data, tid, pin.LOCAL_WORLD_ALIGNED))
        C = np.array(pin.computeCoriolisMatrix(model, data, q, v))
        samples.append({
            "id": k, "q": ang.tolist(), "v": v.tolist(), "a": a.tolist(), "tau_in": tau_in.tolist(),
            "M": M.tolist(), "nle": nle.tolist(), "g": g.tolist(), "tau_rnea": tau.tolist(),
            "ddq_aba": ddq.tolist(), "tool_pos": pos.tolist(), "tool_rot": rot.tolist(),
            "jac": J.tolist(), "drift": drift.tolist(), "jac_dot": dJ.tolist(), "coriolis": C.tolist(),
            "frames": extra,
        })
    meta = {
        "case": name,
        "urdf": urdf_rel,
        "urdf_sha256": sha256(urdf),
        "tool_frame": tool,
        "locked": locked,
        "joint_names": names,
        "continuous": continuous,
        "joint_lower": lower,
        "joint_upper": upper,
        "effort_limit": [float(x) for x in model.effortLimit],
        "velocity_limit": [float(x) for x in model.velocityLimit],
        "damping": [float(x) for x in model.damping],
        "friction": [float(x) for x in model.friction],
        "gravity": [float(x) for x in model.gravity.linear],
        "seed": seed,
        "generator": "crates/arm/tests/data/gen_reference.py",
        "pinocchio": pin.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
        "reduction": "pinocchio.buildModelFromUrdf(full URDF, mimic=False) + buildReducedModel(off-chain joints at 'locked')",
    }
    return {"meta": meta, "samples": samples}


def main():
    for k, (name, urdf, tool, locked, extra) in enumerate(CASES):
        out = build_case(name, urdf, tool, locked, extra, seed=1400 + k)
        path = os.path.join(HERE, f"pinocchio_{name}.json")
        with open(path, "w") as f:
            json.dump(out, f, indent=None, separators=(",", ":"))
            f.write("\n")
        print(f"wrote {os.path.relpath(path, ROOT)}: {len(out['samples'])} samples, n = {len(out['meta']['joint_names'])}, "
              f"locked {out['meta']['locked']}", file=sys.stderr)


if __name__ == "__main__":
    main()
