"""The ground-station link on the wall clock, without ROS or MAVLink: the GCS failsafe (a ground station heard
once, then silent for fs_gcs_timeout_s while armed in a guided mode: the configured action) and the age of an
external velocity target (older than VELOCITY_TARGET_TIMEOUT_S: zero velocity).  Its one time base is the caller's
clock, the vehicle's; the navigator it acts on runs on sim time."""

from __future__ import annotations

from .nav_modes import FS_GCS_ACTIONS, GUIDED, NavMode
from .navigator import Navigator

VELOCITY_TARGET_TIMEOUT_S = 1.0   # an external velocity target older than this becomes zero velocity


class LinkWatch:
    """Watches one vehicle's ground-station link and tells its navigator."""

    def __init__(self, nav: Navigator):
        self.nav = nav
        self.last_heartbeat_s = None
        self.velocity_target_s = None

    def heartbeat(self, now_s: float):
        """A ground station's HEARTBEAT, now."""
        self.last_heartbeat_s = now_s
        if self.nav.gcs_failsafe:
            self.nav.gcs_back()

    def velocity_target(self, now_s: float):
        """An external velocity target was accepted now."""
        self.velocity_target_s = now_s

    def check(self, now_s: float, armed: bool):
        """The time-outs, at ``now_s``."""
        nav = self.nav
        if self.velocity_target_s is not None and now_s - self.velocity_target_s > VELOCITY_TARGET_TIMEOUT_S:
            self.velocity_target_s = None
            nav.expire_velocity_target()
        action = FS_GCS_ACTIONS.get(nav.config.fs_gcs_enable)
        if (action is None or nav.gcs_failsafe or self.last_heartbeat_s is None or not armed
                or now_s - self.last_heartbeat_s <= nav.config.fs_gcs_timeout_s or nav.mode not in GUIDED):
            return
        nav.gcs_lost(action, now_s - self.last_heartbeat_s, act=not (action == NavMode.LOITER
                                                                      and nav.mode == NavMode.LOITER))
