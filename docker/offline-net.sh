#!/usr/bin/env bash
# offline-net.sh up|down|status [BRIDGE]   (root; BRIDGE default $HSMC_BRIDGE or hsmc-dds0)
#
# Docker drops multicast on `internal: true` bridge networks: for an internal network
# it installs   -A DOCKER-ISOLATION-STAGE-1 ! -d <subnet> -i <bridge> -j DROP
# and DDS discovery (SPDP) goes to 239.255.0.1, outside every subnet, so two containers
# on an internal network never discover each other. `up` inserts ONE rule in the
# DOCKER-USER chain (the chain Docker reserves for the administrator, evaluated first)
# that accepts multicast entering and leaving the same bridge:
#     -I DOCKER-USER -i BRIDGE -o BRIDGE -d 224.0.0.0/4 -j ACCEPT
# Nothing is routed off the bridge: the network stays internal. `down` removes it.
# When Docker manages no iptables rules (no DOCKER-USER chain), nothing is needed.
set -euo pipefail
cmd=${1:-status}
br=${2:-${HSMC_BRIDGE:-hsmc-dds0}}
rule=(-i "$br" -o "$br" -d 224.0.0.0/4 -j ACCEPT -m comment --comment "hybrid-smc: DDS multicast inside $br")

ipt=""
for c in iptables iptables-legacy; do
  if command -v "$c" >/dev/null && "$c" -S DOCKER-USER >/dev/null 2>&1; then ipt=$c; break; fi
done
if [ -z "$ipt" ]; then
  echo "offline-net.sh: no DOCKER-USER chain (Docker without iptables?): nothing to do"
  exit 0
fi
case $cmd in
  up)
    "$ipt" -C DOCKER-USER "${rule[@]}" 2>/dev/null || "$ipt" -I DOCKER-USER "${rule[@]}"
    echo "offline-net.sh: multicast accepted inside bridge $br ($ipt DOCKER-USER)";;
  down)
    while "$ipt" -C DOCKER-USER "${rule[@]}" 2>/dev/null; do "$ipt" -D DOCKER-USER "${rule[@]}"; done
    echo "offline-net.sh: rule for $br removed";;
  status)
    "$ipt" -S DOCKER-USER;;
  *) echo "usage: offline-net.sh up|down|status [BRIDGE]" >&2; exit 2;;
esac
