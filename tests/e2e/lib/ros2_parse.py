#!/usr/bin/env python3
"""Checks of stock ros2 CLI output for tests/e2e/ros2_graph.sh (exit 0 = the check holds;
the reason on stdout, one line).

  node-info FILE SPEC     `ros2 node info` output against SPEC: lines "section /name type"
                          (section: Subscribers, Publishers, Service Servers); each must be
                          listed, with that type only; no name of the output has two types
  topic-list FILE SPEC    `ros2 topic list -t`: each "name type" of SPEC listed, one type each
  topic-info FILE TOPIC README TYPE_JSON_DIRS...
                          `ros2 topic info -v TOPIC`: the endpoints of our nodes have the
                          reliability and durability of the QoS table in README
                          (crates/node/README.md) and a type
                          hash equal to rosidl's (share/<pkg>/msg/<Type>.json in the dirs)
  hz FILE LO HI           the last "average rate" of `ros2 topic hz` in [LO, HI]
"""
import json
import os
import re
import sys

NODES = {"sim": "constrained_arm_sim", "controller": "hybrid_smc_controller"}


def node_info(path, spec):
    sections, cur = {}, None
    for line in open(path):
        m = re.match(r"^  (\w[\w ]*):\s*$", line)
        if m:
            cur = sections.setdefault(m.group(1), {})
            continue
        m = re.match(r"^    (\S+): (.+)$", line)
        if m and cur is not None:
            cur.setdefault(m.group(1), []).extend(t.strip() for t in m.group(2).split(","))
    errs = []
    for sec, names in sections.items():
        for n, types in names.items():
            if len(set(types)) > 1:
                errs.append(f"{sec} {n} has types {types}")
    for line in open(spec):
        line = line.split("#")[0].strip()
        if not line:
            continue
        sec, name, ty = re.match(r"^(.+?) (/\S+) (\S+)$", line).groups()
        got = sections.get(sec, {}).get(name)
        if got is None:
            errs.append(f"{sec}: {name} missing")
        elif got != [ty]:
            errs.append(f"{sec}: {name} is {got}, expected {ty}")
    return errs


def topic_list(path, spec):
    topics = {}
    for line in open(path):
        m = re.match(r"^(\S+) \[(.*)\]$", line.strip())
        if m:
            topics[m.group(1)] = [t.strip() for t in m.group(2).split(",")]
    errs = [f"{n} has types {t}" for n, t in topics.items() if len(t) > 1]
    for line in open(spec):
        line = line.split("#")[0].strip()
        if not line:
            continue
        name, ty = line.split()
        if topics.get(name) != [ty]:
            errs.append(f"{name}: {topics.get(name)}, expected [{ty}]")
    return errs


def qos_table(readme):
    """The QoS table of crates/node/README.md: topic -> {("PUBLISHER"|"SUBSCRIPTION", node): qos}."""
    out = {}
    for line in open(readme):
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 4 or not cells[0].startswith("`/"):
            continue
        topic = cells[0].strip("`")
        for kind, cell in (("PUBLISHER", cells[2]), ("SUBSCRIPTION", cells[3])):
            m = re.match(r"^(sim|controller): (.*)$", cell)
            if not m:
                continue
            words = m.group(2).split("(")[0]
            q = {}
            if "best-effort" in words:
                q["Reliability"] = "BEST_EFFORT"
            elif "reliable" in words:
                q["Reliability"] = "RELIABLE"
            if "transient-local" in words or "transient local" in words:
                q["Durability"] = "TRANSIENT_LOCAL"
            elif "volatile" in words:
                q["Durability"] = "VOLATILE"
            # history and depth are not part of DDS discovery data: `ros2 topic info -v`
            # shows them as UNKNOWN for a remote endpoint, so they are not compared
            out.setdefault(topic, {})[(kind, NODES[m.group(1)])] = q
    return out


def type_hash(ty, dirs):
    pkg, kind, name = ty.split("/")
    for d in dirs:
        for p in d.split(":"):
            f = os.path.join(p, "share", pkg, kind, name + ".json")
            if os.path.exists(f):
                return json.load(open(f))["type_hashes"][0]["hash_string"]
    return None


def topic_info(path, topic, readme, dirs):
    eps, cur = [], None
    for line in open(path):
        line = line.rstrip("\n")
        m = re.match(r"^Node name: (.*)$", line)
        if m:
            cur = {"Node name": m.group(1)}
            eps.append(cur)
            continue
        m = re.match(r"^\s*([^:]+): (.*)$", line)
        if m and cur is not None:
            cur.setdefault(m.group(1).strip(), m.group(2).strip())
    table = qos_table(readme).get(topic)
    if table is None:
        return [f"{topic} is not in the QoS table of {readme}"]
    errs = []
    for (kind, node), q in table.items():
        mine = [e for e in eps if e["Node name"] == node and e.get("Endpoint type") == kind]
        if len(mine) != 1:
            errs.append(f"{len(mine)} {kind} endpoints of {node}, expected 1")
            continue
        e = mine[0]
        for k, v in q.items():
            if e.get(k) != v:
                errs.append(f"{node} {kind} {k}: {e.get(k)}, documented {v}")
        want = type_hash(e.get("Topic type", "?/?/?"), dirs)
        got = e.get("Topic type hash")
        if want is None:
            errs.append(f"no rosidl type hash found for {e.get('Topic type')}")
        elif got != want:
            errs.append(f"{node} {kind} type hash {got}, rosidl's {want}")
    return errs


def hz(path, lo, hi):
    rates = re.findall(r"average rate: ([0-9.]+)", open(path).read())
    if not rates:
        return ["no 'average rate' line"]
    r = float(rates[-1])
    return [] if lo <= r <= hi else [f"average rate {r} outside [{lo}, {hi}]"]


def main():
    cmd = sys.argv[1]
    if cmd == "node-info":
        errs = node_info(sys.argv[2], sys.argv[3])
    elif cmd == "topic-list":
        errs = topic_list(sys.argv[2], sys.argv[3])
    elif cmd == "topic-info":
        errs = topic_info(sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5:])
    elif cmd == "hz":
        errs = hz(sys.argv[2], float(sys.argv[3]), float(sys.argv[4]))
        if not errs:
            print(re.findall(r"average rate: [0-9.]+", open(sys.argv[2]).read())[-1])
    else:
        raise SystemExit(f"unknown check {cmd}")
    if errs:
        print("; ".join(errs))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
