#!/usr/bin/env python3
"""Markdown table of the real-ROS 2 checks from the results TSV of tests/e2e/ros2_*.sh
(tests/run-all.sh writes target/ros2-results.tsv; a single test appends to
$HYBRID_SMC_ROS2_RESULTS): one row per check, one column per RMW (ok / FAIL, seconds),
the first failure's detail. For docs/ROS2-COMPAT.md:

    python3 tests/e2e/lib/ros2_results_md.py target/ros2-results.tsv
"""
import sys
from collections import OrderedDict

rows = OrderedDict()
rmws = []
for line in open(sys.argv[1]):
    f = line.rstrip("\n").split("\t")
    if len(f) < 5:
        continue
    test, rmw, check, st, secs = f[:5]
    detail = f[5] if len(f) > 5 else ""
    if rmw not in rmws:
        rmws.append(rmw)
    r = rows.setdefault((test, check), {"detail": ""})
    r[rmw] = f"{st} ({secs} s)" if secs else st
    if st == "FAIL" and not r["detail"]:
        r["detail"] = f"{rmw}: {detail}"
    elif not r["detail"] and detail and st == "ok":
        r.setdefault("ok_detail", detail)
rmws = [r for r in rmws if r != "none"] + (["none"] if "none" in rmws else [])
print("| test | check | " + " | ".join("no DDS" if r == "none" else r for r in rmws) + " | detail |")
print("|---|---|" + "---|" * len(rmws) + "---|")
for (test, check), r in rows.items():
    d = r["detail"] or r.get("ok_detail", "")
    d = d.replace("|", "\\|")[:160]
    print(f"| {test.replace('.sh', '')} | `{check}` | " + " | ".join(r.get(x, "–") for x in rmws) + f" | {d} |")
