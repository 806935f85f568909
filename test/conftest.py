"""Test session isolation: a ROS domain of its own, discovery on this machine only.

Set before anything imports rclpy; child processes (the nodes under test) inherit it.
"""

import os

os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.pop("ROS_LOCALHOST_ONLY", None)
