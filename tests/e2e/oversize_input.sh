#!/usr/bin/env bash
# 8 MB samples on every input of the controller (issue 11), under netns-run: each refused
# by RustDDS before decoding or allocating, counted (/diagnostics rejected.<input>_oversize),
# the controller's RSS back within 10 MB of quiet. RUSTDDS_MAX_SAMPLE_BYTES=0 reproduces
# the finding (docs/SAFETY.md).
. "$(dirname "$0")/lib/env.sh"
need_peer
run_peer 120 30 oversize_input.py --logdir "$LOGDIR" "$@"
