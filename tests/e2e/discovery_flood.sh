#!/usr/bin/env bash
# Forged SPDP from 100,000 random GUID prefixes against the controller (issue 11), under
# netns-run: RSS bounded during the flood and back within 10 MB of quiet after it, the
# controller keeps answering; unknown prefixes beyond the table size / admission rate are
# ignored and counted (/diagnostics dds.participants_ignored). docs/SAFETY.md has the
# figures with RUSTDDS_MAX_PARTICIPANTS=0 RUSTDDS_NEW_PARTICIPANTS_PER_S=0 (upstream).
. "$(dirname "$0")/lib/env.sh"
need_peer
run_peer 120 30 discovery_flood.py --logdir "$LOGDIR" "$@"
