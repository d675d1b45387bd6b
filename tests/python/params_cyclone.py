#!/usr/bin/env python3
"""The nodes' rcl_interfaces parameter services in rmw_cyclonedds' request layout
(tests/e2e/params_cyclone.sh; run under netns-run): what ``ros2 param …`` does on
rmw_cyclonedds_cpp, next to ``hybrid-smc param`` (ros2-client, the Fast DDS layout).

Starts the simulator and the controller (fault_kill_restart.Rig), waits for convergence,
then a Cyclone DDS client (cyclone_service.CycloneServiceClient: 16-byte {guid, seq}
header as leading members, services QoS) calls the controller's

- list_parameters: all names (the table's and use_sim_time, with their prefixes), and
  under prefix ``gains``;
- get_parameters of gains / limits and of an unknown name (NOT_SET);
- set_parameters gains.k2 := 20.0 → accepted; get returns it; /parameter_events carries
  the change; the control thread applied it (/diagnostics params.live_applied, as
  live_params.py checks) and the loop converges again;
- set_parameters gains.k2 := -1.0 and limits.force_max := 2e4 → refused with a reason
  naming the parameter and its allowed range (the one describe reports), values kept;
  rate_hz → refused, applied at start only;
- describe_parameters: type, description, range, read-only for start-only parameters,
  NOT_SET for an unknown name;
- get_parameter_types: double, double[], string, bool, NOT_SET;
- set_parameters_atomically: a valid pair is applied; a pair valid alone but not together
  and a pair with a start-only member are refused as a whole, nothing changed;
- ``hybrid-smc param get`` (Fast DDS layout) while this client keeps calling
  get_parameters: both answered;

and the simulator's list / get / set (declared, refused at run time). Every call gets
exactly one reply carrying our guid and its seq; the nodes logged each request once, in
its layout (``service <name>: …`` lines), none ignored.

``--expect-guid-xor N`` (≠ 0) expects replies under a wrong guid: the run must fail.
Exit 0 = all checks passed; 1 = failures listed.
"""
import argparse
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fault_dds as F  # noqa: E402
import fault_kill_restart as K  # noqa: E402
import live_params as L  # noqa: E402
from cyclone_service import CycloneServiceClient  # noqa: E402
from services_cyclone import count_served  # noqa: E402

from ros_msgs import PARAMETER_SERVICES, Parameter, ParameterEvent, ParameterValue, cyclone_layout  # noqa: E402

CTL = "/hybrid_smc_controller"
SIM = "/constrained_arm_sim"
NOT_SET, BOOL, INTEGER, DOUBLE, STRING, DOUBLE_ARRAY = 0, 1, 2, 3, 4, 8


def clients(dp, node, guid_xor):
    """One rmw_cyclonedds-layout client per parameter service of `node`."""
    out = {}
    for srv, (req, rep) in PARAMETER_SERVICES.items():
        out[srv] = CycloneServiceClient(dp, f"{node}/{srv}", cyclone_layout(req), cyclone_layout(rep), guid_xor)
    return out


def double(x):
    return ParameterValue(type=DOUBLE, double_value=x)


def shown(v):
    """A ParameterValue as a Python value (None = NOT_SET)."""
    return {NOT_SET: None, BOOL: v.bool_value, INTEGER: v.integer_value, DOUBLE: v.double_value, STRING: v.string_value,
            DOUBLE_ARRAY: list(v.double_array_value)}.get(v.type, ("type", v.type))


class Session:
    def __init__(self, rig, cl, timeout):
        self.rig, self.cl, self.timeout = rig, cl, timeout
        self.check = rig.check

    def call(self, srv, **fields):
        """One call; checks it got exactly one reply with its seq; returns that reply or None."""
        c = self.cl[srv]
        seq, rep = c.call(timeout=self.timeout, **fields)
        ok = len(rep) == 1 and rep[0].sequence_number == seq
        if not ok:
            self.check(False, f"{c.service} (rmw_cyclonedds layout, seq {seq}): exactly one reply with our guid and seq — got "
                              f"{[r.sequence_number for r in rep]}")
        return rep[0] if rep else None

    def get(self, *names):
        r = self.call("get_parameters", names=list(names))
        return [shown(v) for v in r.values] if r else None

    def set(self, **values):
        r = self.call("set_parameters", parameters=[Parameter(name=k.replace("__", "."), value=v) for k, v in values.items()])
        return [(x.successful, x.reason) for x in r.results] if r else None

    def set_atomically(self, pairs):
        r = self.call("set_parameters_atomically", parameters=[Parameter(name=k, value=v) for k, v in pairs])
        return (r.result.successful, r.result.reason) if r else None


def run_controller(s, events):
    c, rig = s.check, s.rig
    # ---- list
    r = s.call("list_parameters", prefixes=[], depth=0)
    names = list(r.result.names) if r else []
    c({"gains.k2", "gains.c", "limits.force_max", "rate_hz", "use_sim_time"} <= set(names) and len(names) > 40
      and {"gains", "limits"} <= set(r.result.prefixes),
      f"list_parameters: {len(names)} names incl. gains.k2, limits.force_max, use_sim_time; prefixes {list(r.result.prefixes) if r else None}")
    r = s.call("list_parameters", prefixes=["gains"], depth=0)
    g = list(r.result.names) if r else []
    c(g and all(n.startswith("gains.") for n in g) and "gains.k2" in g, f"list_parameters under 'gains': {g}")
    # ---- get
    v = s.get("gains.k2", "limits.force_max", "gains.c", "no.such.parameter")
    c(v == [30.0, 60.0, [8.0, 8.0, 8.0], None], f"get_parameters: start values, NOT_SET for an unknown name ({v})")
    # ---- set a live gain: get shows it, /parameter_events has it, the control thread uses it
    applied0 = L.fresh_counter(rig, "params.live_applied")
    n_ev = len(events.got)
    res = s.set(gains__k2=double(20.0))
    c(res == [(True, "")], f"set_parameters gains.k2 := 20.0 accepted ({res})")
    v = s.get("gains.k2")
    c(v == [20.0], f"get_parameters returns the new gain ({v})")
    applied = L.fresh_counter(rig, "params.live_applied")
    c(applied > applied0 >= 0, f"control thread applied it between steps (params.live_applied {applied0} → {applied})")
    ev = [e for e in events.got[n_ev:] if e.node == CTL and any(p.name == "gains.k2" for p in e.changed_parameters)]
    c(len(ev) == 1 and shown(next(p for p in ev[0].changed_parameters if p.name == "gains.k2").value) == 20.0,
      f"/parameter_events: one event from {CTL} with gains.k2 changed to 20.0 ({len(ev)})")
    time.sleep(0.5)
    rig.wait_converged(rig.args.converge_timeout, "with gains.k2 = 20")
    # ---- describe (its ranges are what the refusals below must name)
    r = s.call("describe_parameters", names=["gains.k2", "limits.force_max", "gains.c", "rate_hz", "no.such.parameter"])
    d = {x.name: x for x in r.descriptors} if r else {}
    k2, fm, gc, rate = (d.get(n) for n in ("gains.k2", "limits.force_max", "gains.c", "rate_hz"))
    c(k2 is not None and k2.type == DOUBLE and not k2.read_only and "K2" in k2.description and "(0, 1000000]" in k2.additional_constraints,
      f"describe gains.k2: double, writable, described, constraint (0, 1e6] as text ({k2})")
    fm_range = (fm.floating_point_range[0].from_value, fm.floating_point_range[0].to_value) if fm and fm.floating_point_range else None
    c(fm is not None and fm.type == DOUBLE and not fm.read_only and fm_range == (0.0, 10000.0),
      f"describe limits.force_max: floating_point_range [0, 10000] ({fm_range})")
    # (0, 1e4] is open at 0: no ROS floating_point_range (closed only), the rule as text
    c(gc is not None and gc.type == DOUBLE_ARRAY and not gc.floating_point_range and "each element (0, 10000]" in gc.additional_constraints
      and "one per q1 joint" in gc.additional_constraints,
      f"describe gains.c: double[], its open element range and length as text ({gc})")
    c(rate is not None and rate.read_only and "start only" in rate.additional_constraints,
      f"describe rate_hz: read-only, applied at start only ({rate})")
    c(len(d) == 5 and d["no.such.parameter"].type == NOT_SET, "describe of an unknown name: NOT_SET")
    # ---- refusals with the reason naming the range; values kept
    res = s.set(gains__k2=double(-1.0))
    c(res and not res[0][0] and "gains.k2" in res[0][1] and "allowed range (0, 1000000]" in res[0][1],
      f"set gains.k2 := -1.0 refused, the reason names the range ({res})")
    res = s.set(limits__force_max=double(2e4))
    want = f"allowed range [{fm_range[0]:g}, {fm_range[1]:g}]" if fm_range else "?"
    c(res and not res[0][0] and "limits.force_max" in res[0][1] and want in res[0][1],
      f"set limits.force_max := 2e4 refused with the range describe reports, '{want}' ({res})")
    res = s.set(rate_hz=double(500.0))
    c(res and not res[0][0] and "applied at start only" in res[0][1], f"set rate_hz refused: start only ({res})")
    v = s.get("gains.k2", "limits.force_max", "rate_hz")
    c(v == [20.0, 60.0, 1000.0], f"refused values changed nothing ({v})")
    # ---- types
    r = s.call("get_parameter_types", names=["gains.k2", "gains.c", "limits.ramp_policy", "use_sim_time", "no.such.parameter"])
    t = list(r.types) if r else None
    c(t == [DOUBLE, DOUBLE_ARRAY, STRING, BOOL, NOT_SET], f"get_parameter_types: double, double[], string, bool, NOT_SET ({t})")
    # ---- atomically
    res = s.set_atomically([("gains.k2", double(25.0)), ("limits.force_max", double(50.0))])
    v = s.get("gains.k2", "limits.force_max")
    c(res == (True, "") and v == [25.0, 50.0], f"set_parameters_atomically gains.k2 25, limits.force_max 50: applied ({res}, {v})")
    res = s.set_atomically([("limits.force_min", double(45.0)), ("limits.force_max", double(40.0))])
    v = s.get("limits.force_min", "limits.force_max")
    c(res and not res[0] and "together" in res[1] and v == [0.0, 50.0],
      f"set_parameters_atomically force_min 45, force_max 40 (each fine alone): refused as a whole, nothing changed ({res}, {v})")
    res = s.set_atomically([("gains.k2", double(21.0)), ("rate_hz", double(500.0))])
    v = s.get("gains.k2", "rate_hz")
    c(res and not res[0] and "rate_hz" in res[1] and v == [25.0, 1000.0],
      f"set_parameters_atomically with a start-only member: refused, gains.k2 unchanged ({res}, {v})")


def alongside_fast_dds(s):
    """`hybrid-smc param get gains.k2` (Fast DDS layout) while get_parameters keeps being called
    in rmw_cyclonedds' layout."""
    t0 = time.monotonic()
    proc = subprocess.Popen([s.rig.args.bin, "param", "get", "gains.k2", "--timeout", "8"], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    n, good = 0, 0
    while proc.poll() is None and time.monotonic() - t0 < 12:
        n += 1
        good += s.get("gains.k2") == [25.0]
    try:
        out, _ = proc.communicate(timeout=5)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
    s.check(proc.returncode == 0 and "gains.k2: 25.0" in out,
            f"hybrid-smc param get (Fast DDS layout) alongside {n} rmw_cyclonedds-layout get_parameters: exit {proc.returncode}, {out.strip()!r}")
    s.check(n >= 1 and good == n, f"{good}/{n} overlapping rmw_cyclonedds-layout calls answered with the value")


def run_sim(s):
    c = s.check
    r = s.call("list_parameters", prefixes=[], depth=0)
    names = set(r.result.names) if r else set()
    c({"mode", "q0", "publish_clock", "use_sim_time"} <= names, f"simulator list_parameters: {len(names)} names incl. mode, q0")
    v = s.get("mode", "publish_clock")
    c(v == ["realtime", True], f"simulator get_parameters mode, publish_clock ({v})")
    res = s.set(mode=ParameterValue(type=STRING, string_value="lockstep"))
    c(res and not res[0][0] and "applied at start only" in res[0][1], f"simulator set mode refused: start only ({res})")
    r = s.call("describe_parameters", names=["mode"])
    c(r and r.descriptors[0].read_only and "lockstep" in r.descriptors[0].additional_constraints,
      f"simulator describe mode: read-only, its choices ({r.descriptors[0] if r else None})")


class Events:
    """/parameter_events (ros2-client publishes one sample per accepted change)."""

    def __init__(self, peer):
        self.got = []
        self.col = F.Collector(peer.reader("parameter_events", ParameterEvent, F.qos_best_effort(100)), lambda s, t: self.got.append(s))
        self.col.start()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--logdir", default="/tmp")
    ap.add_argument("--expect-guid-xor", type=lambda x: int(x, 0), default=0,
                    help="expect replies under guid ^ N (N ≠ 0 must make the run fail)")
    a = ap.parse_args()
    os.environ["RUST_LOG"] = "info"  # the nodes log one line per served request, with its layout
    # watchdog 0.25 s, not 0.05: this VM freezes now and then for 0.1-0.3 s, which faulted
    # the controller mid-test (the watchdog is fault_kill_restart's subject, not this one's)
    args = argparse.Namespace(bin=a.bin, logdir=a.logdir, max_age=0.25, rearm_topic="hybrid_smc/rearm", force_tol=1.5,
                              rms_tol=4.0, converge_timeout=30.0, sim_arg=[], ctl_arg=[])
    t_start = time.monotonic()
    rig = K.Rig(args)
    events = Events(rig.peer)
    ctl_cl = clients(rig.peer.dp, CTL, a.expect_guid_xor)
    sim_cl = clients(rig.peer.dp, SIM, a.expect_guid_xor)
    rig.sim = rig.spawn("sim")
    time.sleep(0.7)  # stagger start-up (ROS2-NOTES: RustDDS port race)
    rig.ctl = rig.spawn("controller")
    sim_log, ctl_log = rig.logs
    try:
        avail = all(cl.wait_available(15) for cl in list(ctl_cl.values()) + list(sim_cl.values()))
        if rig.check(avail, "all 12 parameter services available to an rmw_cyclonedds-layout client") and \
                rig.wait_converged(args.converge_timeout, "initial"):
            timeout = 3.0 if a.expect_guid_xor == 0 else 0.5  # every call times out then
            print("== controller", flush=True)
            run_controller(Session(rig, ctl_cl, timeout), events)
            alongside_fast_dds(Session(rig, ctl_cl, timeout))
            print("== simulator", flush=True)
            run_sim(Session(rig, sim_cl, timeout))
            print("== each request answered and executed once, in its layout", flush=True)
            time.sleep(0.3)
            for node, cl, log in ((CTL, ctl_cl, ctl_log), (SIM, sim_cl, sim_log)):
                for srv, client in cl.items():
                    client.drain()
                    seqs = sorted(m.sequence_number for m in client.mine)
                    fast = 1 if (node, srv) == (CTL, "get_parameters") else 0
                    served = count_served(log, f"{node}/{srv}")
                    rig.check(seqs == list(range(1, client.calls + 1)) and
                              served == {"rmw_cyclonedds": client.calls, "Fast DDS": fast, "ignored": 0},
                              f"{node}/{srv}: {client.calls} calls, replies with our guid seq {seqs[:1]}..{seqs[-1:]} ({len(seqs)}), "
                              f"served {served} (expected {client.calls} rmw_cyclonedds, {fast} Fast DDS, none ignored)")
        rig.check(rig.sim.poll() is None and rig.ctl.poll() is None, "both nodes still running")
        rig.check(not rig.tm.bad, f"every torque finite and within limits ({rig.tm.count} checked, {len(rig.tm.bad)} bad)")
    finally:
        rig.shutdown()
        events.col.stop.set()
    print(f"{time.monotonic() - t_start:.1f} s")
    return rig.verdict("params_cyclone")


if __name__ == "__main__":
    sys.exit(main())
