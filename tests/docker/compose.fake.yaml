# Harness self-test only: replaces the Rust nodes by tests/docker/fake_node.py in the
# Python peer image (same topics and types). Used by `tests/docker/run.sh --fake`.
services:
  sim:
    image: hybrid-smc/pypeer:local
    entrypoint: ["python3", "/tests/fake_node.py"]
    command: ["sim"]
    volumes:
      - ../tests/docker:/tests:ro
  controller:
    image: hybrid-smc/pypeer:local
    entrypoint: ["python3", "/tests/fake_node.py"]
    command: ["controller"]
    volumes:
      - ../tests/docker:/tests:ro
