"""Whether the loop the vehicle flies in keeps up, from the other nodes' /diagnostics values: the simulator's pace
(falling behind the real-time factor it is set to, on a machine that cannot keep up) and the controller's
odometry (stale: it sends a zero request).  Each change goes to the ground stations once, as STATUSTEXT; a stale
controller also clears the control bits of SYS_STATUS (present once a controller has been heard)."""

from __future__ import annotations

import math

from . import mavlink2 as mav
from .telemetry import TelemetryRejected

# SYS_STATUS: the controller's loops (altitude, horizontal position, heading)
CONTROL_BITS = (mav.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL | mav.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
                | mav.MAV_SYS_STATUS_SENSOR_YAW_POSITION)


def _flag(values: dict, key: str) -> bool:
    text = values.get(key, "false")
    if text not in ("true", "false"):
        raise TelemetryRejected(f"{key} {text!r} is neither true nor false")
    return text == "true"


def _factor(values: dict, key: str) -> float:
    try:
        x = float(values.get(key, "0"))
    except (TypeError, ValueError):
        raise TelemetryRejected(f"{key} {values.get(key)!r} is no number") from None
    if not (math.isfinite(x) and 0.0 <= x <= 1e6):
        raise TelemetryRejected(f"{key} {x!r} is not a real-time factor")
    return x


class LoopHealth:
    """The simulator's pace and the controller's odometry, as told by their /diagnostics; ``say(text, severity)``
    queues a STATUSTEXT."""

    def __init__(self, say):
        self.say = say
        self.sim_behind = False
        self.controller_seen = False
        self.controller_stale = False

    def take_sim(self, values: dict):
        behind = _flag(values, "falling_behind")
        achieved = _factor(values, "real_time_factor_achieved")
        if behind and not self.sim_behind:
            self.say(f"Sim falling behind: RTF {achieved:.2f} (lower SIM_RTF)", mav.MAV_SEVERITY_WARNING)
        elif self.sim_behind and not behind:
            self.say("Sim keeping pace again", mav.MAV_SEVERITY_INFO)
        self.sim_behind = behind

    def take_controller(self, values: dict):
        stale = _flag(values, "stale")
        self.controller_seen = True
        if stale and not self.controller_stale:
            self.say("Controller: odometry stale, zero thrust", mav.MAV_SEVERITY_ERROR)
        elif self.controller_stale and not stale:
            self.say("Controller: odometry back", mav.MAV_SEVERITY_INFO)
        self.controller_stale = stale

    def control_bits(self) -> tuple:
        """SYS_STATUS's (present, enabled, healthy) bits of the controller's loops."""
        if not self.controller_seen:
            return 0, 0, 0
        return CONTROL_BITS, CONTROL_BITS, 0 if self.controller_stale else CONTROL_BITS

    def problem(self) -> str:
        """What is wrong, for /diagnostics ('' when nothing)."""
        if self.controller_stale:
            return "controller: odometry stale, zero thrust"
        if self.sim_behind:
            return "simulator falling behind its real-time factor"
        return ""
