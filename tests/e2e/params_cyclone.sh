#!/usr/bin/env bash
# The rcl_interfaces parameter services of both nodes in rmw_cyclonedds' request layout
# (what `ros2 param list/get/set/describe` do on rmw_cyclonedds_cpp), real processes under
# netns-run: a Cyclone DDS client (16-byte {guid, seq} request header, services QoS) lists,
# gets, sets a live gain (get returns it, /parameter_events carries it, the control thread
# applies it, the loop converges again), is refused out-of-range values with the range in
# the reason, describes, gets types, sets atomically (a pair invalid together is refused
# whole); `hybrid-smc param` (Fast DDS layout) is answered alongside; every request gets
# exactly one reply and is executed once, in its layout (node logs)
# (tests/python/params_cyclone.py). Extra arguments go to the peer: `--expect-guid-xor 1`
# must make it fail. ≈ 15 s; bounded: 150 s.
. "$(dirname "$0")/lib/env.sh"
need_peer
run_peer 150 25 params_cyclone.py --logdir "$LOGDIR" "$@"
