#!/usr/bin/env bash
# The whole test suite, from a fresh clone: installs what it needs, builds once in
# release, runs the Rust tests, then every end-to-end script in tests/e2e/ (each one
# wraps its DDS processes in ../shared/tools/netns-run itself).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
export NETNS_RUN="${NETNS_RUN:-$ROOT/../shared/tools/netns-run}"
start=$(date +%s)

bash tests/setup.sh
# the real ROS 2 of tests/e2e/ros2_*.sh (found or built by tests/setup.sh)
HYBRID_SMC_ROS_SETUP=$(cat target/ros2-setup.path)
export HYBRID_SMC_ROS_SETUP
# every real-ROS 2 check's result, one TSV line each (docs/ROS2-COMPAT.md is filled from it)
export HYBRID_SMC_ROS2_RESULTS=${HYBRID_SMC_ROS2_RESULTS:-$ROOT/target/ros2-results.tsv}
: > "$HYBRID_SMC_ROS2_RESULTS"

echo "== build (release)"
cargo build --release --workspace --all-targets --locked

echo "== cargo test (release)"
set +e
cargo test --release --workspace --locked --no-fail-fast 2>&1 | tee target/cargo-test.log
cargo_rc=${PIPESTATUS[0]}
set -e
rust_pass=$(grep -E '^test result:' target/cargo-test.log | awk '{s+=$4} END {print s+0}')
rust_fail=$(grep -E '^test result:' target/cargo-test.log | awk '{s+=$6} END {print s+0}')

e2e_pass=0; e2e_fail=0; e2e_skip=0
pending=$(grep -v '^\s*#' tests/e2e/pending.txt 2>/dev/null | awk '{print $1}')
e2e_pending=0
for t in tests/e2e/*.sh; do
  [ -e "$t" ] || continue
  if printf '%s\n' $pending | grep -qx "$(basename "$t")"; then
    echo "== e2e: $t: PENDING, not run (tests/e2e/pending.txt)"; e2e_pending=$((e2e_pending+1)); continue
  fi
  echo "== e2e: $t"
  set +e
  timeout 900 bash "$t"
  rc=$?
  set -e
  case $rc in
    0) e2e_pass=$((e2e_pass+1));;
    77) echo "   skipped: $t"; e2e_skip=$((e2e_skip+1));;
    *) echo "   FAILED ($rc): $t"; e2e_fail=$((e2e_fail+1));;
  esac
done

echo "== done in $(( $(date +%s) - start )) s"
echo "rust (cargo exit $cargo_rc): $rust_pass passed, $rust_fail failed; e2e: $e2e_pass passed, $e2e_fail failed, $e2e_skip skipped, $e2e_pending pending (not run, tests/e2e/pending.txt)"
echo "$((rust_pass+e2e_pass)) passed, $((rust_fail+e2e_fail)) failed, $e2e_skip skipped"
[ "$cargo_rc" -eq 0 ] && [ "$rust_fail" -eq 0 ] && [ "$e2e_fail" -eq 0 ]
