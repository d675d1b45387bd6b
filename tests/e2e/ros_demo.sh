#!/usr/bin/env bash
# `hybrid-smc demo --lockstep` (two processes over DDS) must converge, and its part-1
# force settle time must match `hybrid-smc simulate` on the same scenario within the
# sampling tolerance (a few control periods + the state-topic sampling of 10 ms).
set -uo pipefail
cd "$(dirname "$0")/../.."
ROOT=$(pwd)
NETNS_RUN="${NETNS_RUN:-$ROOT/../shared/tools/netns-run}"
BIN="${HYBRID_SMC_BIN:-${CARGO_TARGET_DIR:-$ROOT/target}/release/hybrid-smc}"
[ -x "$BIN" ] || { echo "ros_demo: no binary at $BIN"; exit 77; }
[ -x "$NETNS_RUN" ] || { echo "ros_demo: netns-run not found"; exit 77; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
timeout 120 "$NETNS_RUN" "$BIN" demo --lockstep --quiet --force-tol 0.5 --json "$out/demo.json" || { echo "ros_demo: demo did not converge"; exit 1; }
"$BIN" simulate --scenario config/scenarios/paper.yaml --out "$out/sim" --quiet >/dev/null 2>&1 || { echo "ros_demo: simulate failed"; exit 1; }
python3 - "$out/demo.json" "$out/sim/summary.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); s = json.load(open(sys.argv[2]))
a, b = d["force_settle_1_s"], s["force_settle_time_s"]
print(f"ros_demo: force settle (tol 1 N / band): demo lockstep {a:.3f} s, simulate {b:.3f} s; demo position settle {d['position_settle_1_s']:.3f} s")
# same band (0.5 N = max(5% of 10 N, 0.5 N)); allow 20 ms (state sampled every 10 ms)
sys.exit(0 if a is not None and abs(a - b) <= 0.02 else 1)
PY
