#!/usr/bin/env python3
"""Forged SPDP from random GUID prefixes against the controller (issue 11). Run under
netns-run.

Starts the controller alone, measures its quiet RSS (/proc/<pid>/status VmRSS), then
sends ``--count`` (default 100,000) unauthenticated SPDP DATA(p) datagrams, each from a
new random GUID prefix announcing a one-hour lease, to the domain-0 discovery multicast
group (239.255.0.1:7400) at ``--rate`` per second. Reports the RSS before, at its peak,
and ``--settle`` s after the flood, and the controller's /diagnostics
``dds.participants_ignored``. Passes when the controller stays up and answers
(/diagnostics keeps coming), the RSS peak stays within ``--peak-mb`` of quiet, and after
the flood it is within ``--settle-mb`` (10 MB) of quiet. With RUSTDDS_MAX_PARTICIPANTS=0
RUSTDDS_NEW_PARTICIPANTS_PER_S=0 (upstream) the table grows by every prefix.
"""
import argparse
import os
import random
import socket
import struct
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fault_dds as F  # noqa: E402


def spdp_datagram(prefix, port=7410, ip=(127, 0, 0, 1)):
    """RTPS header + DATA(p) (little endian, PL_CDR_LE) announcing participant `prefix`."""
    def param(pid, body):
        body += b"\0" * (-len(body) % 4)
        return struct.pack("<HH", pid, len(body)) + body

    locator = struct.pack("<iI", 1, port) + bytes(12) + bytes(ip)
    pl = b"".join([
        param(0x0015, bytes([2, 3, 0, 0])),                      # PID_PROTOCOL_VERSION
        param(0x0016, bytes([0x01, 0x10, 0, 0])),                # PID_VENDORID
        param(0x0050, prefix + bytes([0, 0, 1, 0xC1])),          # PID_PARTICIPANT_GUID
        param(0x0032, locator),                                  # PID_METATRAFFIC_UNICAST_LOCATOR
        param(0x0031, locator),                                  # PID_DEFAULT_UNICAST_LOCATOR
        param(0x0002, struct.pack("<iI", 3600, 0)),              # PID_PARTICIPANT_LEASE_DURATION 1 h
        param(0x0058, struct.pack("<I", 0x3F)),                  # PID_BUILTIN_ENDPOINT_SET
        struct.pack("<HH", 0x0001, 0),                           # PID_SENTINEL
    ])
    payload = bytes([0x00, 0x03, 0x00, 0x00]) + pl  # PL_CDR_LE
    body = struct.pack("<HH", 0, 16) + bytes([0, 1, 0, 0xC7]) + bytes([0, 1, 0, 0xC2]) + struct.pack("<iI", 0, 1) + payload
    data = struct.pack("<BBH", 0x15, 0x05, len(body)) + body  # DATA, flags E|D
    return b"RTPS" + bytes([2, 3, 0x01, 0x10]) + prefix + data


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", required=True)
    ap.add_argument("--logdir", required=True)
    ap.add_argument("--count", type=int, default=100_000)
    ap.add_argument("--rate", type=float, default=5_000.0)
    ap.add_argument("--settle", type=float, default=5.0)
    ap.add_argument("--settle-mb", type=float, default=10.0)
    ap.add_argument("--peak-mb", type=float, default=20.0)
    a = ap.parse_args()
    check = F.Checks()
    ctl = F.start_lone_controller(a.bin, a.logdir)
    peer = F.Peer()
    dm = F.DiagMonitor(peer)
    try:
        check(dm.wait_diag(20), "controller publishes /diagnostics")
        time.sleep(3.0)
        quiet = F.rss_mb(ctl.pid)
        ign0 = dm.counter("dds.participants_ignored")
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 1)
        s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
        rnd = random.Random(11)
        t0 = time.monotonic()
        peak = quiet
        for i in range(a.count):
            prefix = bytes(rnd.getrandbits(8) for _ in range(12))
            try:
                s.sendto(spdp_datagram(prefix), ("239.255.0.1", 7400))
            except OSError:
                time.sleep(0.001)
            if i % 1000 == 0:
                peak = max(peak, F.rss_mb(ctl.pid))
                lag = (i / a.rate) - (time.monotonic() - t0)
                if lag > 0:
                    time.sleep(lag)
        flood_s = time.monotonic() - t0
        end = time.monotonic() + a.settle
        while time.monotonic() < end:
            peak = max(peak, F.rss_mb(ctl.pid))
            time.sleep(0.05)
        after = F.rss_mb(ctl.pid)
        n0 = dm.n
        alive = dm.wait_diag(5, after=n0)
        ign = dm.counter("dds.participants_ignored")
        print(f"  info {a.count} forged SPDP in {flood_s:.1f} s ({a.count / flood_s:.0f}/s); RSS quiet {quiet:.1f} MB, "
              f"peak {peak:.1f} MB (+{peak - quiet:.1f}), {a.settle:.0f} s after {after:.1f} MB (+{after - quiet:.1f}); "
              f"dds.participants_ignored {ign0} → {ign}", flush=True)
        check(ctl.poll() is None and alive, "controller still running and publishing /diagnostics")
        check(peak - quiet <= a.peak_mb, f"RSS peak +{peak - quiet:.1f} MB ≤ {a.peak_mb:.0f} MB during the flood")
        check(after - quiet <= a.settle_mb, f"RSS {a.settle:.0f} s after the flood +{after - quiet:.1f} MB ≤ {a.settle_mb:.0f} MB")
    finally:
        F.stop_process(ctl)
        dm.close()
    if check.failures:
        print(f"discovery_flood: {len(check.failures)} check(s) failed")
        return 1
    print("discovery_flood: all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
