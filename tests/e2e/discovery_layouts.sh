#!/usr/bin/env bash
# ros_discovery_info in Humble's (Gid char[24]) and Jazzy's (16 octets) layout, checked
# with rosbags' Humble and Jazzy type stores (tests/python/discovery_layouts.py) on the
# samples our encoder produces byte for byte (crates/node/tests/discovery_layouts.rs).
# No DDS: runs in well under a second.
set -euo pipefail
cd "$(dirname "$0")/../.."
PY=${PYTHON:-.venv/bin/python}
[ -x "$PY" ] || { echo "discovery_layouts: FAIL: no python at $PY (tests/setup.sh)"; exit 1; }
"$PY" -c "import rosbags" 2>/dev/null || { echo "discovery_layouts: FAIL: $PY cannot import rosbags (tests/requirements.txt)"; exit 1; }
"$PY" tests/python/discovery_layouts.py
