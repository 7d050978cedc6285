"""The MAVLink mission protocol (mavlink.io/en/services/mission.html) for the three mission types, kept apart:
MISSION (what AUTO flies), FENCE (inclusion polygons and circles) and RALLY (stored, offered back).  No ROS.

Upload: MISSION_COUNT -> MISSION_REQUEST_INT(0) -> MISSION_ITEM_INT(0) -> ... -> MISSION_ACK.  Each item is
checked as it comes (an unsupported command, frame or parameter ends the transfer with the MAV_MISSION_RESULT that
says so), the whole set once complete (jumps, loops, polygons); only a complete and valid upload replaces what is
loaded.  A missing item is requested again after ITEM_TIMEOUT_S, at most ITEM_RETRIES times, then the transfer is
cancelled.  A second ground station's upload while one runs is DENIED.  Download: MISSION_REQUEST_LIST ->
MISSION_COUNT, then MISSION_REQUEST_INT (or the older MISSION_REQUEST) per item.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from aerostat_ros import frames
from aerostat_ros.control.fence import Fence
from aerostat_ros.control.mission_items import (MAX_MISSION_ITEMS, ChangeSpeed, HomeItem, Jump, LoiterTime,
                                                LoiterUnlimited, MissionRejected, ReturnToLaunch, Waypoint,
                                                check_mission)

from . import mavlink2 as mav

ITEM_TIMEOUT_S = 1.0
ITEM_RETRIES = 5
MISSION, FENCE, RALLY = mav.MAV_MISSION_TYPE_MISSION, mav.MAV_MISSION_TYPE_FENCE, mav.MAV_MISSION_TYPE_RALLY
TYPES = {MISSION: "mission", FENCE: "fence", RALLY: "rally"}
RESULTS = {"invalid": mav.MAV_MISSION_INVALID, "param1": mav.MAV_MISSION_INVALID_PARAM1,
           "param2": mav.MAV_MISSION_INVALID_PARAM2, "param3": mav.MAV_MISSION_INVALID_PARAM3,
           "param4": mav.MAV_MISSION_INVALID_PARAM4, "x": mav.MAV_MISSION_INVALID_PARAM5_X,
           "y": mav.MAV_MISSION_INVALID_PARAM6_Y, "z": mav.MAV_MISSION_INVALID_PARAM7,
           "frame": mav.MAV_MISSION_UNSUPPORTED_FRAME, "unsupported": mav.MAV_MISSION_UNSUPPORTED,
           "no_space": mav.MAV_MISSION_NO_SPACE, "sequence": mav.MAV_MISSION_INVALID_SEQUENCE}
GLOBAL_FRAMES = {mav.MAV_FRAME_GLOBAL: "amsl", mav.MAV_FRAME_GLOBAL_INT: "amsl",
                 mav.MAV_FRAME_GLOBAL_RELATIVE_ALT: "relative", mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT: "relative"}
NAV_COMMANDS = {mav.MAV_CMD_NAV_WAYPOINT, mav.MAV_CMD_NAV_LOITER_UNLIM, mav.MAV_CMD_NAV_LOITER_TIME}
MISSION_COMMANDS = NAV_COMMANDS | {mav.MAV_CMD_NAV_RETURN_TO_LAUNCH, mav.MAV_CMD_DO_CHANGE_SPEED,
                                   mav.MAV_CMD_DO_JUMP}
FENCE_COMMANDS = {mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, mav.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION}
RALLY_COMMANDS = {mav.MAV_CMD_NAV_RALLY_POINT}
COMMANDS = {MISSION: MISSION_COMMANDS, FENCE: FENCE_COMMANDS, RALLY: RALLY_COMMANDS}
MAX_ALTITUDE_M = 60_000.0


@dataclass(frozen=True)
class RawItem:
    """One item as a ground station sent it (MISSION_ITEM_INT's fields; x and y in degE7 for global frames)."""
    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int
    y: int
    z: float

    @classmethod
    def of(cls, msg):
        """From a MISSION_ITEM_INT or a (float) MISSION_ITEM."""
        if msg.get_msgId() == mav.MAVLINK_MSG_ID_MISSION_ITEM:
            scale = 1e7 if msg.frame in GLOBAL_FRAMES else 1.0
            x, y = (round(v * scale) if math.isfinite(v) and abs(v * scale) < 2 ** 31 else 2 ** 31
                    for v in (msg.x, msg.y))
        else:
            x, y = msg.x, msg.y
        return cls(msg.seq, msg.frame, msg.command, msg.current, msg.autocontinue, msg.param1, msg.param2,
                   msg.param3, msg.param4, x, y, msg.z)

    def message(self, target_system, target_component, mission_type):
        return mav.MAVLink_mission_item_int_message(
            target_system, target_component, self.seq, self.frame, self.command, self.current, self.autocontinue,
            self.param1, self.param2, self.param3, self.param4, self.x, self.y, self.z, mission_type)

    def float_message(self, target_system, target_component, mission_type):
        scale = 1e-7 if self.frame in GLOBAL_FRAMES else 1.0
        return mav.MAVLink_mission_item_message(
            target_system, target_component, self.seq, self.frame, self.command, self.current, self.autocontinue,
            self.param1, self.param2, self.param3, self.param4, self.x * scale, self.y * scale, self.z,
            mission_type)


@dataclass(frozen=True)
class Geo:
    """The local origin (the odometry's NED origin) and home's altitude, for converting items."""
    origin_lat_deg: float
    origin_lon_deg: float
    origin_alt_m: float
    home_alt_m: float


def global_position(lat_deg, lon_deg, alt_m, relative: bool, geo: Geo, what="position"):
    """NED (m) from the origin of a geodetic point (altitude AMSL, or above home when ``relative``): the one check
    and conversion for mission items, commands and targets; MissionRejected naming the field at fault."""
    if not (math.isfinite(lat_deg) and -90.0 <= lat_deg <= 90.0):
        raise MissionRejected(f"{what}: latitude {lat_deg!r}", "x")
    if not (math.isfinite(lon_deg) and -180.0 <= lon_deg <= 180.0):
        raise MissionRejected(f"{what}: longitude {lon_deg!r}", "y")
    if not (math.isfinite(alt_m) and abs(alt_m) <= MAX_ALTITUDE_M):
        raise MissionRejected(f"{what}: altitude {alt_m!r} m", "z")
    alt = alt_m + (geo.home_alt_m if relative else 0.0)
    ned = frames.geodetic_to_ned(lat_deg, lon_deg, alt, geo.origin_lat_deg, geo.origin_lon_deg, geo.origin_alt_m)
    if abs(ned[0]) > 1e6 or abs(ned[1]) > 1e6:
        raise MissionRejected(f"{what}: {lat_deg:.5f}, {lon_deg:.5f} is over 1000 km from home", "x")
    return tuple(ned.tolist())


def _position_of(item: RawItem, geo: Geo):
    """NED (m) of a global item; MissionRejected naming the field at fault."""
    kind = GLOBAL_FRAMES.get(item.frame)
    if kind is None:
        raise MissionRejected(f"item {item.seq}: frame {item.frame} (global frames only: 0, 3, 5, 6)", "frame")
    return global_position(item.x * 1e-7, item.y * 1e-7, item.z, kind == "relative", geo, f"item {item.seq}")


def _param(item, name, value, low, high, nan=None):
    """A parameter within [low, high]; NaN (unused, as MAVSDK sends) reads as ``nan``."""
    if value != value:
        return nan
    if not low <= value <= high:
        raise MissionRejected(f"item {item.seq}: {name} {value!r} outside {low:g}..{high:g}",
                              name.split()[0] if name.startswith("param") else "invalid")
    return float(value)


def convert(item: RawItem, mission_type: int, geo: Geo):
    """The navigator's item for a MISSION item, a (kind, value) for a fence or rally item; MissionRejected with
    the MAV_MISSION_RESULT's name for one that cannot be flown."""
    if item.command not in COMMANDS[mission_type]:
        raise MissionRejected(f"item {item.seq}: command {item.command} is not supported in a "
                              f"{TYPES[mission_type]} (supported: {sorted(COMMANDS[mission_type])})", "unsupported")
    c = item.command
    if c == mav.MAV_CMD_NAV_WAYPOINT:
        yaw = _param(item, "param4 yaw", item.param4, -360.0, 360.0)
        return Waypoint(_position_of(item, geo), _param(item, "param1 hold", item.param1, 0.0, 86_400.0, 0.0),
                        _param(item, "param2 acceptance radius", item.param2, 0.0, 10_000.0) or None,
                        None if yaw is None else math.radians(yaw))
    if c == mav.MAV_CMD_NAV_LOITER_UNLIM:
        yaw = _param(item, "param4 yaw", item.param4, -360.0, 360.0)
        return LoiterUnlimited(_position_of(item, geo), None if yaw is None else math.radians(yaw))
    if c == mav.MAV_CMD_NAV_LOITER_TIME:
        yaw = _param(item, "param4 yaw", item.param4, -360.0, 360.0)
        time_s = _param(item, "param1 time", item.param1, 0.0, 86_400.0)
        if time_s is None:
            raise MissionRejected(f"item {item.seq}: a loiter time is needed", "param1")
        return LoiterTime(_position_of(item, geo), time_s, None if yaw is None else math.radians(yaw))
    if c == mav.MAV_CMD_NAV_RETURN_TO_LAUNCH:
        return ReturnToLaunch()
    if c == mav.MAV_CMD_DO_CHANGE_SPEED:
        speed = _param(item, "param2 speed", item.param2, -2.0, 20.0)
        if speed is None or speed == -1.0:
            raise MissionRejected(f"item {item.seq}: DO_CHANGE_SPEED needs a speed (param2)", "param2")
        if speed == -2.0:
            return ChangeSpeed(None)
        if speed <= 0.0:
            raise MissionRejected(f"item {item.seq}: speed {speed:g} m/s", "param2")
        return ChangeSpeed(speed)
    if c == mav.MAV_CMD_DO_JUMP:
        target = _param(item, "param1 target", item.param1, 0.0, MAX_MISSION_ITEMS)
        repeat = _param(item, "param2 repeat", item.param2, -1.0, 1e6)
        if target is None or repeat is None or target != int(target) or repeat != int(repeat):
            raise MissionRejected(f"item {item.seq}: DO_JUMP needs an item number and a repeat count", "param1")
        return Jump(int(target), int(repeat))
    if c == mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION:
        count = _param(item, "param1 vertex count", item.param1, 3.0, MAX_MISSION_ITEMS)
        if count is None or count != int(count):
            raise MissionRejected(f"item {item.seq}: a polygon vertex needs the vertex count (param1, >= 3)",
                                  "param1")
        n, e, _ = _position_of(item, geo)
        return ("vertex", (int(count), (n, e)))
    if c == mav.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION:
        radius = _param(item, "param1 radius", item.param1, 0.0, 1e6)
        if not radius:
            raise MissionRejected(f"item {item.seq}: a fence circle needs a radius (param1)", "param1")
        n, e, _ = _position_of(item, geo)
        return ("circle", ((n, e), radius))
    return ("rally", _position_of(item, geo))      # NAV_RALLY_POINT


def assemble(mission_type: int, converted: list):
    """A whole upload as what the navigator loads: the mission (checked), a Fence, or the rally points."""
    if mission_type == MISSION:
        return check_mission(converted)
    if mission_type == RALLY:
        return tuple(v for _, v in converted)
    polygons, circles, i = [], [], 0
    while i < len(converted):
        kind, value = converted[i]
        if kind == "circle":
            circles.append(value)
            i += 1
            continue
        count = value[0]
        group = converted[i:i + count]
        if len(group) < count or any(k != "vertex" or v[0] != count for k, v in group):
            raise MissionRejected(f"fence item {i}: a polygon of {count} vertices needs {count} consecutive "
                                  f"vertex items with that count", "param1")
        polygons.append(tuple(v[1] for _, v in group))
        i += count
    return Fence(tuple(polygons), tuple(circles))


@dataclass
class Upload:
    """A mission upload in progress: who sends it, what it is, the items so far, when the next is due."""
    partner: tuple          # (system, component) of the ground station uploading
    mission_type: int
    count: int
    reply: object
    items: list
    converted: list
    deadline_s: float
    retries: int = 0


class MissionProtocol:
    """One per vehicle.  ``load(mission_type, assembled)`` hands a finished upload over (it may raise
    MissionRejected); ``geo()`` gives the frame for converting positions; ``tell(text)`` tells the ground
    stations why an upload was refused or cancelled; ``home_item()`` is the home position as a mission's item 0
    when missions follow ArduPilot's convention (item 0 is home: taken as such on upload, not flown, and sent as
    the vehicle's home on download), else None."""

    def __init__(self, load, geo, clock, tell, home_item=lambda: None):
        self.load = load
        self.geo = geo
        self.clock = clock
        self.tell = tell
        self.home_item = home_item
        self.stored = {t: [] for t in TYPES}       # mission type -> [RawItem] as loaded
        self.upload = None
        self.counters = {"uploads": 0, "uploads_refused": 0, "items_rejected": 0, "upload_timeouts": 0,
                         "downloads": 0}

    def _ack(self, reply, partner, result, mission_type):
        reply(mav.MAVLink_mission_ack_message(partner[0], partner[1], result, mission_type))

    def _request(self, up: Upload, seq):
        up.reply(mav.MAVLink_mission_request_int_message(up.partner[0], up.partner[1], seq, up.mission_type))
        up.deadline_s = self.clock() + ITEM_TIMEOUT_S

    def _refuse(self, reply, partner, mission_type, exc):
        self.counters["uploads_refused"] += 1
        self.tell(f"{TYPES.get(mission_type, mission_type)} upload refused: {exc}")
        self._ack(reply, partner, RESULTS.get(getattr(exc, "result", "invalid"), mav.MAV_MISSION_ERROR),
                  mission_type)

    # --- upload ---------------------------------------------------------------------------------------------
    def on_count(self, msg, reply):
        partner, mt = (msg.get_srcSystem(), msg.get_srcComponent()), msg.mission_type
        if mt not in TYPES:
            self._ack(reply, partner, mav.MAV_MISSION_UNSUPPORTED, mt)
            return
        if self.upload is not None and self.upload.partner != partner:
            self._ack(reply, partner, mav.MAV_MISSION_DENIED, mt)       # another ground station is uploading
            return
        if msg.count > MAX_MISSION_ITEMS:
            self._refuse(reply, partner, mt, MissionRejected(f"{msg.count} items, at most {MAX_MISSION_ITEMS}",
                                                             "no_space"))
            return
        self.upload = None
        if msg.count == 0:
            self._finish(Upload(partner, mt, 0, reply, [], [], 0.0))
            return
        self.upload = Upload(partner, mt, msg.count, reply, [], [], 0.0)
        self._request(self.upload, 0)

    def on_item(self, msg, reply):
        up = self.upload
        partner = (msg.get_srcSystem(), msg.get_srcComponent())
        if up is None or up.partner != partner or msg.mission_type != up.mission_type:
            self.counters["items_rejected"] += 1     # not part of a transfer: ignored (the spec's answer)
            return
        up.reply = reply                             # answer where the ground station speaks from now
        expected = len(up.items)
        if msg.seq != expected:                      # a duplicate or out of order: ask again for the one expected
            self.counters["items_rejected"] += 1
            self._request(up, expected)
            return
        item = RawItem.of(msg)
        try:
            if up.mission_type == MISSION and msg.seq == 0 and self.home_item() is not None:
                up.converted.append(HomeItem())       # ArduPilot's item 0: home, whatever it says (often 0, 0)
            else:
                up.converted.append(convert(item, up.mission_type, self.geo()))
        except MissionRejected as exc:
            self.counters["items_rejected"] += 1
            self.upload = None
            self._refuse(reply, partner, up.mission_type, exc)
            return
        up.items.append(item)
        up.retries = 0
        if len(up.items) < up.count:
            self._request(up, len(up.items))
        else:
            self.upload = None
            self._finish(up)

    def _finish(self, up: Upload):
        try:
            self.load(up.mission_type, assemble(up.mission_type, up.converted))
        except MissionRejected as exc:
            self._refuse(up.reply, up.partner, up.mission_type, exc)
            return
        self.stored[up.mission_type] = up.items
        self.counters["uploads"] += 1
        self._ack(up.reply, up.partner, mav.MAV_MISSION_ACCEPTED, up.mission_type)

    def tick(self):
        """Re-request a missing item after ITEM_TIMEOUT_S; cancel after ITEM_RETRIES."""
        up = self.upload
        if up is None or self.clock() < up.deadline_s:
            return
        if up.retries >= ITEM_RETRIES:
            self.upload = None
            self.counters["upload_timeouts"] += 1
            self.tell(f"{TYPES[up.mission_type]} upload timed out at item {len(up.items)}")
            self._ack(up.reply, up.partner, mav.MAV_MISSION_OPERATION_CANCELLED, up.mission_type)
            return
        up.retries += 1
        self._request(up, len(up.items))

    # --- download, clear --------------------------------------------------------------------------------------
    def on_request_list(self, msg, reply):
        mt = msg.mission_type
        if mt not in TYPES:
            self._ack(reply, (msg.get_srcSystem(), msg.get_srcComponent()), mav.MAV_MISSION_UNSUPPORTED, mt)
            return
        self.counters["downloads"] += 1
        reply(mav.MAVLink_mission_count_message(msg.get_srcSystem(), msg.get_srcComponent(), len(self.stored[mt]),
                                                mt))

    def on_request(self, msg, reply, as_int=True):
        mt, partner = msg.mission_type, (msg.get_srcSystem(), msg.get_srcComponent())
        items = self.stored.get(mt)
        if items is None:
            self._ack(reply, partner, mav.MAV_MISSION_UNSUPPORTED, mt)
            return
        if not 0 <= msg.seq < len(items):
            self._ack(reply, partner, mav.MAV_MISSION_INVALID_SEQUENCE, mt)
            return
        item = items[msg.seq]
        home = self.home_item() if mt == MISSION and msg.seq == 0 else None
        item = home if home is not None else item            # item 0 is the vehicle's home, as ArduPilot sends it
        reply(item.message(*partner, mt) if as_int else item.float_message(*partner, mt))

    def on_clear(self, msg, reply):
        mt, partner = msg.mission_type, (msg.get_srcSystem(), msg.get_srcComponent())
        types = list(TYPES) if mt == mav.MAV_MISSION_TYPE_ALL else [mt]
        if any(t not in TYPES for t in types):
            self._ack(reply, partner, mav.MAV_MISSION_UNSUPPORTED, mt)
            return
        for t in types:
            self.load(t, assemble(t, []))
            self.stored[t] = []
        self._ack(reply, partner, mav.MAV_MISSION_ACCEPTED, mt)
