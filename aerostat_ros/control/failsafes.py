"""The navigator's failsafes (a mixin of control/navigator.py's Navigator), without ROS or MAVLink: the fence
(its polygons and circles, fence.py, and the distance from home), the ground-station link (its time-outs:
link_watch.py), the position estimate (the EKF failsafe, as ArduPilot's) and the battery (its levels are the battery
monitor's: mavlink/battery.py).  Each breach or loss is told once,
acted on as its action parameter says, and cleared when it ends; ``failsafe`` names the one in force."""

from __future__ import annotations

import math

import numpy as np

from .nav_modes import FENCE_ACTIONS, FS_BATT_ACTIONS, FS_EKF_ACTIONS, NEEDS_POSITION, NavMode


class Failsafes:
    """The failsafe part of the Navigator; it uses its config, fence, home, mode, _text and _force_mode."""

    def _check_fence(self, t_s, pos, armed):
        c = self.config
        what = ""
        if c.fence_enable:
            what = self.fence.breach(pos[:2])
            if not what and c.fence_radius_m > 0:
                d = math.hypot(*(pos - np.asarray(self.home_ned_m))[:2])
                if d > c.fence_radius_m:
                    what = f"{d:.0f} m from home, max {c.fence_radius_m:g}"
        if what and not self.fence_breached:
            self.fence_breaches += 1
            self.fence_breach_time_s = t_s
            action = FENCE_ACTIONS.get(c.fence_action)
            act = action is not None and armed and self.mode not in (NavMode.LAND, action)
            self._text(f"Fence breach: {what}" + (f": {action.value}" if act else ""), "critical")
            if act:
                self._force_mode(action, "")
        elif not what and self.fence_breached:
            self._text("Fence: back inside")
        self.fence_breached = what

    # --- the ground-station link (its time-outs: link_watch.py) ----------------------------------------------
    def gcs_lost(self, action: NavMode, silent_s: float, act: bool = True):
        """The GCS failsafe: the ground station silent for ``silent_s``; ``action`` unless ``act`` is False (a
        LOITER failsafe while loitering)."""
        self.gcs_failsafe = True
        self._text(f"GCS failsafe: no heartbeat for {silent_s:.1f} s: {action.value}", "critical")
        if act:
            self._force_mode(action, "")

    def gcs_back(self):
        self.gcs_failsafe = False
        self._text("GCS failsafe cleared: ground station back", "notice")

    # --- the position estimate (the EKF failsafe, as ArduPilot's) ----------------------------------------------
    def ekf_lost(self, why: str):
        """The position estimate is no longer good enough: a position mode is left for fs_ekf_action's mode (none:
        report only); the failsafe stays until ``ekf_back``."""
        self.ekf_failsafe = True
        action = FS_EKF_ACTIONS.get(self.config.fs_ekf_action)
        acting = action is not None and self.mode in NEEDS_POSITION
        self._text(f"EKF failsafe: {why}" + (f": {action.value}" if acting else ""), "critical")
        if acting:
            self._force_mode(action, "")

    def ekf_back(self, why: str = "position estimate good again", cleared: bool = True):
        """The EKF failsafe ends: cleared (the estimate good again, a notice), or only over (disarmed with the
        estimate still bad: a warning that says so)."""
        self.ekf_failsafe = False
        if cleared:
            self._text(f"EKF failsafe cleared: {why}", "notice")
        else:
            self._text(f"EKF failsafe over: {why}", "warning")

    # --- the battery (its levels: the battery monitor, mavlink/battery.py) --------------------------------------
    def battery_failsafe_rose(self, level: str, why: str, action_number: int, armed: bool):
        """The battery is ``level`` ('low', 'critical'): told, and its action's mode entered (none: report only;
        LAND only once)."""
        self.battery_failsafe = level
        action = FS_BATT_ACTIONS.get(action_number)
        act = action is not None and armed and self.mode != action
        self._text(f"Battery failsafe: {level}: {why}" + (f": {action.value}" if act else ""), "critical")
        if act:
            self._force_mode(action, "")

    def battery_failsafe_cleared(self):
        self.battery_failsafe = ""
        self._text("Battery failsafe cleared", "notice")

    @property
    def failsafe(self) -> str:
        """The failsafe in force ('' none)."""
        if self.battery_failsafe:
            return f"battery {self.battery_failsafe}"
        if self.ekf_failsafe:
            return "position estimate lost"
        if self.gcs_failsafe:
            return "ground station lost"
        if self.fence_breached:
            return f"fence: {self.fence_breached}"
        return ""
