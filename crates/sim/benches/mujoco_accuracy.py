#!/usr/bin/env python3
"""MuJoCo at equal accuracy: the companion of `cargo bench -p sim --bench sim`.

    /tmp/mjvenv/bin/python crates/sim/benches/mujoco_accuracy.py [--anchors DIR] [--ref DIR]

Same scenario as shared/reference/dyn/mujoco_plane_trajectory.json: arm4 (anchors'
arm4.xml, frictionless tip sphere on the plane z = 0.04 so that tool0 sits at 0.05 m),
constant torques meta.tau_constant, joint damping 1 N*m*s/rad, q0 at rest.

For each MuJoCo integrator and a fixed constraint softness (default solref (0.02, 1),
and the stiff (2e-4, 1) that is valid for dt <= 0.1 ms), find the largest dt whose 2 s
trajectory (q every 10 ms) stays within 1e-6 rad of MuJoCo's own much finer run
(RK4, dt = 1e-6 s, same softness), then time mj_step at that dt: simulated seconds per
wall second. Prints a table; the Rust bench prints the same figures for the sim crate.
"""
import argparse
import json
import os
import time

import mujoco
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ap = argparse.ArgumentParser()
ap.add_argument("--anchors", default=os.path.join(HERE, "..", "..", "..", "..", "shared", "tools", "anchors"))
ap.add_argument("--ref", default=os.path.join(HERE, "..", "..", "..", "..", "shared", "reference", "dyn"))
ap.add_argument("--t-end", type=float, default=2.0)
args = ap.parse_args()

meta = json.load(open(os.path.join(args.ref, "mujoco_plane_trajectory.json")))["meta"]
TAU = np.array(meta["tau_constant"])
Q0 = np.array(meta["q0"])
T_END = args.t_end
SAMPLE = 0.01
TOL = 1e-6


def make(dt, integrator, solref):
    m = mujoco.MjModel.from_xml_path(os.path.join(args.anchors, "arm4.xml"))
    m.dof_damping[:4] = meta["joint_damping"]
    m.opt.timestep = dt
    m.opt.integrator = integrator
    m.geom_solref[:] = np.array(solref)
    d = mujoco.MjData(m)
    return m, d


def reset(m, d):
    mujoco.mj_resetData(m, d)
    d.qpos[:4] = Q0
    d.ctrl[:] = TAU
    mujoco.mj_forward(m, d)


def trajectory(dt, integrator, solref):
    m, d = make(dt, integrator, solref)
    reset(m, d)
    per = int(round(SAMPLE / dt))
    out = []
    for _ in range(int(round(T_END / SAMPLE))):
        mujoco.mj_step(m, d, nstep=per)
        if not np.all(np.isfinite(d.qpos)):
            return None
        out.append(d.qpos[:4].copy())
    return np.array(out)


def rate(dt, integrator, solref, t=2.0, repeats=3):
    m, d = make(dt, integrator, solref)
    n = int(round(t / dt))
    best = np.inf
    for _ in range(repeats):
        reset(m, d)
        t0 = time.perf_counter()
        mujoco.mj_step(m, d, nstep=n)
        best = min(best, time.perf_counter() - t0)
    return t / best, n / best


INTS = [("Euler", mujoco.mjtIntegrator.mjINT_EULER), ("RK4", mujoco.mjtIntegrator.mjINT_RK4),
        ("implicitfast", mujoco.mjtIntegrator.mjINT_IMPLICITFAST)]
DTS = [1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5, 5e-6, 2e-6]
print(f"MuJoCo {mujoco.__version__}: largest dt within {TOL:g} rad of its own RK4 dt=1e-6 run over {T_END} s")
for solref in [(0.02, 1.0), (2e-4, 1.0)]:
    ref = trajectory(1e-6, mujoco.mjtIntegrator.mjINT_RK4, solref)
    for name, integ in INTS:
        best = None
        errs = []
        for dt in DTS:
            if solref[0] < 2 * dt:
                continue
            tr = trajectory(dt, integ, solref)
            e = np.inf if tr is None else float(np.abs(tr - ref).max())
            errs.append(f"{dt:.0e}:{e:.1e}")
            if e <= TOL:
                best = dt
                break
        if best is None:
            print(f"  solref {solref}  {name:12s}: none of dt >= {DTS[-1]:.0e} within {TOL:g} rad ({' '.join(errs)})")
            continue
        sps, steps = rate(best, integ, solref)
        print(f"  solref {solref}  {name:12s}: dt {best:.0e} s -> {sps:8.3f} simulated s per wall s "
              f"({steps:,.0f} steps/s)   [{' '.join(errs)}]")
# the anchor's raw figure for the record: Euler, 0.1 ms, stiff solref
sps, steps = rate(1e-4, mujoco.mjtIntegrator.mjINT_EULER, (2e-4, 1.0), t=10.0)
print(f"  Euler dt 1e-4 (anchor setting), 10 s: {steps:,.0f} steps/s = {sps:.1f} simulated s per wall s")
