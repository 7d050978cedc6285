"""The items of a mission (each seq of a MAVLink mission is one), checked as they are made, and the check of a
whole mission (its size, its jumps), without ROS or MAVLink.  Positions are NED metres from the local origin."""

from __future__ import annotations

import math
from dataclasses import dataclass

from aerostat_ros.validation import MAX_POSITION_M, checked_vector

MAX_MISSION_ITEMS = 1000


class MissionRejected(ValueError):
    """A mission item or a whole mission that cannot be flown; ``result`` names why (see mission.py)."""

    def __init__(self, text, result="invalid"):
        super().__init__(text)
        self.result = result


def checked_position(name, values) -> tuple:
    """A position (NED, m) from outside, within MAX_POSITION_M; MissionRejected naming it."""
    return tuple(checked_vector(name, values, 3, MAX_POSITION_M, MissionRejected).tolist())


def checked_yaw(value):
    """A yaw (rad) from outside, or None; MissionRejected (param4) beyond +-100 rad."""
    if value is None:
        return None
    v = float(value)
    if not math.isfinite(v) or abs(v) > 100.0:
        raise MissionRejected(f"yaw {value!r} rad", "param4")
    return v


@dataclass(frozen=True)
class Waypoint:
    """NAV_WAYPOINT: fly to a position, hold there ``hold_s``, within an acceptance radius, at a yaw."""
    position_ned_m: tuple
    hold_s: float = 0.0
    acceptance_radius_m: float | None = None     # None: the navigator's wp_radius_m
    yaw_rad: float | None = None                 # None: the heading of the leg

    def __post_init__(self):
        object.__setattr__(self, "position_ned_m", checked_position("waypoint", self.position_ned_m))
        if not (math.isfinite(self.hold_s) and 0.0 <= self.hold_s <= 86_400.0):
            raise MissionRejected(f"hold time {self.hold_s!r} s", "param1")
        r = self.acceptance_radius_m
        if r is not None and not (math.isfinite(r) and 0.0 < r <= 10_000.0):
            raise MissionRejected(f"acceptance radius {r!r} m", "param2")
        object.__setattr__(self, "yaw_rad", checked_yaw(self.yaw_rad))


@dataclass(frozen=True)
class LoiterUnlimited:
    """NAV_LOITER_UNLIM: fly to a position and hold it until the mission is moved on."""
    position_ned_m: tuple
    yaw_rad: float | None = None

    def __post_init__(self):
        object.__setattr__(self, "position_ned_m", checked_position("loiter point", self.position_ned_m))
        object.__setattr__(self, "yaw_rad", checked_yaw(self.yaw_rad))


@dataclass(frozen=True)
class LoiterTime:
    """NAV_LOITER_TIME: fly to a position and hold it ``time_s``."""
    position_ned_m: tuple
    time_s: float
    yaw_rad: float | None = None

    def __post_init__(self):
        object.__setattr__(self, "position_ned_m", checked_position("loiter point", self.position_ned_m))
        if not (math.isfinite(self.time_s) and 0.0 <= self.time_s <= 86_400.0):
            raise MissionRejected(f"loiter time {self.time_s!r} s", "param1")
        object.__setattr__(self, "yaw_rad", checked_yaw(self.yaw_rad))


@dataclass(frozen=True)
class ReturnToLaunch:
    """NAV_RETURN_TO_LAUNCH: the mission ends in RTL."""


@dataclass(frozen=True)
class ChangeSpeed:
    """DO_CHANGE_SPEED: the speed of the legs that follow (None: back to the cruise speed)."""
    speed_mps: float | None          # None: back to the cruise speed

    def __post_init__(self):
        s = self.speed_mps
        if s is not None and not (math.isfinite(s) and 0.0 < s <= 20.0):
            raise MissionRejected(f"speed {s!r} m/s", "param2")


@dataclass(frozen=True)
class Jump:
    """DO_JUMP: go on at item ``target``, ``repeat`` times (-1: for ever)."""
    target: int
    repeat: int                      # -1: for ever

    def __post_init__(self):
        if self.repeat < -1:
            raise MissionRejected(f"repeat {self.repeat}", "param2")


@dataclass(frozen=True)
class HomeItem:
    """Item 0 of a mission in ArduPilot's convention (MAVProxy's wp load, QGroundControl with an ArduPilot
    vehicle): the home position, not flown (the vehicle's home stays its own)."""


NAV_ITEMS = (Waypoint, LoiterUnlimited, LoiterTime, ReturnToLaunch)


def check_mission(items) -> tuple:
    """The items as a mission, or MissionRejected: too many, a jump out of range, or a loop that flies nowhere
    (a jump back over no navigation item would spin for ever)."""
    items = tuple(items)
    if len(items) > MAX_MISSION_ITEMS:
        raise MissionRejected(f"{len(items)} items, at most {MAX_MISSION_ITEMS}", "no_space")
    for seq, item in enumerate(items):
        if isinstance(item, HomeItem) and seq != 0:
            raise MissionRejected(f"item {seq}: only item 0 is the home position", "invalid")
        if not isinstance(item, Jump):
            continue
        if not 0 <= item.target < len(items) or item.target == seq:
            raise MissionRejected(f"item {seq}: jump to {item.target} (items 0..{len(items) - 1}, not itself)",
                                  "param1")
        if item.target < seq and not any(isinstance(i, NAV_ITEMS) for i in items[item.target:seq]):
            raise MissionRejected(f"item {seq}: jump back to {item.target} over no navigation item: a loop that "
                                  f"flies nowhere", "param1")
    loop = endless_do_loop(items)
    if loop:
        raise MissionRejected(f"items {', '.join(map(str, loop))}: jumps for ever between them without a "
                              "navigation item: a loop that flies nowhere", "param1")
    return items


def endless_do_loop(items) -> list:
    """The items of a loop the mission would run for ever without flying (or [] when there is none).

    Seen from the items that fly nothing, the mission's flow is a graph in which each has one next item: a DO item
    the one after it, an endless jump (repeat -1) its target, a counted jump the one after it (its loop ends after
    ``repeat`` turns); a navigation item, RTL and the end stop the flow.  A cycle in that graph is a loop that
    never reaches a navigation item, however it is entered (in order, by a jump, or by a set-current)."""
    def after(seq):
        item = items[seq]
        if isinstance(item, Jump) and item.repeat == -1:
            return item.target
        return seq + 1

    done = set()
    for start in range(len(items)):
        path, seq = [], start
        while 0 <= seq < len(items) and seq not in done and not isinstance(items[seq], NAV_ITEMS):
            if seq in path:
                return sorted(path[path.index(seq):])
            path.append(seq)
            seq = after(seq)
        done.update(path)
    return []
