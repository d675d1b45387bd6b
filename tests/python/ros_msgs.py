"""The ROS 2 message types for the test peers: re-exported from docker/peer/hsmc_dds.py,
the one copy (the docker peer image is built from docker/ alone, so the types live there)."""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "docker", "peer"))

from hsmc_dds import *  # noqa: E402,F401,F403
