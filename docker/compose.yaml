# hybrid-smc: the simulator and the controller in two containers, talking ROS 2 (DDS)
# over the compose network `dds`.
#
#   docker compose -f docker/compose.yaml up                      sim + controller
#   docker compose -f docker/compose.yaml --profile demo up --exit-code-from demo
#                                                                 + a monitor printing convergence
#   docker compose -f docker/compose.yaml --profile ros2 run --rm ros2 \
#       ros2 topic pub --once /hybrid_smc/force_setpoint std_msgs/msg/Float64 "{data: 15.0}"
#
# Environment: ROS_DOMAIN_ID (default 0); the scenario = the nodes' parameter files
# HSMC_SIM_PARAMS / HSMC_CONTROLLER_PARAMS (default config/sim.yaml, config/controller.yaml:
# the paper scenario); HSMC_SIM_ARGS / HSMC_CONTROLLER_ARGS (extra ROS arguments);
# HSMC_CONFIG_DIR (mounted at /opt/hybrid-smc/config, default ../config); HSMC_DEMO_FORCE;
# RUST_LOG; HSMC_TAG (image tag). See docker/README.md.
# Offline (no registry): docker/build-offline.sh, then add -f docker/compose.offline.yaml.
# Needs docker compose v2, or docker-compose >= 1.28 (profiles).

x-node: &node
  image: hybrid-smc/hybrid-smc:${HSMC_TAG:-latest}
  build:
    context: ..
    dockerfile: docker/Dockerfile
  init: true
  environment:
    ROS_DOMAIN_ID: ${ROS_DOMAIN_ID:-0}
    RUST_LOG: ${RUST_LOG:-info,rustdds=error,ros2_client=warn}
    NO_COLOR: "1"
  volumes:
    # the image carries the config at /opt/hybrid-smc/config; this mount overrides it
    - ${HSMC_CONFIG_DIR:-../config}:/opt/hybrid-smc/config:ro
  networks: [dds]
  stop_signal: SIGTERM
  stop_grace_period: 5s
  restart: "no"

services:
  sim:
    <<: *node
    hostname: sim
    # a string command is split like a shell would (after ${...} substitution)
    command: >-
      sim --ros-args --params-file ${HSMC_SIM_PARAMS:-config/sim.yaml} ${HSMC_SIM_ARGS:-}

  controller:
    <<: *node
    hostname: controller
    depends_on: [sim]
    # SCHED_FIFO for the control thread (rt.priority, tried by default; CAP_SYS_NICE
    # needs no rtprio ulimit, which some engines refuse to raise); without it the
    # controller logs a warning and runs normally scheduled
    cap_add: [SYS_NICE]
    command: >-
      controller --ros-args --params-file ${HSMC_CONTROLLER_PARAMS:-config/controller.yaml}
      ${HSMC_CONTROLLER_ARGS:-}

  # Prints convergence (from /hybrid_smc/state, /wrench, /joint_states), exits 0 when
  # converged. HSMC_DEMO_FORCE=N: then publish a new force setpoint and wait for it too.
  demo:
    image: hybrid-smc/pypeer:${HSMC_TAG:-latest}
    build:
      context: .
      dockerfile: peer.Dockerfile
    profiles: [demo]
    init: true
    depends_on: [sim, controller]
    environment:
      ROS_DOMAIN_ID: ${ROS_DOMAIN_ID:-0}
      HSMC_DEMO_FORCE: ${HSMC_DEMO_FORCE:-}
    entrypoint: ["/bin/sh", "-c"]
    command:
      - exec python3 /opt/hybrid-smc/peer/monitor.py --timeout 120 $${HSMC_DEMO_FORCE:+--then-force $$HSMC_DEMO_FORCE}
    networks: [dds]

  # ROS 2 Jazzy command line (Fast DDS, ROS 2's default RMW):
  #   docker compose -f docker/compose.yaml --profile ros2 run --rm ros2            (a shell)
  #   ... run --rm ros2 ros2 topic echo /wrench
  ros2:
    image: ros:jazzy-ros-core
    profiles: [ros2]
    environment:
      ROS_DOMAIN_ID: ${ROS_DOMAIN_ID:-0}
    command: ["bash"]
    stdin_open: true
    tty: true
    networks: [dds]

networks:
  dds:
    driver: bridge
