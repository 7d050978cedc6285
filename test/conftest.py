"""Test-wide settings: ROS 2 traffic stays on this machine, in a domain of its own, logs in the work tree."""

import os
import random
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(random.Random(os.getpid()).randint(100, 200)))
os.environ.setdefault("ROS_LOG_DIR", str(ROOT / "log" / "ros"))
os.environ.setdefault("ROS_PYTHON_CHECK_FIELDS", "1")
