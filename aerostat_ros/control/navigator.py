"""The flight modes' state machine (docs/model.md §21), without ROS or MAVLink.

The navigator sits above the controller (controller.py), as ArduPilot's mode logic sits above its position
controller: from the operator's requests (a mode, sticks, a go-to point, a mission) and the vehicle's position it
decides what the controller should fly, as one of the controller's own setpoints (its ``guidance``): idle (MANUAL:
the sticks fly the wrench), idle with a stop (LAND), a velocity, a position to hold, or a path with its speed.
Each change is a new object; the adapter (the MAVLink bridge) sends it to the controller node.  The mission items
are mission_items.py's, the fence fence.py's, the modes nav_modes.py's; the failsafes (fence, ground-station link,
position estimate) are failsafes.py's, the ground-station link's time-outs link_watch.py's.

Positions are NED metres from the fixed local origin (the odometry's); its one time base is sim time (holds, loiter
times, the sticks' integration), from ``update``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from aerostat_ros.model.geometry import rz
from aerostat_ros.param import defaults_from
from aerostat_ros.validation import checked_vector

from .params import NAV_PARAMS, NAV_PREFIX
from .controller import IdleSetpoint, PathSetpoint, PositionSetpoint, VelocitySetpoint
from .failsafes import Failsafes
from .fence import Fence
from .nav_modes import NEEDS_POSITION, NavMode
from .mission_items import (NAV_ITEMS, ChangeSpeed, HomeItem, Jump, LoiterTime, LoiterUnlimited,
                            MissionRejected, ReturnToLaunch, Waypoint, check_mission, checked_position, checked_yaw)

LOITER_MAX_LEAD_S = 10.0          # the sticks move the loiter target at most this many seconds of stick rate ahead
HOME_REACHED_M = 5.0              # RTL: within this of home it loiters there
FLOOR_ALT_M = -500.0              # no target below this, m above sea level (the Dead Sea's shore is at -430 m)
CEILING_ALT_M = 80_000.0          # nor above the model's atmosphere (model/atmosphere.py: the ISA's closed form)


# --- what the controller is to fly: the controller's own setpoints ----------------------------------------------
Guidance = IdleSetpoint | VelocitySetpoint | PositionSetpoint | PathSetpoint
NO_GUIDANCE = IdleSetpoint()


def target_of(guidance) -> tuple | None:
    """Where a guidance is going (a position, or a path's end), or None."""
    if isinstance(guidance, PositionSetpoint):
        return guidance.position_ned_m
    if isinstance(guidance, PathSetpoint):
        return guidance.waypoints_ned_m[-1]
    return None


@dataclass
@defaults_from(NAV_PARAMS, prefix=NAV_PREFIX)
class NavConfig:
    """The navigator's settings: each field's default, range and meaning are its parameter's (control/params.py
    ``NAV_PARAMS``, by its name or nav_ and its name; the bridge shows them as NAV_*, FENCE_* and FS_*)."""
    cruise_speed_mps: float              # RTL, go-to and the mission unless it says otherwise
    wp_radius_m: float                   # a waypoint is reached within this (horizontal) unless it says otherwise
    velocity_max_mps: float              # VELOCITY: a full stick forward / right
    climb_max_mps: float                 # VELOCITY: a full stick up
    yaw_rate_max_radps: float            # VELOCITY: a full yaw stick
    loiter_speed_mps: float              # LOITER: a full stick moves the target this fast
    fence_enable: bool
    fence_action: int                    # 0 report only, 1 RTL, 2 LAND
    fence_radius_m: float                # maximum distance from home, 0 = none
    fs_gcs_enable: int                   # 0 off, 1 RTL, 2 LOITER when the ground station is lost in a guided mode
    fs_gcs_timeout_s: float
    fs_ekf_action: int                   # the position estimate lost in a position mode: 0 report only, 1 LAND,
                                         # 2 MANUAL
    origin_alt_m: float = 0.0            # the NED origin's (home's) altitude above sea level: targets stay within
                                         # FLOOR_ALT_M..CEILING_ALT_M




class EventKind(Enum):
    """What an Event tells the ground stations."""
    TEXT = "text"            # value: the text (with a severity name)
    REACHED = "reached"      # value: the item's seq
    MODE = "mode"            # value: the new mode, changed by the navigator itself
    DISARM = "disarm"        # LAND: thrust off, disarm


@dataclass
class Event:
    """Something the ground stations are told (``EventKind`` says what ``value`` is)."""
    kind: EventKind
    value: object = None
    severity: str = "info"


class MissionState(Enum):
    """Where the mission stands, as MISSION_CURRENT reports it."""
    NO_MISSION = "no_mission"
    NOT_STARTED = "not_started"
    ACTIVE = "active"
    PAUSED = "paused"
    COMPLETE = "complete"


class Phase(Enum):
    """Of the current item: flying to it, or its hold (or loiter) time."""
    GO = "go"
    HOLD = "hold"


@dataclass
class MissionProgress:
    """Where the mission in flight stands: the current item, its state and phase, the jumps done."""
    current: int = 0
    state: MissionState = MissionState.NO_MISSION
    phase: Phase = Phase.GO
    hold_until_s: float = math.inf
    jumps_done: dict = field(default_factory=dict)


class Navigator(Failsafes):
    """The modes, the mission in flight, the fence and the failsafes of one vehicle; ``guidance`` is what its
    controller is to fly, ``drain_events`` what its ground stations are to be told."""

    def __init__(self, config: NavConfig | None = None):
        self.config = config or NavConfig()
        self.mode = NavMode.MANUAL
        self.guidance = NO_GUIDANCE
        self.home_ned_m = (0.0, 0.0, 0.0)
        self.mission = ()
        self.progress = MissionProgress()
        self.fence = Fence()
        self.rally = ()
        self.speed_mps = None                # a DO_CHANGE_SPEED in force (None: cruise)
        self.events = []
        self.position = None                 # the last known position (NED) and heading
        self.heading = 0.0
        self.t_s = None
        self.sticks = None                   # (forward, right, up, yaw) in -1..1, or None
        self.external_velocity = False       # VELOCITY flies an external target (not the sticks)
        self.path_heading = None             # the heading to hold at the current path's end (None: the leg's)
        self.fence_breached = ""
        self.fence_breaches = 0
        self.fence_breach_time_s = 0.0
        self.gcs_failsafe = False            # set and cleared by the link watch (link_watch.py)
        self.ekf_failsafe = False            # set and cleared by the vehicle from the estimator's status
        self.battery_failsafe = ""           # '', 'low', 'critical': set and cleared by the vehicle's battery monitor
        self.position_unavailable = ""       # why the position estimate is not good enough now ('' it is)
        self.loiter_target = None
        self.rtl_arrived = False

    # --- what the adapter reads -----------------------------------------------------------------------------
    def drain_events(self) -> list:
        out, self.events = self.events, []
        return out

    def _text(self, text, severity="info"):
        self.events.append(Event(EventKind.TEXT, text, severity))

    def _guide(self, setpoint):
        self.guidance = setpoint

    def _path(self, waypoints, speed_mps, heading_rad=None):
        self.path_heading = heading_rad
        self._guide(PathSetpoint(tuple(waypoints), speed_mps))

    @property
    def target_heading_rad(self):
        """The heading at the current target (a position's, or the path's end), or None."""
        g = self.guidance
        return g.heading_rad if isinstance(g, PositionSetpoint) else self.path_heading if isinstance(
            g, PathSetpoint) else None

    @property
    def cruise_speed_mps(self):
        return self.speed_mps or self.config.cruise_speed_mps

    # --- modes ----------------------------------------------------------------------------------------------
    def entry_refusal(self, mode: NavMode, armed: bool, position_ok: bool) -> str:
        """Why ``mode`` cannot be entered now ('' if it can)."""
        if mode in NEEDS_POSITION and (not position_ok or self.position is None):
            return "needs a position (no odometry)"
        if mode in NEEDS_POSITION and self.position_unavailable:
            return f"needs a position ({self.position_unavailable})"
        if mode == NavMode.RTL and not armed:
            return "disarmed: arm first"
        if mode == NavMode.AUTO and not any(isinstance(i, NAV_ITEMS) for i in self.mission):
            return "no mission loaded"
        return ""

    def set_mode(self, mode: NavMode, armed: bool = True, position_ok: bool = True) -> str:
        """Enter a mode; '' when done, else why not (the mode is kept)."""
        refusal = self.entry_refusal(mode, armed, position_ok)
        if refusal:
            return refusal
        self._enter(mode)
        return ""

    def _enter(self, mode: NavMode):
        previous, self.mode = self.mode, mode
        pos = self.position
        if mode == NavMode.MANUAL:
            self._guide(IdleSetpoint())
        elif mode == NavMode.LAND:
            self._guide(IdleSetpoint(stop=True))
            self.events.append(Event(EventKind.DISARM))
        elif mode == NavMode.VELOCITY:
            self.sticks = None
            self._guide(VelocitySetpoint((0.0, 0.0, 0.0)))
        elif mode in (NavMode.LOITER, NavMode.HOLD):
            self.loiter_target = np.array(pos, dtype=float)
            self._guide(PositionSetpoint(tuple(pos), self.heading))
        elif mode == NavMode.RTL:
            self.rtl_arrived = False
            self._path((self.home_ned_m,), self.cruise_speed_mps)
        elif mode == NavMode.AUTO:
            p = self.progress
            if p.state in (MissionState.NOT_STARTED, MissionState.COMPLETE):
                self._start_mission(0 if p.state == MissionState.COMPLETE else p.current)
            else:
                p.state = MissionState.ACTIVE
                self._begin_item()
        if previous == NavMode.AUTO and mode != NavMode.AUTO and self.progress.state == MissionState.ACTIVE:
            self.progress.state = MissionState.PAUSED

    def _force_mode(self, mode: NavMode, why: str):
        """A mode change the navigator makes itself (failsafe, fence, a mission's RTL)."""
        if mode == self.mode:
            return
        self._enter(mode)
        self.events.append(Event(EventKind.MODE, mode))
        if why:
            self._text(why, "warning")

    # --- operator inputs ------------------------------------------------------------------------------------
    def set_sticks(self, forward, right, up, yaw):
        """Sticks in -1..1 (None: released, after the manual-control timeout)."""
        if forward is None:
            self.sticks = None
            if self.external_velocity:
                return                   # released sticks leave an external velocity target flying
        else:
            self.sticks = tuple(max(-1.0, min(1.0, float(v))) if math.isfinite(v) else 0.0
                                for v in (forward, right, up, yaw))
            self.external_velocity = False      # the sticks take over from an external target
        if self.mode == NavMode.VELOCITY:
            self._velocity_from_sticks()

    def _velocity_from_sticks(self):
        c = self.config
        f, r, u, y = self.sticks or (0.0, 0.0, 0.0, 0.0)
        north, east = rz(c.velocity_max_mps * f, c.velocity_max_mps * r, self.heading)
        v = (north, east, -c.climb_max_mps * u)
        self._guide(VelocitySetpoint(v, c.yaw_rate_max_radps * y))

    def velocity_target(self, velocity_ned_mps, yaw_rate_radps) -> str:
        """An external velocity target (VELOCITY mode only); '' accepted, else why not.  Its age is the link
        watch's to check (``expire_velocity_target``)."""
        if self.mode != NavMode.VELOCITY:
            return f"velocity targets are flown in VELOCITY, not {self.mode.value}"
        v = checked_vector("velocity target", velocity_ned_mps, 3, 20.0, MissionRejected)
        yr = float(yaw_rate_radps)
        if not (math.isfinite(yr) and abs(yr) <= 2.0):
            raise MissionRejected(f"yaw rate {yaw_rate_radps!r} rad/s")
        self.external_velocity = True
        self._guide(VelocitySetpoint(tuple(v.tolist()), yr))
        return ""

    def expire_velocity_target(self):
        """The external velocity target has grown too old: back to the sticks (zero when released)."""
        if self.external_velocity:
            self.external_velocity = False
            if self.mode == NavMode.VELOCITY:
                self._velocity_from_sticks()

    def go_to(self, position_ned_m, heading_rad=None, speed_mps=None, change_mode=True, armed=True,
              position_ok=True) -> str:
        """Fly to a point and loiter there (DO_REPOSITION, a position target); '' accepted, else why not."""
        target = self._within_altitudes("target", checked_position("target", position_ned_m))
        if heading_rad is not None:
            heading_rad = checked_yaw(heading_rad)
        if speed_mps is not None and not (math.isfinite(speed_mps) and 0.0 < speed_mps <= 20.0):
            raise MissionRejected(f"speed {speed_mps!r} m/s")
        if self.mode != NavMode.LOITER:
            if not change_mode:
                return f"a go-to moves the LOITER target; the mode is {self.mode.value} (ask for the mode change)"
            refusal = self.set_mode(NavMode.LOITER, armed, position_ok)
            if refusal:
                return refusal
        self.loiter_target = np.array(target)
        heading = self.heading if heading_rad is None else heading_rad
        self._path((target,), speed_mps or self.cruise_speed_mps, heading)
        return ""

    def set_home(self, position_ned_m):
        self.home_ned_m = checked_position("home", position_ned_m)
        if self.mode == NavMode.RTL:
            self._enter(NavMode.RTL)

    def set_speed(self, speed_mps):
        """DO_CHANGE_SPEED: the speed of go-to, RTL and the mission (None: back to cruise)."""
        ChangeSpeed(speed_mps)
        self.speed_mps = speed_mps
        g = self.guidance
        if isinstance(g, PathSetpoint):
            self._path(g.waypoints_ned_m, self.cruise_speed_mps, self.path_heading)

    # --- missions -------------------------------------------------------------------------------------------
    def _within_altitudes(self, name, position_ned_m) -> tuple:
        """A position whose altitude is neither below the ground nor above the model's atmosphere; MissionRejected
        naming it otherwise (as a target over 1000 km away is refused)."""
        alt = self.config.origin_alt_m - position_ned_m[2]
        if alt < FLOOR_ALT_M:
            raise MissionRejected(f"{name}: {alt:.0f} m above sea level is below the ground ({FLOOR_ALT_M:g} m)", "z")
        if alt > CEILING_ALT_M:
            raise MissionRejected(f"{name}: {alt:.0f} m above sea level is above the model's atmosphere "
                                  f"({CEILING_ALT_M:g} m)", "z")
        return position_ned_m

    def load_mission(self, items):
        """A new mission (checked); it starts from item 0.  In AUTO it is flown at once."""
        for k, item in enumerate(items):
            if getattr(item, "position_ned_m", None) is not None:
                self._within_altitudes(f"item {k}", item.position_ned_m)
        self.mission = check_mission(items)
        self.progress = MissionProgress(state=MissionState.NOT_STARTED if self.mission else MissionState.NO_MISSION)
        if self.mode == NavMode.AUTO:
            if any(isinstance(i, NAV_ITEMS) for i in self.mission):
                self._start_mission(0)
            else:
                self._force_mode(NavMode.HOLD, "Mission cleared: HOLD")

    def load_fence(self, fence: Fence):
        self.fence = fence

    def load_rally(self, points):
        """The rally points RTL may go to (the mission protocol's RALLY list)."""
        self.rally = tuple(points)

    def take_position_estimate(self, unavailable: str):
        """Why the position estimate is not good enough now ('' when it is): the position modes wait for it."""
        self.position_unavailable = unavailable

    def start_mission(self, first=0, armed=True, position_ok=True) -> str:
        if not armed:
            return "disarmed: arm first"
        if not 0 <= first < len(self.mission):
            return f"item {first} is not in the mission (0..{len(self.mission) - 1})"
        refusal = self.entry_refusal(NavMode.AUTO, armed, position_ok)
        if refusal:
            return refusal
        self.mode = NavMode.AUTO
        self.events.append(Event(EventKind.MODE, NavMode.AUTO))
        self._start_mission(first)
        return ""

    def set_current(self, seq) -> str:
        if not 0 <= seq < len(self.mission):
            return f"item {seq} is not in the mission (0..{len(self.mission) - 1})"
        p = self.progress
        p.current, p.phase, p.hold_until_s = seq, Phase.GO, math.inf
        if p.state == MissionState.COMPLETE:
            p.state = MissionState.NOT_STARTED
        if self.mode == NavMode.AUTO:
            p.state = MissionState.ACTIVE
            self._begin_item()
        return ""

    def _start_mission(self, first):
        self.progress = MissionProgress(current=first, state=MissionState.ACTIVE)
        self.speed_mps = None
        self._begin_item()

    def _begin_item(self):
        """Guidance for the current item; DO items run at once (a bounded number per call)."""
        p = self.progress
        for _ in range(len(self.mission) + 1):
            if p.current >= len(self.mission):
                self._complete()
                return
            item = self.mission[p.current]
            p.phase, p.hold_until_s = Phase.GO, math.inf
            if isinstance(item, ChangeSpeed):
                self.speed_mps = item.speed_mps
                self._reached_and_next()
                continue
            if isinstance(item, HomeItem):              # ArduPilot's item 0: not flown, not reported
                p.current += 1
                continue
            if isinstance(item, Jump):
                done = p.jumps_done.get(p.current, 0)
                if item.repeat == -1 or done < item.repeat:
                    p.jumps_done[p.current] = done + 1
                    p.current = item.target
                else:
                    p.current += 1
                continue
            if isinstance(item, ReturnToLaunch):
                self.events.append(Event(EventKind.REACHED, p.current))
                p.state = MissionState.COMPLETE
                self._force_mode(NavMode.RTL, "Mission: return to launch")
                return
            self._path((item.position_ned_m,), self.cruise_speed_mps, item.yaw_rad)
            return
        self._complete()          # only DO items left within the bound: nothing more to fly

    def _reached_and_next(self):
        self.events.append(Event(EventKind.REACHED, self.progress.current))
        self.progress.current += 1

    def _complete(self):
        p = self.progress
        p.state = MissionState.COMPLETE
        p.current = max(0, len(self.mission) - 1)
        self._text("Mission complete: holding at the last point")
        target = target_of(self.guidance) or self.position
        if target is not None:
            self._guide(PositionSetpoint(tuple(target), self.heading))

    def _fly_mission(self, t_s):
        p = self.progress
        if p.state != MissionState.ACTIVE or p.current >= len(self.mission):
            return
        item = self.mission[p.current]
        if not isinstance(item, (Waypoint, LoiterUnlimited, LoiterTime)):
            return
        target = np.asarray(item.position_ned_m)
        if p.phase == Phase.GO:
            radius = getattr(item, "acceptance_radius_m", None) or self.config.wp_radius_m
            if math.hypot(*(target - self.position)[:2]) >= radius:
                return
            self.events.append(Event(EventKind.REACHED, p.current))
            wait = {Waypoint: lambda: item.hold_s, LoiterTime: lambda: item.time_s,
                    LoiterUnlimited: lambda: math.inf}[type(item)]()
            if wait > 0.0:
                p.phase, p.hold_until_s = Phase.HOLD, t_s + wait
                heading = item.yaw_rad if item.yaw_rad is not None else self.heading
                self._guide(PositionSetpoint(tuple(target), heading))
                return
            p.current += 1
            self._begin_item()
        elif t_s >= p.hold_until_s:
            p.current += 1
            self._begin_item()

    # --- the periodic update ----------------------------------------------------------------------------------
    def update(self, t_s, position_ned_m, heading_rad, armed=True):
        """A new position (NED) and heading at sim time t_s: missions advance, the fence is checked, the sticks
        move the loiter target."""
        pos = np.asarray(position_ned_m, dtype=float)
        if pos.shape != (3,) or not np.all(np.isfinite(pos)) or not math.isfinite(heading_rad):
            return
        dt = 0.0 if self.t_s is None else min(max(t_s - self.t_s, 0.0), 1.0)
        self.t_s, self.position, self.heading = t_s, pos, float(heading_rad)
        if self.mode == NavMode.AUTO:
            self._fly_mission(t_s)
        elif self.mode == NavMode.RTL and not self.rtl_arrived:
            if math.hypot(*(pos - np.asarray(self.home_ned_m))[:2]) < HOME_REACHED_M:
                self.rtl_arrived = True
                self._text("RTL: home reached, loitering")
        elif self.mode == NavMode.LOITER:
            g = self.guidance
            if self.sticks is not None and any(self.sticks[:3]) and dt > 0:
                self._move_loiter_target(dt)
            elif isinstance(g, PathSetpoint) and math.hypot(*(pos - np.asarray(g.waypoints_ned_m[-1]))[:2]) < \
                    self.config.wp_radius_m:        # a go-to arrived: hold there, at its heading
                self._guide(PositionSetpoint(g.waypoints_ned_m[-1], self.path_heading))
        self._check_fence(t_s, pos, armed)

    def _move_loiter_target(self, dt):
        c = self.config
        f, r, u, _ = self.sticks
        step = c.loiter_speed_mps * dt * np.array([*rz(f, r, self.heading), -u])
        target = self.loiter_target + step
        lead = target - self.position
        limit = c.loiter_speed_mps * LOITER_MAX_LEAD_S
        if np.linalg.norm(lead) > limit:
            target = self.position + lead * (limit / np.linalg.norm(lead))
        self.loiter_target = target
        heading = self.target_heading_rad
        self._guide(PositionSetpoint(tuple(target.tolist()), heading if heading is not None else self.heading))
