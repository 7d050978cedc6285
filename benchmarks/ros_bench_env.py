"""What the benchmarks that start nodes share: ROS traffic on this machine, in a domain of their own, logs in the
work tree, and the test helpers (NodeProcess, Probe, the ground station) importable.  Import it first."""

import os
import random
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "test"))
os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(random.randint(201, 230)))
os.environ.setdefault("ROS_LOG_DIR", str(ROOT / "log" / "ros"))


def cpu_seconds(pid) -> float:
    """User plus system CPU seconds a process has used (Linux /proc)."""
    fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
