"""MAVLink side of the project (pymavlink; no ROS): the vehicle protocol and its UDP links.

pymavlink picks MAVLink 1 or 2 when it is first imported, from MAVLINK20; this package sets it first, so
import pymavlink through here (``from aerostat_ros.mavlink import mavlink2``).  The dialect is pymavlink's ``all``:
common plus the development messages of the standard modes protocol (AVAILABLE_MODES, CURRENT_MODE)."""

import os

os.environ["MAVLINK20"] = "1"

from pymavlink.dialects.v20 import all as mavlink2  # noqa: E402

__all__ = ["mavlink2"]
