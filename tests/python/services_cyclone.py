#!/usr/bin/env python3
"""The nodes' std_srvs/Trigger services in rmw_cyclonedds' request layout, next to the
Fast DDS layout in the same run (tests/e2e/services_cyclone.sh; run under netns-run).

A Cyclone DDS client does what rmw_cyclonedds does for ``ros2 service call
/constrained_arm_sim/reset std_srvs/srv/Trigger``: topics ``rq/<service>Request`` /
``rr/<service>Reply``, types ``std_srvs::srv::dds_::Trigger_Request_`` / ``Trigger_Response_``
with the 16-byte request header {uint64 guid; int64 seq} as leading members (guid = the
instance handle of its request writer, seq = 1, 2, ...), reliable / volatile / keep-last 10
(rmw_qos_profile_services_default), waits until its request writer and reply reader are
matched, writes the request and keeps the replies carrying its guid. Checks:

1. ~/rearm of the controller (once it runs): exactly one reply with our guid and the
   call's seq, success true;
2. ``hybrid-smc call rearm`` (ros2-client, Fast DDS layout) while this client keeps
   calling in its layout: it answers success (exit 0), every Cyclone call still gets
   exactly its one reply, and the Fast DDS-layout reply that reaches this client's reader
   is rejected (other guid or undecodable) — never taken as ours;
3. the same for the simulator's ~/reset (``reset to q0``) and ``hybrid-smc call reset``;
4. each request was executed exactly once, in its layout: the nodes log one
   ``service <name>: ...`` line per request with the layout (counted per layout against
   the calls made here), and no request was ignored as malformed.

``--expect-guid-xor N`` (≠ 0) expects replies under a wrong guid: the run must fail.
Exit 0 = all checks passed; 1 = failures listed.
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402

from cyclone_service import SERVICES_QOS, CycloneServiceClient, take_valid  # noqa: E402

from ros_msgs import (  # noqa: E402
    RUNNING_PHASES,
    ControllerState,
    TriggerRequestCyclone,
    TriggerResponse,
    TriggerResponseCyclone,
)

RESET = "/constrained_arm_sim/reset"
REARM = "/hybrid_smc_controller/rearm"


class CycloneClient(CycloneServiceClient):
    """A std_srvs/Trigger client in rmw_cyclonedds' layout; ``mine`` holds
    (seq, success, message) per reply carrying our guid."""

    def __init__(self, dp, service, guid_xor=0):
        super().__init__(dp, service, TriggerRequestCyclone, TriggerResponseCyclone, guid_xor)

    def record(self, s):
        return (s.sequence_number, s.success, s.message)


class PlainListener:
    """Reads the reply topic in the Fast DDS layout (bare Trigger_Response), on a second
    participant (one participant cannot hold the topic under two types): sees the replies
    to `hybrid-smc call`, i.e. that they do reach the Cyclone client's participant. (Cyclone
    DDS drops a sample that does not fit the reader's type — a bool byte other than 0/1,
    a string running past the end — before the application sees it; so the Cyclone-layout
    client above never even gets these, and this reader not the Cyclone-layout replies.)"""

    def __init__(self, dp, service):
        self.r = DataReader(dp, Topic(dp, f"rr/{service.lstrip('/')}Reply", TriggerResponse), qos=SERVICES_QOS)
        self.got = []

    def drain(self):
        for s in take_valid(self.r):
            self.got.append((s.success, s.message))


class Check:
    def __init__(self):
        self.failures = []

    def __call__(self, cond, what):
        print(("  ok   " if cond else "  FAIL ") + what, flush=True)
        if not cond:
            self.failures.append(what)
        return cond


def one_reply(check, client, seq, replies, want_message):
    ok = (len(replies) == 1 and replies[0][0] == seq and replies[0][1] is True
          and want_message in replies[0][2])
    check(ok, f"{client.service} (rmw_cyclonedds layout, seq {seq}): exactly one reply with our guid and seq, "
              f"success, '{want_message}' — got {replies}")
    return ok


def alongside_fast_dds(check, args, client, plain, what, want_message):
    """`hybrid-smc call <what>` (Fast DDS layout) while `client` keeps calling."""
    plain.drain()
    p0 = len(plain.got)
    t0 = time.monotonic()
    proc = subprocess.Popen([args.bin, "call", what, "--timeout", "8"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)
    f0, u0 = client.foreign, client.undecodable
    n = 0
    while proc.poll() is None and time.monotonic() - t0 < 12:
        seq, rep = client.call(linger=0.02)
        n += 1
        one_reply(check, client, seq, rep, want_message)
    try:
        out, _ = proc.communicate(timeout=5)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
    end = time.monotonic() + 0.5
    while time.monotonic() < end and len(plain.got) == p0:
        plain.drain()
        time.sleep(0.01)
    client.drain()
    check(proc.returncode == 0 and "success: true" in out,
          f"hybrid-smc call {what} (Fast DDS layout) alongside {n} rmw_cyclonedds-layout calls: exit "
          f"{proc.returncode}, {out.strip()!r}")
    check(n >= 1, f"{n} rmw_cyclonedds-layout calls overlapped hybrid-smc call {what}")
    new = plain.got[p0:]
    check(len(new) == 1 and new[0][0] is True and want_message in new[0][1],
          f"its one Fast DDS-layout reply also reached the rmw_cyclonedds client's participant: {new} "
          f"(the client's reader: {client.foreign - f0} for another guid, {client.undecodable - u0} undecodable)")
    return n


def count_served(log, service):
    """Lines `service <name>: ...` a node logged, per layout."""
    try:
        text = open(log, errors="replace").read()
    except OSError:
        return None
    text = re.sub(r"\x1b\[[0-9;]*m", "", text)
    counts = {"rmw_cyclonedds": 0, "Fast DDS": 0, "ignored": 0}
    for line in text.splitlines():
        if f"service {service}: " not in line:
            continue
        if "request ignored" in line:
            counts["ignored"] += 1
        elif 'layout="rmw_cyclonedds"' in line:
            counts["rmw_cyclonedds"] += 1
        elif 'layout="Fast DDS"' in line:
            counts["Fast DDS"] += 1
    return counts


def capture_stderr():
    """Cyclone DDS logs every sample it drops to fd 2; keep those lines apart (counted at
    the end), pass the rest on."""
    f = tempfile.TemporaryFile(mode="w+b")
    saved = os.dup(2)
    os.dup2(f.fileno(), 2)

    def release():
        sys.stderr.flush()
        os.dup2(saved, 2)
        f.seek(0)
        dropped = {}
        for line in f.read().decode(errors="replace").splitlines():
            m = re.search(r"deserialization (rr/\S+?)/std_srvs::srv::dds_::Trigger_Response_ failed", line)
            if m:
                dropped[m.group(1)] = dropped.get(m.group(1), 0) + 1
            else:
                print(line, file=sys.stderr)
        return dropped
    return release


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--sim-log", required=True)
    ap.add_argument("--ctl-log", required=True)
    ap.add_argument("--expect-guid-xor", type=lambda s: int(s, 0), default=0,
                    help="expect replies under guid ^ N (N ≠ 0 must make the run fail)")
    args = ap.parse_args()
    check = Check()
    t_start = time.monotonic()
    release_stderr = capture_stderr()

    dp = DomainParticipant(0)
    rearm = CycloneClient(dp, REARM, args.expect_guid_xor)
    reset = CycloneClient(dp, RESET, args.expect_guid_xor)
    dp2 = DomainParticipant(0)
    plain_rearm, plain_reset = PlainListener(dp2, REARM), PlainListener(dp2, RESET)
    state = DataReader(dp, Topic(dp, "rt/hybrid_smc/state", ControllerState), qos=SERVICES_QOS)

    if not check(rearm.wait_available(10) and reset.wait_available(10),
                 "both services available to an rmw_cyclonedds-layout client (request reader and reply writer matched)"):
        return 1
    end, phase = time.monotonic() + 10, None
    while time.monotonic() < end and phase not in RUNNING_PHASES:
        for s in state.take(N=50):
            if type(s).__name__ != "InvalidSample":
                phase = s.phase_name
        time.sleep(0.02)
    if not check(phase in RUNNING_PHASES, f"controller running before the re-arm calls (phase {phase})"):
        return 1

    print("== ~/rearm", flush=True)
    for _ in range(2):
        seq, rep = rearm.call()
        one_reply(check, rearm, seq, rep, "running")
    alongside_fast_dds(check, args, rearm, plain_rearm, "rearm", "running")

    print("== ~/reset", flush=True)  # after the re-arms: a reset makes the controller fault
    seq, rep = reset.call()
    one_reply(check, reset, seq, rep, "reset to q0")
    alongside_fast_dds(check, args, reset, plain_reset, "reset", "reset to q0")

    print("== each request executed once, in its layout", flush=True)
    time.sleep(0.3)
    for log, service, client in ((args.ctl_log, REARM, rearm), (args.sim_log, RESET, reset)):
        client.drain()
        seqs = sorted(m[0] for m in client.mine)
        check(seqs == list(range(1, client.calls + 1)),
              f"{service}: the replies carrying our guid are one per call, seq 1..{client.calls} (got {len(seqs)})")
        c = count_served(log, service)
        check(c == {"rmw_cyclonedds": client.calls, "Fast DDS": 1, "ignored": 0},
              f"{service}: served {c} (expected {client.calls} rmw_cyclonedds-layout, 1 Fast DDS-layout, none ignored)")
    # Each reply in one layout reaches the readers of the other and is dropped by Cyclone
    # DDS itself: the Cyclone-layout client's reader drops the one Fast DDS-layout reply,
    # the bare-layout listener drops every Cyclone-layout reply (from the nodes' one writer).
    dropped = release_stderr()
    for service, client in ((REARM, rearm), (RESET, reset)):
        topic = f"rr{service}Reply"
        check(dropped.get(topic, 0) == client.calls + 1,
              f"{topic}: Cyclone DDS dropped {dropped.get(topic, 0)} replies that do not fit the reader's layout "
              f"(expected {client.calls} rmw_cyclonedds-layout + 1 Fast DDS-layout)")
    print(f"{len(check.failures)} failure(s), {time.monotonic() - t_start:.1f} s; rearm: {rearm.calls} calls, "
          f"{rearm.foreign} foreign + {rearm.undecodable} undecodable replies seen; reset: {reset.calls} calls, "
          f"{reset.foreign} foreign + {reset.undecodable} undecodable", flush=True)
    for f in check.failures:
        print("FAIL: " + f)
    return 1 if check.failures else 0


if __name__ == "__main__":
    sys.exit(main())
