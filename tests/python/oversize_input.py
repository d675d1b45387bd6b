#!/usr/bin/env python3
"""8 MB samples on every input of the controller (issue 11). Run under netns-run.

Starts the controller alone, measures its quiet RSS (/proc/<pid>/status VmRSS), then
publishes ``--count`` samples of ``--size`` bytes (default 3 × 8 MB) on every input:
/joint_states (a JointState with 1 M positions), /wrench (a frame id of 8 MB),
/hybrid_smc/position_setpoint and /hybrid_smc/setpoint (8 MB frame ids),
/hybrid_smc/joint_setpoint (1 M values), and /hybrid_smc/force_setpoint and
/hybrid_smc/rearm with a type of the same name carrying 8 MB (a raw peer can announce
any size). Passes when every input's ``rejected.<input>_oversize`` counter in
/diagnostics is ≥ 1, the controller stays up, its RSS never rises more than
``--peak-mb`` above quiet during the attack and is back within ``--settle-mb`` (10 MB)
of quiet afterwards. With RUSTDDS_MAX_SAMPLE_BYTES=0 (no limits, upstream) it fails.
"""
import argparse
import os
import sys
import time
from dataclasses import dataclass, field

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fault_dds as F  # noqa: E402

from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl.annotations import final  # noqa: E402
from cyclonedds.idl.types import sequence, uint8  # noqa: E402


@final
@dataclass
class BigFloat64(IdlStruct, typename="std_msgs::msg::dds_::Float64_"):
    blob: sequence[uint8] = field(default_factory=list)


@final
@dataclass
class BigEmpty(IdlStruct, typename="std_msgs::msg::dds_::Empty_"):
    blob: sequence[uint8] = field(default_factory=list)



def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", required=True)
    ap.add_argument("--logdir", required=True)
    ap.add_argument("--size", type=int, default=8_000_000)
    ap.add_argument("--count", type=int, default=3)
    ap.add_argument("--settle-mb", type=float, default=10.0)
    ap.add_argument("--peak-mb", type=float, default=40.0)
    a = ap.parse_args()

    check = F.Checks()
    ctl = F.start_lone_controller(a.bin, a.logdir)
    peer = F.Peer()
    dm = F.DiagMonitor(peer)
    big_f = F.Peer()  # the shadow types in their own participant
    try:
        n_d = a.size // 8
        frame = "x" * a.size
        H = lambda: F.Header(stamp=F.Time(1, 0), frame_id=frame)  # noqa: E731
        inputs = [
            ("joint_states", lambda: (peer.writer("joint_states", F.JointState),
                                      F.JointState(header=F.Header(stamp=F.Time(1, 0), frame_id=""), name=[], position=[0.0] * n_d, velocity=[], effort=[]))),
            ("wrench", lambda: (peer.writer("wrench", F.WrenchStamped), F.WrenchStamped(header=H()))),
            ("position_setpoint", lambda: (peer.writer("hybrid_smc/position_setpoint", F.PointStamped), F.PointStamped(header=H()))),
            ("setpoint", lambda: (peer.writer("hybrid_smc/setpoint", F.HybridSetpoint), F.HybridSetpoint(header=H()))),
            ("joint_setpoint", lambda: (peer.writer("hybrid_smc/joint_setpoint", F.Float64MultiArray), F.Float64MultiArray(data=[0.0] * n_d))),
            ("force_setpoint", lambda: (big_f.writer("hybrid_smc/force_setpoint", BigFloat64), BigFloat64(blob=[0] * a.size))),
            ("rearm", lambda: (big_f.writer("hybrid_smc/rearm", BigEmpty), BigEmpty(blob=[0] * a.size))),
        ]
        writers = [(k, *mk()) for k, mk in inputs]
        # quiet: diagnostics flowing, RSS settled
        ok = dm.wait_diag(20)
        check(ok, "controller publishes /diagnostics")
        time.sleep(3.0)
        quiet = F.rss_mb(ctl.pid)
        print(f"  info quiet RSS {quiet:.1f} MB", flush=True)
        peak = quiet
        t0 = time.monotonic()
        for i in range(a.count):
            for k, w, msg in writers:
                w.write(msg)
                peak = max(peak, F.rss_mb(ctl.pid))
                time.sleep(0.1)
        # let the transfers finish (reliable writers repair), sampling the peak
        end = time.monotonic() + 6.0
        while time.monotonic() < end:
            peak = max(peak, F.rss_mb(ctl.pid))
            time.sleep(0.05)
        attack_s = time.monotonic() - t0
        del writers
        time.sleep(2.0)
        dm.wait_diag(5)
        after = F.rss_mb(ctl.pid)
        check(ctl.poll() is None, "controller still running")
        print(f"  info RSS quiet {quiet:.1f} MB, peak {peak:.1f} MB during {attack_s:.1f} s of attack, after {after:.1f} MB", flush=True)
        check(peak - quiet <= a.peak_mb, f"RSS peak {peak:.1f} MB ≤ quiet {quiet:.1f} + {a.peak_mb:.0f} MB during the attack")
        check(after - quiet <= a.settle_mb, f"RSS after {after:.1f} MB within {a.settle_mb:.0f} MB of quiet {quiet:.1f} MB")
        for k, _ in inputs:
            v = dm.counter(f"rejected.{k}_oversize")
            check(v >= 1, f"/diagnostics rejected.{k}_oversize = {v} (≥ 1: refused and counted)")
        print(f"  info rejected_oversize total {dm.counter('rejected_oversize')}", flush=True)
    finally:
        F.stop_process(ctl)
        dm.close()
    if check.failures:
        print(f"oversize_input: {len(check.failures)} check(s) failed")
        return 1
    print("oversize_input: all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
