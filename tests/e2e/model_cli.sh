#!/usr/bin/env bash
# README's first command: `hybrid-smc model` on the shipped arm prints one JSON object
# (checked against the Pinocchio reference sample 0: arm straight out, q = 0), and a bad
# input gives one line on stderr and exit code 2. Issue 14: the standard Panda URDF WITH
# its hand (fingers locked off the chain, one a mimic joint) and the Kinova Jaco2
# (continuous joints) match Pinocchio to 1e-12 through the CLI (crates/arm/tests/data/
# pinocchio_*.json, every sample); `--surface` adds the surface terms and the partition;
# a mimic joint on the chain and an unsupported joint type are refused naming the joint.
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
assert j["locked"] == [], j["locked"]
print("model JSON ok")
PY

# Real descriptions vs Pinocchio, every stored sample, through the CLI (one Python
# process drives the binary once per sample).
for case in panda kinova; do
  ref="$ROOT/crates/arm/tests/data/pinocchio_$case.json"
  [ -f "$ref" ] || { echo "missing reference $ref"; exit 1; }
  python3 - "$BIN" "$ROOT" "$ref" <<'PY'
import json, subprocess, sys
binary, root, ref = sys.argv[1:4]
r = json.load(open(ref)); meta = r["meta"]
# Configure only the non-mimic locks: the mimic finger must follow by itself.
lock = ",".join(f"{k}={v!r}" for k, v in meta["locked"].items() if k != "panda_finger_joint2")
worst = 0.0
def close(a, b, what, sid):
    global worst
    e = abs(a - b); worst = max(worst, e)
    assert e <= 1e-12, f"{meta['case']} sample {sid} {what}: {a!r} vs Pinocchio {b!r}"
for s in r["samples"]:
    args = [binary, "model", "--urdf", f"{root}/{meta['urdf']}", "--tool", meta["tool_frame"],
            "--q", ",".join(repr(x) for x in s["q"]), "--v", ",".join(repr(x) for x in s["v"])]
    if lock:
        args += ["--lock", lock]
    j = json.loads(subprocess.run(args, check=True, capture_output=True, text=True).stdout)
    assert j["joints"] == meta["joint_names"], j["joints"]
    assert {l["name"]: l["position"] for l in j["locked"]} == meta["locked"], j["locked"]
    n, sid = len(j["joints"]), s["id"]
    for i in range(n):
        close(j["bias"][i], s["nle"][i], f"nle[{i}]", sid); close(j["gravity"][i], s["g"][i], f"g[{i}]", sid)
        for c in range(n): close(j["mass_matrix"][i][c], s["M"][i][c], f"M[{i},{c}]", sid)
    for k in range(3):
        close(j["tool"]["position"][k], s["tool_pos"][k], f"tool_pos[{k}]", sid)
        close(j["tool"]["drift"][k], s["drift"][k], f"drift[{k}]", sid)
        for c in range(n): close(j["tool"]["jacobian"][k][c], s["jac"][k][c], f"jac[{k},{c}]", sid)
print(f"model CLI = Pinocchio on {meta['case']}: n = {n}, locked {sorted(meta['locked'])}, "
      f"{len(r['samples'])} samples, worst |err| {worst:.1e} (limit 1e-12)")
PY
done

# --surface: a sphere and a groove on the Panda; phi checked against the tool position.
out=$("$BIN" model --urdf "$ROOT/config/robots/panda/panda.urdf" --tool panda_hand_tcp \
  --q 0,-0.3,0,-2.2,0,1.9,0.785 --v 0.1,0.2,-0.1,0.3,0,0.2,0 --surface "sphere:0.5,0,0,0.3;plane:0,0,1,0.1")
python3 - "$out" <<'PY'
import json, sys, math
j = json.loads(sys.argv[1]); s = j["surfaces"]; p = j["tool"]["position"]
assert s["m"] == 2 and [x["kind"] for x in s["surfaces"]] == ["sphere", "plane"]
assert abs(s["surfaces"][0]["phi"] - (math.dist(p, [0.5, 0, 0]) - 0.3)) < 1e-15
assert abs(s["surfaces"][1]["phi"] - (p[2] - 0.1)) < 1e-15
assert len(s["partition"]["q2"]) == 2 and len(s["reduced"]["h"]) == 7 and len(s["reduced"]["h"][0]) == 5
print("model --surface ok: q2 =", s["partition"]["q2"])
PY

# Refusals: one line on stderr, exit 2, naming the link or joint.
refuse() {  # WORD ARGS...
  local word=$1; shift
  set +e
  err=$("$BIN" model "$@" 2>&1 >/dev/null)
  rc=$?
  set -e
  [ "$rc" -eq 2 ] || { echo "expected exit 2, got $rc: $err"; exit 1; }
  [ "$(printf '%s\n' "$err" | wc -l)" -eq 1 ] || { echo "expected one line: $err"; exit 1; }
  case "$err" in *"$word"*) ;; *) echo "error does not name $word: $err"; exit 1;; esac
  echo "refused ok: $err"
}
refuse no_such_link --urdf "$ROOT/config/arm4dof.urdf" --tool no_such_link --q 0,0,0,0
# The right finger as the tool puts the mimic joint panda_finger_joint2 on the chain.
refuse "'panda_finger_joint2'" --urdf "$ROOT/config/robots/panda/panda.urdf" --tool panda_rightfinger --q 0,0,0,0,0,0,0,0
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
sed 's/name="panda_joint8" type="fixed"/name="panda_joint8" type="planar"/' "$ROOT/config/robots/panda/panda.urdf" >"$tmp/planar.urdf"
refuse "'panda_joint8'" --urdf "$tmp/planar.urdf" --tool panda_hand_tcp --q 0,0,0,0,0,0,0
refuse "'panda_joint3'" --urdf "$ROOT/config/robots/panda/panda.urdf" --tool panda_hand_tcp --q 0,0,0,0,0,0,0 --lock panda_joint3=0.1
refuse "sphere" --urdf "$ROOT/config/robots/panda/panda.urdf" --tool panda_hand_tcp --q 0,0,0,0,0,0,0 --surface "sphere:0,0,0,-1"
