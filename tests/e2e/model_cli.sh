#!/usr/bin/env bash
# README's first command: `hybrid-smc model` on the shipped arm prints one JSON object
# (checked against the Pinocchio reference sample 0: arm straight out, q = 0), and a bad
# input gives one line on stderr and exit code 2.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
BIN="${CARGO_TARGET_DIR:-$ROOT/target}/release/hybrid-smc"
[ -x "$BIN" ] || { echo "no release binary at $BIN (build first)"; exit 1; }
out=$("$BIN" model --urdf "$ROOT/config/arm4dof.urdf" --tool tool0 --q 0,0,0,0 --v 0,0,0,0 --plane 0,0,1,0.05)
python3 - "$out" <<'PY'
import json, sys
j = json.loads(sys.argv[1])
assert j["joints"] == ["base_yaw", "shoulder", "elbow", "wrist_pitch"], j["joints"]
# Pinocchio 4.1, shared/reference/dyn/pinocchio_reference.json sample 0.
ref_g = [0.0, -18.31527, -4.83633, -0.26487]
ref_p = [0.85, 0.0, 0.25]
assert all(abs(a - b) < 1e-12 for a, b in zip(j["gravity"], ref_g)), j["gravity"]
assert all(abs(a - b) < 1e-12 for a, b in zip(j["tool"]["position"], ref_p)), j["tool"]["position"]
assert abs(j["mass_matrix"][0][0] - 1.0339766) < 1e-12
assert abs(j["constraint"]["phi"] - 0.2) < 1e-12
assert len(j["tool"]["jacobian"]) == 3 and all(len(r) == 4 for r in j["tool"]["jacobian"])
print("model JSON ok")
PY
set +e
err=$("$BIN" model --urdf "$ROOT/config/arm4dof.urdf" --tool no_such_link --q 0,0,0,0 2>&1 >/dev/null)
rc=$?
set -e
[ "$rc" -eq 2 ] || { echo "expected exit 2, got $rc"; exit 1; }
[ "$(printf '%s\n' "$err" | wc -l)" -eq 1 ] || { echo "expected one line: $err"; exit 1; }
case "$err" in *no_such_link*) ;; *) echo "error does not name the link: $err"; exit 1;; esac
echo "model error ok: $err"
