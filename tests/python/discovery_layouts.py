"""ros_discovery_info in Humble's and Jazzy's layout, checked with rosbags' type stores
(issue 10). rmw_dds_common/msg/Gid is char[24] in Humble and 16 octets from Iron on, so
the two distributions cannot read each other's ParticipantEntitiesInfo; our nodes read
both and publish the one HYBRID_SMC_ROS_DISTRO / ROS_DISTRO names (default Jazzy).

crates/node/tests/data/ros_discovery_{humble,jazzy}.cdr are what our encoder produces
(crates/node/tests/discovery_layouts.rs asserts it, byte for byte). This script checks
that rosbags' Humble store reads the Humble file and its Jazzy store the Jazzy file,
with the expected content, that each store refuses the other's file, and that rosbags
serializing the same message gives the same bytes. `--write` regenerates the files
from rosbags (then the Rust test must still pass).
"""
import argparse
import pathlib
import sys

import numpy as np
from rosbags.typesys import Stores, get_typestore

DATA = pathlib.Path(__file__).resolve().parents[2] / "crates/node/tests/data"
T = "rmw_dds_common/msg/ParticipantEntitiesInfo"
GUID = list(range(1, 17))
READER = [0xA0 + i for i in range(16)]
WRITER = [0xB0 + i for i in range(16)]


def message(ts, n):
    Gid = ts.types["rmw_dds_common/msg/Gid"]
    Node = ts.types["rmw_dds_common/msg/NodeEntitiesInfo"]
    Pei = ts.types[T]
    gid = lambda b: Gid(data=np.array(b + [0] * (n - 16), dtype=np.uint8))
    node = Node(node_namespace="/", node_name="hybrid_smc_controller", reader_gid_seq=[gid(READER)], writer_gid_seq=[gid(WRITER)])
    return Pei(gid=gid(GUID), node_entities_info_seq=[node])


def check(store, n, raw):
    ts = get_typestore(store)
    m = ts.deserialize_cdr(raw, T)
    assert list(m.gid.data) == GUID + [0] * (n - 16), m.gid.data
    (node,) = m.node_entities_info_seq
    assert (node.node_namespace, node.node_name) == ("/", "hybrid_smc_controller"), node
    assert list(node.reader_gid_seq[0].data)[:16] == READER and list(node.writer_gid_seq[0].data)[:16] == WRITER
    again = bytes(ts.serialize_cdr(message(ts, n), T))
    assert again == raw, f"{store}: rosbags serializes {again.hex()} but our sample is {raw.hex()}"


def refuses(store, raw):
    try:
        m = get_typestore(store).deserialize_cdr(raw, T)
    except Exception:  # noqa: BLE001 - any failure is a refusal
        return True
    # a read that "succeeds" must not give the node back
    return not m.node_entities_info_seq or m.node_entities_info_seq[0].node_name != "hybrid_smc_controller"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--write", action="store_true")
    a = ap.parse_args()
    cases = [(Stores.ROS2_HUMBLE, 24, "humble"), (Stores.ROS2_JAZZY, 16, "jazzy")]
    if a.write:
        for store, n, name in cases:
            ts = get_typestore(store)
            (DATA / f"ros_discovery_{name}.cdr").write_bytes(bytes(ts.serialize_cdr(message(ts, n), T)))
    raws = {name: (DATA / f"ros_discovery_{name}.cdr").read_bytes() for _, _, name in cases}
    for store, n, name in cases:
        check(store, n, raws[name])
        other = "jazzy" if name == "humble" else "humble"
        assert refuses(store, raws[other]), f"{store} read the {other} sample as ours"
        print(f"discovery_layouts: {name}: {len(raws[name])} octets read by rosbags' {store.name}; the {other} sample is not")
    print("discovery_layouts: PASS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
