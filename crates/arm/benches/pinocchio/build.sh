#!/usr/bin/env bash
# Builds bench_reduced.cpp (this directory) against the PyPI wheel `pin` 4.1.0 in a venv of
# its own, with the flags of ../shared/tools/anchors/build-pinocchio-bench (that anchor's
# program is fixed to 4 joints and the frame tool0), then checks the binary against the
# stored Pinocchio reference (crates/arm/tests/data/pinocchio_panda.json, sample 0) so an
# Eigen ABI mismatch cannot go unnoticed.
#   crates/arm/benches/pinocchio/build.sh OUTDIR   -> OUTDIR/bench_reduced
# About 2 minutes and 1.5 GB of memory on 2 cores.
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
ROOT="$(cd "$HERE/../../../.." && pwd)"
OUT="${1:?usage: build.sh OUTDIR}"
mkdir -p "$OUT"
[ -x "$OUT/venv/bin/python" ] || python3 -m venv "$OUT/venv"
"$OUT/venv/bin/pip" install -q pin==4.1.0 numpy==2.4.6 cmeel-eigen==3.4.1 cmeel-urdfdom-headers==3.0.0
P="$("$OUT/venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/cmeel.prefix"
g++ -std=c++17 -O3 -DNDEBUG \
  -DEIGEN_MAX_ALIGN_BYTES=16 -DEIGEN_MAX_STATIC_ALIGN_BYTES=16 -DEIGEN_MALLOC_ALREADY_ALIGNED=1 \
  -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 \
  -DPINOCCHIO_WITH_URDFDOM -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3 \
  -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0 -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0 \
  -I"$P/include" -I"$P/include/eigen3" -I"$P/include/urdfdom" -I"$P/include/urdfdom_headers" -w \
  "$HERE/bench_reduced.cpp" -o "$OUT/bench_reduced" \
  -L"$P/lib" -Wl,-rpath,"$P/lib" -lpinocchio_parsers -lpinocchio_default \
  -lurdfdom_model -lboost_serialization -lboost_filesystem
REF="$ROOT/crates/arm/tests/data/pinocchio_panda.json"
python3 - "$OUT/bench_reduced" "$ROOT" "$REF" <<'PY'
import json, subprocess, sys
exe, root, ref = sys.argv[1:4]
r = json.load(open(ref)); meta = r["meta"]; s = r["samples"][0]
locks = [f"{k}={v!r}" for k, v in meta["locked"].items()]
inp = " ".join(repr(x) for x in s["q"] + s["v"])
out = subprocess.run([exe, f"{root}/{meta['urdf']}", meta["tool_frame"], *locks, "--check"], input=inp,
                     capture_output=True, text=True, check=True).stdout.split()
n = len(s["q"]); vals = [float(x) for x in out]
M = [row for row in s["M"]]
err = max(max(abs(vals[i * n + j] - M[i][j]) for i in range(n) for j in range(n)),
          max(abs(vals[n * n + i] - s["nle"][i]) for i in range(n)))
assert err < 1e-12, f"bench_reduced disagrees with the stored Pinocchio reference: {err:e}"
print(f"bench_reduced check against {ref.split('/')[-1]} sample 0: max |err| {err:.1e}")
PY
echo "built $OUT/bench_reduced"
