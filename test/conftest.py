"""Test-session setup: an own ROS domain per session and localhost-only discovery.

This runs before any test imports rclpy, so every node spun in the suite lives in a DDS
domain no other session on the machine uses.
"""

import os

os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("MPLBACKEND", "Agg")
