# Override for machines that cannot pull images: the images built by
# docker/build-offline.sh, and an internal network (no route off the machine).
#
#   docker/build-offline.sh
#   sudo docker/offline-net.sh up          # allow multicast inside the internal bridge (see README)
#   docker-compose -f docker/compose.yaml -f docker/compose.offline.yaml up
#
# Docker drops multicast on `internal: true` bridges (its isolation rule drops every
# packet whose destination is outside the subnet, and 239.255.0.1 is), and DDS
# discovery (SPDP) is multicast: docker/offline-net.sh inserts one DOCKER-USER rule
# accepting multicast that enters AND leaves this one bridge, hence the fixed bridge name.
services:
  sim:
    image: hybrid-smc/runtime:local
  controller:
    image: hybrid-smc/runtime:local
  demo:
    image: hybrid-smc/pypeer:local
  # the ROS 2 CLI image cannot be built offline; for scripting use the Python peer:
  #   docker-compose ... --profile peer run --rm peer python3
  peer:
    image: hybrid-smc/pypeer:local
    profiles: [peer]
    init: true
    environment:
      ROS_DOMAIN_ID: ${ROS_DOMAIN_ID:-0}
    networks: [dds]

networks:
  dds:
    internal: true
    driver_opts:
      com.docker.network.bridge.name: ${HSMC_BRIDGE:-hsmc-dds0}
