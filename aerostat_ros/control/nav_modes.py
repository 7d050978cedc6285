"""The navigator's flight modes and what each failsafe's parameter value selects (control/navigator.py flies
them; control/failsafes.py acts on them).  No ROS or MAVLink: the MAVLink vehicle numbers them (mavlink/modes.py)."""

from __future__ import annotations

from enum import Enum


class NavMode(Enum):
    """The flight modes the navigator flies (the MAVLink vehicle numbers them as ArduPilot Blimp does)."""
    LAND = "LAND"            # all thrust to zero, disarm: the aerostat floats (its safe state)
    MANUAL = "MANUAL"        # sticks -> wrench; the controller is idle
    VELOCITY = "VELOCITY"    # sticks (or a velocity target) -> body-frame velocity and yaw rate
    LOITER = "LOITER"        # hold a position and heading; sticks and go-to move the target
    RTL = "RTL"              # fly home at the cruise speed, then loiter there
    AUTO = "AUTO"            # fly the mission
    HOLD = "HOLD"            # loiter where it is (the mission paused)


NEEDS_POSITION = (NavMode.VELOCITY, NavMode.LOITER, NavMode.RTL, NavMode.AUTO, NavMode.HOLD)
GUIDED = (NavMode.VELOCITY, NavMode.LOITER, NavMode.AUTO, NavMode.HOLD)    # where the GCS failsafe acts

FENCE_ACTIONS = {0: None, 1: NavMode.RTL, 2: NavMode.LAND}
FS_GCS_ACTIONS = {1: NavMode.RTL, 2: NavMode.LOITER}
FS_EKF_ACTIONS = {0: None, 1: NavMode.LAND, 2: NavMode.MANUAL}
FS_BATT_ACTIONS = {0: None, 1: NavMode.LAND}       # BATT_FS_LOW_ACT, BATT_FS_CRT_ACT: Blimp's None and Land
