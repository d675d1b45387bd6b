"""A ROS 2 service client in rmw_cyclonedds' request layout, on the cyclonedds package
(tests/python/services_cyclone.py, params_cyclone.py; run under netns-run).

It does what rmw_cyclonedds does for a call: topics ``rq/<service>Request`` /
``rr/<service>Reply``, request and reply types with the 16-byte header {uint64 guid;
int64 seq} as leading members (``ros_msgs.cyclone_layout``; guid = the instance handle
of its request writer, seq = 1, 2, ...), reliable / volatile / keep-last 10
(rmw_qos_profile_services_default); waits until its request writer and reply reader are
matched, writes the request and keeps the replies carrying its guid.
"""
import time

from cyclonedds.core import DDSException, Policy, Qos
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

# rmw_qos_profile_services_default
SERVICES_QOS = Qos(Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)), Policy.Durability.Volatile,
                   Policy.History.KeepLast(10))


def take_valid(reader, on_undecodable=lambda: None):
    """Every sample `reader` has now, one at a time, skipping invalid (dispose) samples; a
    sample that does not decode as the reader's type calls `on_undecodable` and is skipped
    (a reply in the other request layout, decoded as ours)."""
    while True:
        try:
            got = reader.take(N=1)
        except DDSException:
            raise
        except Exception:  # noqa: BLE001
            on_undecodable()
            continue
        if not got:
            return
        if type(got[0]).__name__ != "InvalidSample":
            yield got[0]


class CycloneServiceClient:
    """Client of `service` with request / reply types `req_type` / `rep_type` in
    rmw_cyclonedds' layout (header members client_guid, sequence_number).

    ``mine``: every reply carrying our guid (``record(sample)``, by default the sample);
    ``foreign``: decodable replies for another client; ``undecodable``: replies that do
    not even decode as ours (Cyclone DDS drops most of those itself)."""

    def __init__(self, dp, service, req_type, rep_type, guid_xor=0):
        name = service.lstrip("/")
        self.service = service
        self.req_type = req_type
        self.w = DataWriter(dp, Topic(dp, f"rq/{name}Request", req_type), qos=SERVICES_QOS)
        self.r = DataReader(dp, Topic(dp, f"rr/{name}Reply", rep_type), qos=SERVICES_QOS)
        # what rmw_cyclonedds puts there (dds_instance_handle_t, uint64; Python returns it signed)
        self.guid = self.w.get_instance_handle() & 0xFFFF_FFFF_FFFF_FFFF
        self.expect_guid = self.guid ^ guid_xor
        self.seq = 0
        self.mine = []
        self.foreign = 0
        self.undecodable = 0
        self.calls = 0

    def record(self, s):
        return s

    def _count_undecodable(self):
        self.undecodable += 1

    def wait_available(self, timeout):
        """rmw_cyclonedds' service_is_available without serviceid user data: a matched
        request reader and a matched reply writer."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.w.get_matched_subscriptions() and self.r.get_matched_publications():
                return True
            time.sleep(0.02)
        return False

    def drain(self):
        for s in take_valid(self.r, self._count_undecodable):
            if s.client_guid == self.expect_guid:
                self.mine.append(self.record(s))
            else:
                self.foreign += 1

    def call(self, timeout=3.0, linger=0.1, **fields):
        """One call with request `fields`; returns (seq, the replies carrying our guid that
        arrived meanwhile — exactly one when all is well; a duplicate would come right
        behind, so it waits `linger` after the first)."""
        self.drain()
        n0 = len(self.mine)
        self.seq += 1
        self.calls += 1
        self.w.write(self.req_type(client_guid=self.guid, sequence_number=self.seq, **fields))
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.drain()
            if len(self.mine) > n0:
                t = time.monotonic() + linger
                while time.monotonic() < t:
                    time.sleep(0.005)
                    self.drain()
                break
            time.sleep(0.002)
        return self.seq, self.mine[n0:]
