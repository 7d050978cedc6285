"""The MAVLink vehicle: what QGroundControl, MAVProxy and MAVSDK need from an autopilot,
for the simulated aerostat.  No ROS: the node feeds it a Telemetry snapshot and gives it two hooks (Actions for
arming and manual wrenches, a ParameterStore for the parameter protocol); it answers each message through a
reply callable and says which streamed messages are due.

Identity: MAV_TYPE_AIRSHIP, MAV_AUTOPILOT_GENERIC, component 1, MAVLink 2; modes in ArduPilot Blimp's
numbering (which pymavlink and MAVProxy show by name for an airship), each in the standard modes protocol.  The
modes, go-to, missions, the fence and the failsafes are the navigator's (aerostat_ros.control.navigator); this
module speaks MAVLink for it, and the node sends its Guidance to the controller.  A mode that cannot be entered is
DENIED with a STATUSTEXT saying why.
"""

from __future__ import annotations

import math
import struct
import time
from dataclasses import dataclass, field

import numpy as np

from aerostat_ros import frames
from aerostat_ros.control.navigator import MissionRejected, NavConfig, Navigator, NavMode
from aerostat_ros.model.geometry import rz
from aerostat_ros.model.state import WRENCH_SIZE

from .mission import FENCE, GLOBAL_FRAMES, MISSION, RALLY, Geo, MissionProtocol, global_position

from .telemetry import (Telemetry, TelemetryRejected, check_pose, check_swing, check_tension, check_thrusters,
                        check_time, check_wind, float_field, int_field)

from . import mavlink2 as mav

@dataclass(frozen=True)
class FlightMode:
    """One flight mode: its custom_mode number (ArduPilot Blimp's), name, MAV_STANDARD_MODE and navigator mode."""
    number: int
    name: str
    standard: int
    nav: NavMode


# the flight modes in Blimp's numbering, as MAVProxy and pymavlink name them, with the standard mode that fits
# (this dialect has no RETURN_HOME: SAFE_RECOVERY is "return home or to a rally point")
FLIGHT_MODES = (
    FlightMode(0, "LAND", mav.MAV_STANDARD_MODE_LAND, NavMode.LAND),
    FlightMode(1, "MANUAL", mav.MAV_STANDARD_MODE_NON_STANDARD, NavMode.MANUAL),
    FlightMode(2, "VELOCITY", mav.MAV_STANDARD_MODE_NON_STANDARD, NavMode.VELOCITY),
    FlightMode(3, "LOITER", mav.MAV_STANDARD_MODE_POSITION_HOLD, NavMode.LOITER),
    FlightMode(4, "RTL", mav.MAV_STANDARD_MODE_SAFE_RECOVERY, NavMode.RTL),
    FlightMode(5, "AUTO", mav.MAV_STANDARD_MODE_MISSION, NavMode.AUTO),
    FlightMode(6, "HOLD", mav.MAV_STANDARD_MODE_NON_STANDARD, NavMode.HOLD),
)
BLIMP_MODES = {m.number: m.name for m in FLIGHT_MODES}
MODE_OF_NUMBER = {m.number: m for m in FLIGHT_MODES}
NUMBER_OF_NAV = {m.nav: m.number for m in FLIGHT_MODES}
STANDARD_MODES = {m.standard: m.number for m in FLIGHT_MODES if m.standard != mav.MAV_STANDARD_MODE_NON_STANDARD}
MODE_MANUAL = 1
AVAILABLE_MODES = tuple(m.number for m in FLIGHT_MODES)   # all user selectable; entry rules say when (DENIED)
AVAILABLE_MODES_SEQ = 0                   # the set never changes while the vehicle runs
PX4_MAIN_MODES = {1: "MANUAL", 2: "ALTCTL", 3: "POSCTL", 4: "AUTO", 5: "ACRO", 6: "OFFBOARD", 7: "STABILIZED"}
# PX4's (main, sub) modes as MAVSDK sends them for a non-ArduPilot autopilot -> the Blimp mode that does that
PX4_TO_BLIMP = {(1, 0): 1, (2, 0): 2, (3, 0): 3, (4, 3): 6, (4, 4): 5, (4, 5): 4, (4, 6): 0}
FORCE_ARM_MAGIC = 21196

# SYS_STATUS sensor bits (MAV_SYS_STATUS_SENSOR): what the simulated vehicle has, all healthy
SENSORS = (mav.MAV_SYS_STATUS_SENSOR_3D_GYRO | mav.MAV_SYS_STATUS_SENSOR_3D_ACCEL | mav.MAV_SYS_STATUS_SENSOR_3D_MAG
           | mav.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE | mav.MAV_SYS_STATUS_SENSOR_GPS
           | mav.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS | mav.MAV_SYS_STATUS_AHRS)
PREARM = mav.MAV_SYS_STATUS_PREARM_CHECK
GEOFENCE = mav.MAV_SYS_STATUS_GEOFENCE    # present; enabled with FENCE_ENABLE; unhealthy while breached (MAVProxy
                                          # reads the health bit)
SIMULATION_BITS = mav.MAV_SYS_STATUS_AHRS | mav.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS    # unhealthy on a model fault

# honest capabilities: MAVLink 2, COMMAND_INT, the mission protocol with MISSION_ITEM_INT for missions, fences and
# rally points, position targets; every parameter is REAL32, so neither integer encoding bit applies
CAPABILITIES = (mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | mav.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | mav.MAV_PROTOCOL_CAPABILITY_MISSION_INT | mav.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
                | mav.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
                | mav.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                | mav.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT)
INTEGER_PARAM_TYPES = {mav.MAV_PARAM_TYPE_UINT8: ">xxxB", mav.MAV_PARAM_TYPE_INT8: ">xxxb",
                       mav.MAV_PARAM_TYPE_UINT16: ">xxH", mav.MAV_PARAM_TYPE_INT16: ">xxh",
                       mav.MAV_PARAM_TYPE_UINT32: ">I", mav.MAV_PARAM_TYPE_INT32: ">i"}
STATUSTEXT_CHUNK = 50
PARAM_PENDING_S = 10.0        # how long a parameter list request waits for values not known yet

# MAVLink FTP (the file transfer protocol): the header of FILE_TRANSFER_PROTOCOL.payload and the codes used
FTP_HEADER = struct.Struct("<HBBBBBBI")       # seq, session, opcode, size, req_opcode, burst_complete, pad, offset
FTP_PAYLOAD = 251
FTP_OP_TERMINATE_SESSION, FTP_OP_RESET_SESSIONS = 1, 2
FTP_OPEN_OPS = (3, 4, 11, 14)                 # ListDirectory, OpenFileRO, OpenFileWO, CalcFileCRC32
FTP_OP_ACK, FTP_OP_NAK = 128, 129
FTP_ERR_UNKNOWN_COMMAND, FTP_ERR_FILE_NOT_FOUND = 7, 10
VERSION = (0, 1, 0)

# streams: name -> (message id, default rate Hz); the rates are bridge parameters
STREAMS = {
    "heartbeat": (mav.MAVLINK_MSG_ID_HEARTBEAT, 1.0),
    "sys_status": (mav.MAVLINK_MSG_ID_SYS_STATUS, 1.0),
    "attitude": (mav.MAVLINK_MSG_ID_ATTITUDE, 10.0),
    "attitude_quaternion": (mav.MAVLINK_MSG_ID_ATTITUDE_QUATERNION, 10.0),
    "global_position_int": (mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 5.0),
    "local_position_ned": (mav.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 5.0),
    "gps_raw_int": (mav.MAVLINK_MSG_ID_GPS_RAW_INT, 2.0),
    "vfr_hud": (mav.MAVLINK_MSG_ID_VFR_HUD, 4.0),
    "home_position": (mav.MAVLINK_MSG_ID_HOME_POSITION, 0.5),
    "extended_sys_state": (mav.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, 1.0),
    "system_time": (mav.MAVLINK_MSG_ID_SYSTEM_TIME, 1.0),
    "nacelle": (mav.MAVLINK_MSG_ID_DEBUG_VECT, 5.0),
    "actuators": (mav.MAVLINK_MSG_ID_ACTUATOR_OUTPUT_STATUS, 5.0),
    "current_mode": (mav.MAVLINK_MSG_ID_CURRENT_MODE, 0.5),
    "wind_cov": (mav.MAVLINK_MSG_ID_WIND_COV, 1.0),
    "wind": (mav.MAVLINK_MSG_ID_WIND, 1.0),                 # ArduPilot's WIND (MAVProxy's console reads it)
    "mission_current": (mav.MAVLINK_MSG_ID_MISSION_CURRENT, 1.0),
    "position_target": (mav.MAVLINK_MSG_ID_POSITION_TARGET_GLOBAL_INT, 2.0),   # while there is a target
    "fence_status": (mav.MAVLINK_MSG_ID_FENCE_STATUS, 1.0),                    # while the fence is enabled
}
WIND_VARIANCE_TIME_S = 10.0      # the running mean and variance of the wind (WIND_COV) over about this sim time
STREAM_OF_ID = {mid: name for name, (mid, _) in STREAMS.items()}
# what MAV_CMD_REQUEST_MESSAGE can ask for beyond the streams
ON_REQUEST = (mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION, mav.MAVLINK_MSG_ID_AVAILABLE_MODES_MONITOR)

# messages that signing lets through unsigned (link housekeeping only)
UNSIGNED_ALLOWED = (mav.MAVLINK_MSG_ID_HEARTBEAT, mav.MAVLINK_MSG_ID_RADIO_STATUS)
COMMAND_IDS = (mav.MAVLINK_MSG_ID_COMMAND_LONG, mav.MAVLINK_MSG_ID_COMMAND_INT, mav.MAVLINK_MSG_ID_SET_MODE,
               mav.MAVLINK_MSG_ID_PARAM_SET, mav.MAVLINK_MSG_ID_MANUAL_CONTROL, mav.MAVLINK_MSG_ID_MISSION_COUNT,
               mav.MAVLINK_MSG_ID_MISSION_CLEAR_ALL, mav.MAVLINK_MSG_ID_MISSION_ITEM_INT,
               mav.MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED, mav.MAVLINK_MSG_ID_SET_POSITION_TARGET_GLOBAL_INT)
REFUSAL_TEXT_PERIOD_S = 5.0      # a stream of refused targets gets one STATUSTEXT per this period
SEVERITY = {"info": mav.MAV_SEVERITY_INFO, "notice": mav.MAV_SEVERITY_NOTICE, "warning": mav.MAV_SEVERITY_WARNING,
            "critical": mav.MAV_SEVERITY_CRITICAL}
# SET_POSITION_TARGET_* type_mask bits
IGNORE_POSITION, IGNORE_VELOCITY, IGNORE_ACCEL = 0x7, 0x38, 0x1C0
IGNORE_YAW, IGNORE_YAW_RATE = 0x400, 0x800
POSITION_TARGET_MASK = IGNORE_VELOCITY | IGNORE_ACCEL | IGNORE_YAW_RATE    # what POSITION_TARGET_GLOBAL_INT holds

STALE_TELEMETRY_S = 2.0
ACTUATOR_SLOTS = 32              # ACTUATOR_OUTPUT_STATUS.actuator has 32 floats


@dataclass
class VehicleConfig:
    system_id: int = 1
    home_lat_deg: float = 31.025
    home_lon_deg: float = 121.433
    home_alt_m: float = 20_000.0
    thrust_max_n: float = 100.0
    manual_max_force_n: float = 50.0
    manual_max_moment_nm: float = 300.0
    manual_timeout_s: float = 0.5
    manual_z_center: int = 500
    nav: NavConfig = field(default_factory=NavConfig)
    rates_hz: dict = field(default_factory=lambda: {k: r for k, (_, r) in STREAMS.items()})


@dataclass
class Counters:
    messages: int = 0
    malformed: int = 0
    wrong_target: int = 0
    commands: int = 0
    commands_unsupported: int = 0
    commands_denied: int = 0
    unsigned_refused: int = 0
    param_sets_rejected: int = 0
    manual_inputs: int = 0
    mode_changes_denied: int = 0
    targets_rejected: int = 0        # go-to, position and velocity targets refused (bad values, wrong mode)
    gcs_heartbeats: int = 0
    telemetry_rejected: int = 0      # simulator samples refused at the edge (non-finite, out of range, bad size)
    build_errors: int = 0            # messages that could not be built (never expected: values are checked)


class Actions:
    """What the vehicle asks of the node (override in the adapter)."""

    def arm(self, armed: bool, done):
        """Arm (True) or disarm; call done(mav_result, text) when known."""
        done(mav.MAV_RESULT_UNSUPPORTED, "no simulator attached")

    def manual_wrench(self, wrench_frd):
        """A wrench request from manual control: [X, Y, Z, L, M, N] in the body's FRD axes, N and N m."""

    def reset_simulation(self, done):
        """Back to the initial state (an autopilot reboot, as SITL does); call done(mav_result, text)."""
        done(mav.MAV_RESULT_UNSUPPORTED, "no simulator attached")


class ParameterStore:
    """The parameter protocol's view (override in the adapter): ids in a fixed order, values as floats."""

    def ids(self) -> list:
        return []

    def get(self, param_id: str):
        """(value as float, MAV_PARAM_TYPE) or None when not known (yet)."""
        return None

    def set(self, param_id: str, value: float, done):
        """Validate and apply; call done(ok, reason)."""
        done(False, "no parameters")


def _int(value) -> int:
    """A command parameter as an integer; unused parameters come as NaN (MAVSDK), which reads as 0."""
    return int(round(value)) if math.isfinite(value) else 0


def param_set_value(value: float, param_type: int) -> float:
    """The number a PARAM_SET means.  The vehicle shows every parameter as REAL32, but a client that sends an
    integer type may encode it C-cast (the float holds the value) or bytewise (the float's bits hold it, as
    MAVSDK and QGroundControl do for a generic autopilot): an integer-valued float is taken as C-cast, anything
    else is decoded bytewise."""
    v = float(value)
    fmt = INTEGER_PARAM_TYPES.get(param_type)
    if fmt is None or not math.isfinite(v) or v == math.floor(v):
        return v                      # REAL32, C-cast, or not a number at all (refused by the store)
    (raw,) = struct.unpack(fmt, struct.pack(">f", v))
    return float(raw)


def _text(value) -> str:
    if isinstance(value, (bytes, bytearray)):
        value = value.decode("ascii", "replace")
    return value.split("\x00", 1)[0]


class Vehicle:
    def __init__(self, config: VehicleConfig, actions: Actions = None, params: ParameterStore = None, clock=None):
        self.config = config
        self.actions = actions or Actions()
        self.params = params or ParameterStore()
        self.clock = clock or time.monotonic
        self.telemetry = Telemetry()
        self.nav = Navigator(config.nav)
        self.missions = MissionProtocol(self._load_mission, self._geo, self.clock, self.status_text)
        self.counters = Counters()
        self._refusal_texts = {}     # kind -> when its last STATUSTEXT went out
        self.intervals_s = {}
        self.next_due = {}
        for name in STREAMS:
            self.set_rate(name, config.rates_hz.get(name, STREAMS[name][1]))
        self._manual_active = False
        self._manual_last = -math.inf
        self._queued = []            # status texts and mode changes, broadcast with the next streams
        self._text_id = 0
        self._pending_params = []    # (deadline, reply, ids) of list requests still owed values
        self.uid = 0x4145524F00000000 | config.system_id    # 'AERO' + system id
        self.builders = self._builders()
        self.handlers = self._handlers()

    @property
    def mode(self) -> int:
        """The flight mode's custom_mode number (Blimp's)."""
        return NUMBER_OF_NAV[self.nav.mode]

    @property
    def guidance(self):
        """What the controller is to fly now (a new object for each change)."""
        return self.nav.guidance

    # --- streams ------------------------------------------------------------------------------------------
    def set_rate(self, name: str, rate_hz: float):
        """rate_hz <= 0 stops the stream."""
        self.intervals_s[name] = 1.0 / rate_hz if rate_hz > 0 else math.inf
        self.next_due[name] = self.clock()

    def due(self, now=None) -> list:
        """The messages to broadcast now: streams that are due, queued status texts, a manual-control timeout."""
        now = self.clock() if now is None else now
        self._send_pending_params(now)
        self.missions.tick()
        self.nav.check_gcs(now, self.telemetry.armed)
        self._take_nav_events()
        out = list(self._queued)
        self._queued.clear()
        for name, interval in self.intervals_s.items():
            if interval == math.inf or now < self.next_due[name]:
                continue
            # keep the phase (no drift), but do not burst after a stall
            self.next_due[name] = max(self.next_due[name] + interval, now - interval)
            if name != "heartbeat" and not self.telemetry.received:
                continue
            try:
                m = self.build(STREAMS[name][0])
            except Exception:  # noqa: BLE001 - one message that cannot be built must not stop the others
                self.counters.build_errors += 1
                continue
            if m is not None:            # None: nothing to say now (no target, no fence)
                out.append(m)
        if self._manual_active and now - self._manual_last > self.config.manual_timeout_s:
            self._manual_active = False
            if self.nav.mode == NavMode.MANUAL:
                self.actions.manual_wrench(np.zeros(WRENCH_SIZE))
            self.nav.set_sticks(None, None, None, None)
        return out

    def _take_nav_events(self):
        """The navigator's news to the ground stations: texts, items reached, its own mode changes, a disarm."""
        for e in self.nav.drain_events():
            if e.kind == "text":
                self.status_text(e.value, SEVERITY.get(e.severity, mav.MAV_SEVERITY_INFO))
            elif e.kind == "reached":
                self._queued.append(mav.MAVLink_mission_item_reached_message(e.value))
                self._queued.append(self._build_mission_current())
            elif e.kind == "mode":
                self._queued.append(self._build_current_mode())
                self._queued.append(self._build_heartbeat())
            elif e.kind == "disarm" and self.telemetry.armed:
                self.actions.arm(False, self._disarm_done)

    def _disarm_done(self, result, text=""):
        if result == mav.MAV_RESULT_ACCEPTED:
            self.telemetry.armed = False
            self.status_text("LAND: thrust off, disarmed", mav.MAV_SEVERITY_NOTICE)
        else:
            self.status_text(f"LAND: disarm failed: {text}", mav.MAV_SEVERITY_CRITICAL)

    def _refusal(self, kind, text):
        """A refused target: counted always, told at most once per REFUSAL_TEXT_PERIOD_S per kind."""
        self.counters.targets_rejected += 1
        now = self.clock()
        if now - self._refusal_texts.get(kind, -math.inf) >= REFUSAL_TEXT_PERIOD_S:
            self._refusal_texts[kind] = now
            self.status_text(text)

    def status_text(self, text: str, severity=mav.MAV_SEVERITY_WARNING):
        """Queue a STATUSTEXT for every ground station; a text over 50 characters goes as MAVLink 2 chunks with
        one id and chunk_seq 0, 1, ... (the last one shorter than 50, or an empty one after a full chunk)."""
        data = text.encode("utf-8", "replace")
        if len(data) <= STATUSTEXT_CHUNK:
            self._queued.append(mav.MAVLink_statustext_message(severity, data, 0, 0))
            return
        self._text_id = self._text_id % 0xFFFF + 1
        chunks = [data[i:i + STATUSTEXT_CHUNK] for i in range(0, len(data), STATUSTEXT_CHUNK)]
        if len(chunks[-1]) == STATUSTEXT_CHUNK:
            chunks.append(b"")                # tells the receiver the text ended
        for seq, chunk in enumerate(chunks[:256]):
            self._queued.append(mav.MAVLink_statustext_message(severity, chunk, self._text_id, seq))

    # --- telemetry in: checked at the edge, the last good sample kept ----------------------------------------
    def _take(self, check, *values):
        try:
            return check(*values)
        except (TelemetryRejected, TypeError, ValueError) as exc:
            self.counters.telemetry_rejected += 1
            raise TelemetryRejected(str(exc)) from None

    def take_pose(self, sim_time_s, position_ned_m, q_ned_frd, velocity_ned_mps, velocity_frd_mps,
                  rates_frd_radps):
        """An odometry sample (MAVLink frames); TelemetryRejected, counted, if it breaks a bound."""
        t = self.telemetry
        (t.sim_time_s, t.position_ned_m, t.q_ned_frd, t.velocity_ned_mps, t.velocity_frd_mps,
         t.rates_frd_radps) = self._take(check_pose, sim_time_s, position_ned_m, q_ned_frd, velocity_ned_mps,
                                         velocity_frd_mps, rates_frd_radps)
        t.received = True
        t.updated_monotonic = self.clock()
        self.nav.update(t.sim_time_s, t.position_ned_m, t.euler()[2], t.armed)

    def take_thrusters(self, sim_time_s, thrust_n, tilt_rad):
        self._take(check_time, sim_time_s)
        self.telemetry.thrust_n, self.telemetry.tilt_rad = self._take(check_thrusters, thrust_n, tilt_rad)

    def take_swing(self, sim_time_s, swing_rad):
        self._take(check_time, sim_time_s)
        self.telemetry.swing_rad = self._take(check_swing, swing_rad)

    def take_sling_force(self, sim_time_s, force_n):
        self._take(check_time, sim_time_s)
        self.telemetry.tension_n = self._take(check_tension, force_n)

    def take_wind(self, sim_time_s, wind_ned_mps):
        """A wind sample (NED): kept, and folded into the running mean and variance WIND_COV reports."""
        t_s = self._take(check_time, sim_time_s)
        w = self._take(check_wind, wind_ned_mps)
        t = self.telemetry
        if not math.isfinite(t.wind_time_s) or t_s <= t.wind_time_s:
            self._wind_mean = w.copy()
            t.wind_var_horiz_m2ps2 = t.wind_var_vert_m2ps2 = 0.0
        else:
            a = 1.0 - math.exp(-(t_s - t.wind_time_s) / WIND_VARIANCE_TIME_S)
            dev = w - self._wind_mean
            self._wind_mean += a * dev
            t.wind_var_horiz_m2ps2 = (1 - a) * (t.wind_var_horiz_m2ps2 + a * float(dev[0] ** 2 + dev[1] ** 2))
            t.wind_var_vert_m2ps2 = (1 - a) * (t.wind_var_vert_m2ps2 + a * float(dev[2] ** 2))
        t.wind_ned_mps, t.wind_time_s = w, t_s

    def take_sim_fault(self, cause: str):
        """The simulator's fault ('' when none): a new one goes to every ground station as a CRITICAL
        STATUSTEXT with its cause, its clearing (a reset) as an INFO one."""
        cause = str(cause)
        if cause == self.telemetry.sim_fault:
            return
        if cause:
            self.status_text(f"Simulator fault: {cause}", mav.MAV_SEVERITY_CRITICAL)
        else:
            self.status_text("Simulator fault cleared", mav.MAV_SEVERITY_INFO)
        self.telemetry.sim_fault = cause

    # --- state ----------------------------------------------------------------------------------------------
    @property
    def telemetry_fresh(self) -> bool:
        return self.telemetry.received and self.clock() - self.telemetry.updated_monotonic < STALE_TELEMETRY_S

    def prearm_failure(self) -> str:
        if not self.telemetry_fresh:
            return "no simulator data"
        if self.telemetry.sim_fault:
            return f"simulator fault: {self.telemetry.sim_fault}"
        return ""

    def system_status(self):
        t = self.telemetry
        if not t.received:
            return mav.MAV_STATE_BOOT
        if t.sim_fault or not self.telemetry_fresh or self.nav.failsafe:
            return mav.MAV_STATE_CRITICAL
        return mav.MAV_STATE_ACTIVE if t.armed else mav.MAV_STATE_STANDBY

    def base_mode(self):
        m = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        mode = self.nav.mode
        if mode in (NavMode.MANUAL, NavMode.VELOCITY, NavMode.LOITER):
            m |= mav.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
        if mode in (NavMode.VELOCITY, NavMode.LOITER, NavMode.HOLD, NavMode.RTL, NavMode.AUTO):
            m |= mav.MAV_MODE_FLAG_STABILIZE_ENABLED | mav.MAV_MODE_FLAG_GUIDED_ENABLED
        if mode in (NavMode.AUTO, NavMode.RTL):
            m |= mav.MAV_MODE_FLAG_AUTO_ENABLED
        return m | (mav.MAV_MODE_FLAG_SAFETY_ARMED if self.telemetry.armed else 0)

    def geodetic(self, ned_m=None):
        """(lat, lon, alt AMSL) of a local NED point (default: the vehicle's)."""
        c = self.config
        ned = self.telemetry.position_ned_m if ned_m is None else ned_m
        return frames.ned_to_geodetic(ned, c.home_lat_deg, c.home_lon_deg, c.home_alt_m)

    def _geo(self) -> Geo:
        c = self.config
        return Geo(c.home_lat_deg, c.home_lon_deg, c.home_alt_m, self.geodetic(self.nav.home_ned_m)[2])

    def _load_mission(self, mission_type, assembled):
        if mission_type == MISSION:
            self.nav.load_mission(assembled)
        elif mission_type == FENCE:
            self.nav.load_fence(assembled)
        elif mission_type == RALLY:
            self.nav.rally = assembled
        self._take_nav_events()

    # --- messages -------------------------------------------------------------------------------------------
    def _builders(self):
        """What the vehicle sends: message id -> the method that builds it from the telemetry."""
        return {
            mav.MAVLINK_MSG_ID_HEARTBEAT: self._build_heartbeat,
            mav.MAVLINK_MSG_ID_SYS_STATUS: self._build_sys_status,
            mav.MAVLINK_MSG_ID_ATTITUDE: self._build_attitude,
            mav.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: self._build_attitude_quaternion,
            mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: self._build_global_position_int,
            mav.MAVLINK_MSG_ID_LOCAL_POSITION_NED: self._build_local_position_ned,
            mav.MAVLINK_MSG_ID_GPS_RAW_INT: self._build_gps_raw_int,
            mav.MAVLINK_MSG_ID_VFR_HUD: self._build_vfr_hud,
            mav.MAVLINK_MSG_ID_HOME_POSITION: self._build_home_position,
            mav.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: self._build_extended_sys_state,
            mav.MAVLINK_MSG_ID_SYSTEM_TIME: self._build_system_time,
            mav.MAVLINK_MSG_ID_DEBUG_VECT: self._build_nacelle,
            mav.MAVLINK_MSG_ID_ACTUATOR_OUTPUT_STATUS: self._build_actuator_output_status,
            mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION: self._build_autopilot_version,
            mav.MAVLINK_MSG_ID_CURRENT_MODE: self._build_current_mode,
            mav.MAVLINK_MSG_ID_WIND_COV: self._build_wind_cov,
            mav.MAVLINK_MSG_ID_WIND: self._build_wind,
            mav.MAVLINK_MSG_ID_AVAILABLE_MODES_MONITOR: self._build_available_modes_monitor,
            mav.MAVLINK_MSG_ID_MISSION_CURRENT: self._build_mission_current,
            mav.MAVLINK_MSG_ID_POSITION_TARGET_GLOBAL_INT: self._build_position_target,
            mav.MAVLINK_MSG_ID_FENCE_STATUS: self._build_fence_status,
        }

    def build(self, msg_id: int):
        """The message ``msg_id`` from the current telemetry (KeyError for one the vehicle does not send)."""
        return self.builders[msg_id]()

    def _boot_ms(self):
        return int_field(self.telemetry.sim_time_s * 1000, "uint32")

    def _usec(self):
        return int_field(self.telemetry.sim_time_s * 1e6, "uint64")

    def _build_heartbeat(self):
        return mav.MAVLink_heartbeat_message(mav.MAV_TYPE_AIRSHIP, mav.MAV_AUTOPILOT_GENERIC, self.base_mode(),
                                             self.mode, self.system_status(), 3)

    def _build_sys_status(self):
        """Every health bit has its present bit; the battery is "unknown" as the message defines it (voltage
        UINT16_MAX, current -1, remaining -1): an aerostat on a simulated power bus."""
        present = SENSORS | PREARM | GEOFENCE
        enabled = SENSORS | PREARM | (GEOFENCE if self.nav.config.fence_enable else 0)
        health = SENSORS | (PREARM if not self.prearm_failure() else 0) | (0 if self.nav.fence_breached else GEOFENCE)
        if self.telemetry.sim_fault or not self.telemetry_fresh:
            health &= ~SIMULATION_BITS
        return mav.MAVLink_sys_status_message(present, enabled, health, 0, 0xFFFF, -1, -1, 0, 0, 0, 0, 0, 0)

    def _build_attitude(self):
        roll, pitch, yaw = self.telemetry.euler()
        p, q, r = self.telemetry.rates_frd_radps
        return mav.MAVLink_attitude_message(self._boot_ms(), roll, pitch, yaw, p, q, r)

    def _build_attitude_quaternion(self):
        w, x, y, z = self.telemetry.q_ned_frd
        p, q, r = self.telemetry.rates_frd_radps
        return mav.MAVLink_attitude_quaternion_message(self._boot_ms(), w, x, y, z, p, q, r)

    def _build_global_position_int(self):
        t, c = self.telemetry, self.config
        lat, lon, alt = self.geodetic()
        vx, vy, vz = (int_field(v * 100, "int16") for v in t.velocity_ned_mps)
        return mav.MAVLink_global_position_int_message(self._boot_ms(), int_field(lat * 1e7, "int32"),
                                                       int_field(lon * 1e7, "int32"), int_field(alt * 1000, "int32"),
                                                       int_field((alt - c.home_alt_m) * 1000, "int32"), vx, vy, vz,
                                                       self._heading_cdeg())

    def _build_local_position_ned(self):
        (x, y, z), (vx, vy, vz) = self.telemetry.position_ned_m, self.telemetry.velocity_ned_mps
        return mav.MAVLink_local_position_ned_message(self._boot_ms(), *(float_field(v) for v in (x, y, z, vx, vy, vz)))

    def _build_gps_raw_int(self):
        v = self.telemetry.velocity_ned_mps
        lat, lon, alt = self.geodetic()
        ground = math.hypot(v[0], v[1])
        cog = int_field(math.degrees(math.atan2(v[1], v[0])) % 360 * 100, "uint16") % 36000
        return mav.MAVLink_gps_raw_int_message(self._usec(), mav.GPS_FIX_TYPE_3D_FIX, int_field(lat * 1e7, "int32"),
                                               int_field(lon * 1e7, "int32"), int_field(alt * 1000, "int32"), 100, 100,
                                               int_field(ground * 100, "uint16", 65535),
                                               cog if ground > 0.05 else 65535, 12)

    def _build_vfr_hud(self):
        t, c = self.telemetry, self.config
        _, _, alt = self.geodetic()
        throttle = int_field(100 * float(np.sum(t.thrust_n)) / (len(t.thrust_n) * c.thrust_max_n), "uint16")
        return mav.MAVLink_vfr_hud_message(float_field(np.linalg.norm(t.velocity_frd_mps)),
                                           float_field(math.hypot(t.velocity_ned_mps[0], t.velocity_ned_mps[1])),
                                           self._heading_cdeg() // 100, min(100, throttle), float_field(alt),
                                           float_field(-t.velocity_ned_mps[2]))

    def _build_home_position(self):
        home = self.nav.home_ned_m
        lat, lon, alt = self.geodetic(home)
        return mav.MAVLink_home_position_message(int_field(lat * 1e7, "int32"), int_field(lon * 1e7, "int32"),
                                                 int_field(alt * 1000, "int32"), *(float_field(v) for v in home),
                                                 [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, self._usec())

    def _build_mission_current(self):
        p = self.nav.progress
        state = {"no_mission": mav.MISSION_STATE_NO_MISSION, "not_started": mav.MISSION_STATE_NOT_STARTED,
                 "active": mav.MISSION_STATE_ACTIVE, "paused": mav.MISSION_STATE_PAUSED,
                 "complete": mav.MISSION_STATE_COMPLETE}[p.state]
        return mav.MAVLink_mission_current_message(p.current, len(self.nav.mission), state,
                                                   1 if self.nav.mode == NavMode.AUTO else 0)

    def _build_position_target(self):
        """The active target (loiter point, waypoint, home) as POSITION_TARGET_GLOBAL_INT; None without one."""
        target = self.nav.guidance.target_ned_m
        if target is None:
            return None
        lat, lon, alt = self.geodetic(target)
        heading = self.nav.guidance.heading_rad
        mask = POSITION_TARGET_MASK | (IGNORE_YAW if heading is None else 0)
        return mav.MAVLink_position_target_global_int_message(
            self._boot_ms(), mav.MAV_FRAME_GLOBAL_INT, mask, int_field(lat * 1e7, "int32"),
            int_field(lon * 1e7, "int32"), float_field(alt), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
            float_field(heading or 0.0), 0.0)

    def _build_fence_status(self):
        """FENCE_STATUS while the fence is enabled (None otherwise)."""
        nav = self.nav
        if not nav.config.fence_enable:
            return None
        return mav.MAVLink_fence_status_message(1 if nav.fence_breached else 0, min(nav.fence_breaches, 65535),
                                                mav.FENCE_BREACH_BOUNDARY if nav.fence_breached
                                                else mav.FENCE_BREACH_NONE,
                                                int_field(nav.fence_breach_time_s * 1000, "uint32"),
                                                mav.FENCE_MITIGATE_UNKNOWN)

    def _build_extended_sys_state(self):
        return mav.MAVLink_extended_sys_state_message(mav.MAV_VTOL_STATE_UNDEFINED, mav.MAV_LANDED_STATE_IN_AIR)

    def _build_system_time(self):
        return mav.MAVLink_system_time_message(int(time.time() * 1e6), self._boot_ms())

    def _build_nacelle(self):
        g1, g2 = self.telemetry.swing_rad
        return mav.MAVLink_debug_vect_message(b"NACELLE", self._usec(), float_field(g1), float_field(g2),
                                              float_field(self.telemetry.tension_n))

    def _build_actuator_output_status(self):
        t = self.telemetry
        values = [float_field(v) for v in t.thrust_n] + [float_field(v) for v in t.tilt_rad]
        return mav.MAVLink_actuator_output_status_message(self._usec(), len(values),
                                                          values + [0.0] * (ACTUATOR_SLOTS - len(values)))

    def _build_wind_cov(self):
        """The wind acting on the vehicle (the air's velocity, NED) with its variability about a running mean;
        exact (ground truth), so the accuracies are 0."""
        t = self.telemetry
        _, _, alt = self.geodetic()
        n, e, d = (float_field(v) for v in t.wind_ned_mps)
        return mav.MAVLink_wind_cov_message(self._usec(), n, e, d, float_field(math.sqrt(t.wind_var_horiz_m2ps2)),
                                            float_field(math.sqrt(t.wind_var_vert_m2ps2)), float_field(alt),
                                            0.0, 0.0)

    def _build_wind(self):
        """ArduPilot's WIND: the direction the wind blows from (deg), its horizontal speed, and its down
        component, as ArduPilot fills it."""
        speed, from_deg, up = frames.meteorological_from_wind_ned(self.telemetry.wind_ned_mps)
        return mav.MAVLink_wind_message(float_field(from_deg), float_field(speed), float_field(-up))

    def _build_current_mode(self):
        mode = MODE_OF_NUMBER[self.mode]
        return mav.MAVLink_current_mode_message(mode.standard, mode.number, mode.number)

    def _build_available_modes_monitor(self):
        return mav.MAVLink_available_modes_monitor_message(AVAILABLE_MODES_SEQ)

    def available_modes(self, index=0):
        """AVAILABLE_MODES for every mode (index 0) or one (1..n); a mode that cannot be entered yet is marked
        not user selectable, so a ground station names it in a heartbeat but does not offer it."""
        out = []
        for i, mode in enumerate(FLIGHT_MODES, start=1):
            if index not in (0, i):
                continue
            props = 0 if mode.number in AVAILABLE_MODES else mav.MAV_MODE_PROPERTY_NOT_USER_SELECTABLE
            out.append(mav.MAVLink_available_modes_message(len(FLIGHT_MODES), i, mode.standard, mode.number, props,
                                                           mode.name.encode()))
        return out

    def _build_autopilot_version(self):
        major, minor, patch = VERSION
        return mav.MAVLink_autopilot_version_message(
            CAPABILITIES, (major << 24) | (minor << 16) | (patch << 8) | mav.FIRMWARE_VERSION_TYPE_DEV, 0, 0, 0,
            [0] * 8, [0] * 8, [0] * 8, 0, 0, self.uid)

    def _heading_cdeg(self):
        _, _, yaw = self.telemetry.euler()
        return int_field(math.degrees(yaw) % 360 * 100, "uint16") % 36000

    def can_build(self, msg_id):
        return msg_id in self.builders

    # --- incoming -------------------------------------------------------------------------------------------
    def for_me(self, target_system, target_component=0):
        return target_system in (0, self.config.system_id) and target_component in (0, mav.MAV_COMP_ID_AUTOPILOT1)

    def _addressed(self, msg) -> bool:
        """The message targets this vehicle (or everyone); if not it is counted and left alone."""
        if self.for_me(msg.target_system, msg.target_component):
            return True
        self.counters.wrong_target += 1
        return False

    def handle(self, msg, reply, broadcast):
        """One received message.  reply(m) answers the sender; broadcast(m) reaches every ground station."""
        kind = msg.get_type()
        if kind == "BAD_DATA":
            if "signature" in str(getattr(msg, "reason", "")):
                self.counters.unsigned_refused += 1      # refused by signing (unsigned, forged or replayed)
            else:
                self.counters.malformed += 1
            return
        self.counters.messages += 1
        handler = self.handlers.get(msg.get_msgId())
        if handler is not None:
            handler(msg, reply, broadcast)

    def _handlers(self):
        """What the vehicle answers: message id -> handler(msg, reply, broadcast); the rest is counted only."""
        return {
            mav.MAVLINK_MSG_ID_HEARTBEAT: self._on_heartbeat,
            mav.MAVLINK_MSG_ID_COMMAND_LONG: self._on_command_long,
            mav.MAVLINK_MSG_ID_COMMAND_INT: self._on_command_int,
            mav.MAVLINK_MSG_ID_SET_MODE: self._on_set_mode,
            mav.MAVLINK_MSG_ID_PARAM_REQUEST_LIST: self._on_param_request_list,
            mav.MAVLINK_MSG_ID_PARAM_REQUEST_READ: self._on_param_request_read,
            mav.MAVLINK_MSG_ID_PARAM_SET: self._on_param_set,
            mav.MAVLINK_MSG_ID_MISSION_REQUEST_LIST: self._mission_handler(self.missions.on_request_list),
            mav.MAVLINK_MSG_ID_MISSION_COUNT: self._mission_handler(self.missions.on_count),
            mav.MAVLINK_MSG_ID_MISSION_CLEAR_ALL: self._mission_handler(self.missions.on_clear),
            mav.MAVLINK_MSG_ID_MISSION_ITEM_INT: self._mission_handler(self.missions.on_item),
            mav.MAVLINK_MSG_ID_MISSION_ITEM: self._mission_handler(self.missions.on_item),
            mav.MAVLINK_MSG_ID_MISSION_REQUEST_INT: self._mission_handler(self.missions.on_request),
            mav.MAVLINK_MSG_ID_MISSION_REQUEST: self._mission_handler(
                lambda msg, reply: self.missions.on_request(msg, reply, as_int=False)),
            mav.MAVLINK_MSG_ID_MISSION_SET_CURRENT: self._on_mission_set_current,
            mav.MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED: self._on_set_position_target_local_ned,
            mav.MAVLINK_MSG_ID_SET_POSITION_TARGET_GLOBAL_INT: self._on_set_position_target_global_int,
            mav.MAVLINK_MSG_ID_MANUAL_CONTROL: self._on_manual_control,
            mav.MAVLINK_MSG_ID_TIMESYNC: self._on_timesync,
            mav.MAVLINK_MSG_ID_PING: self._on_ping,
            mav.MAVLINK_MSG_ID_FILE_TRANSFER_PROTOCOL: self._on_file_transfer_protocol,
        }

    def _on_file_transfer_protocol(self, msg, reply, broadcast):
        """No files are served: every MAVLink FTP request gets a NAK at once (FileNotFound for an open or a
        listing, UnknownCommand otherwise), so clients that try FTP first (MAVProxy's parameter download) fall back
        to the parameter protocol without waiting out their time-outs."""
        if not (msg.target_network == 0 and self.for_me(msg.target_system, msg.target_component)):
            self.counters.wrong_target += 1
            return
        payload = bytes(msg.payload)
        if len(payload) < FTP_HEADER.size:
            self.counters.malformed += 1
            return
        seq, session, opcode, _, _, _, _, offset = FTP_HEADER.unpack_from(payload)
        if opcode in (FTP_OP_TERMINATE_SESSION, FTP_OP_RESET_SESSIONS):
            reply_op, data = FTP_OP_ACK, b""
        else:
            reply_op = FTP_OP_NAK
            data = bytes([FTP_ERR_FILE_NOT_FOUND if opcode in FTP_OPEN_OPS else FTP_ERR_UNKNOWN_COMMAND])
        header = FTP_HEADER.pack((seq + 1) & 0xFFFF, session, reply_op, len(data), opcode, 0, 0, offset)
        body = header + data
        reply(mav.MAVLink_file_transfer_protocol_message(0, msg.get_srcSystem(), msg.get_srcComponent(),
                                                         list(body) + [0] * (FTP_PAYLOAD - len(body))))

    def _on_heartbeat(self, msg, reply, broadcast):
        if msg.type == mav.MAV_TYPE_GCS:
            self.counters.gcs_heartbeats += 1
            self.nav.gcs_heartbeat(self.clock())

    def _ack(self, reply, msg, command, result):
        reply(mav.MAVLink_command_ack_message(command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()))

    def _on_command_long(self, msg, reply, broadcast):
        self._command(msg, reply, msg.command, [msg.param1, msg.param2, msg.param3, msg.param4, msg.param5,
                                                msg.param6, msg.param7])

    def _on_command_int(self, msg, reply, broadcast):
        self._command(msg, reply, msg.command, [msg.param1, msg.param2, msg.param3, msg.param4, msg.x, msg.y,
                                                msg.z], frame=msg.frame)

    def _command(self, msg, reply, command, p, frame=None):
        if not self._addressed(msg):
            return
        self.counters.commands += 1
        nav_command = self._nav_commands().get(command)
        if command == mav.MAV_CMD_COMPONENT_ARM_DISARM:
            self._arm(msg, reply, p)
        elif command == mav.MAV_CMD_DO_SET_MODE:
            self._ack(reply, msg, command, self._set_mode_command(p))
        elif nav_command is not None:
            self._ack(reply, msg, command, nav_command(p, frame))
        elif command == mav.MAV_CMD_REQUEST_MESSAGE:
            msg_id = _int(p[0])
            if msg_id == mav.MAVLINK_MSG_ID_AVAILABLE_MODES:
                modes = self.available_modes(_int(p[1]))
                self._ack(reply, msg, command, mav.MAV_RESULT_ACCEPTED if modes else mav.MAV_RESULT_DENIED)
                for m in modes:
                    reply(m)
            elif self.can_build(msg_id):
                m = self.build(msg_id)
                self._ack(reply, msg, command, mav.MAV_RESULT_ACCEPTED if m is not None else mav.MAV_RESULT_DENIED)
                if m is not None:
                    reply(m)
            else:
                self.counters.commands_unsupported += 1
                self._ack(reply, msg, command, mav.MAV_RESULT_UNSUPPORTED)
        elif command == mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            self._ack(reply, msg, command, mav.MAV_RESULT_ACCEPTED)
            reply(self.build(mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION))
        elif command == mav.MAV_CMD_GET_HOME_POSITION:
            self._ack(reply, msg, command, mav.MAV_RESULT_ACCEPTED)
            reply(self.build(mav.MAVLINK_MSG_ID_HOME_POSITION))
        elif command == mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN:
            self._reboot(msg, reply, p)
        elif command == mav.MAV_CMD_SET_MESSAGE_INTERVAL:
            self._ack(reply, msg, command, self._set_interval(_int(p[0]), _int(p[1])))
        else:
            self.counters.commands_unsupported += 1
            self._ack(reply, msg, command, mav.MAV_RESULT_UNSUPPORTED)

    def _reboot(self, msg, reply, p):
        """param1 = 1 (reboot the autopilot) resets the simulation to its initial state, disarmed, as a SITL
        reboot does; 0 does nothing; a shutdown or a bootloader restart is not something a simulator does."""
        command = mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN
        action = _int(p[0])
        if action == 0:
            self._ack(reply, msg, command, mav.MAV_RESULT_ACCEPTED)
            return
        if action != 1:
            self.counters.commands_unsupported += 1
            self._ack(reply, msg, command, mav.MAV_RESULT_UNSUPPORTED)
            return

        def done(result, text=""):
            if result == mav.MAV_RESULT_ACCEPTED:
                before = self.mode
                self.nav.set_mode(NavMode.MANUAL)
                self._mode_entered(before)
                self.status_text("Reboot: simulation reset to its initial state", mav.MAV_SEVERITY_NOTICE)
            elif text:
                self.status_text(text, mav.MAV_SEVERITY_ERROR)
            self._ack(reply, msg, command, result)

        self.actions.reset_simulation(done)

    def _arm(self, msg, reply, p):
        arm = p[0] >= 0.5
        force = _int(p[1]) == FORCE_ARM_MAGIC
        failure = self.prearm_failure()
        if arm and failure and not (force and self.telemetry_fresh):
            self.counters.commands_denied += 1
            self.status_text(f"Arm refused: {failure}", mav.MAV_SEVERITY_CRITICAL)
            self._ack(reply, msg, mav.MAV_CMD_COMPONENT_ARM_DISARM, mav.MAV_RESULT_DENIED)
            return

        def done(result, text=""):
            if result == mav.MAV_RESULT_ACCEPTED:
                self.telemetry.armed = arm        # the heartbeat shows it at once
            elif text:
                self.status_text(text, mav.MAV_SEVERITY_ERROR)
            self._ack(reply, msg, mav.MAV_CMD_COMPONENT_ARM_DISARM, result)

        self.actions.arm(arm, done)

    def _set_mode_command(self, p):
        base, custom, sub = _int(p[0]), _int(p[1]), _int(p[2])
        if not base & mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            self.counters.mode_changes_denied += 1
            self.status_text("Mode: only custom modes (Blimp numbering)")
            return mav.MAV_RESULT_DENIED
        if sub != 0 or custom not in BLIMP_MODES:
            # PX4's encoding (MAVSDK for a non-ArduPilot autopilot): main mode in param2, sub mode in param3
            blimp = PX4_TO_BLIMP.get((custom, sub))
            if blimp is not None:
                return self._set_mode(blimp)
            if custom not in PX4_MAIN_MODES:
                return self._deny_mode(str(custom), "unknown")
            return self._deny_mode(PX4_MAIN_MODES[custom] + (f"/{sub}" if sub else ""), "no such mode here")
        return self._set_mode(custom)

    def _set_mode(self, custom):
        if custom not in BLIMP_MODES:
            return self._deny_mode(str(custom), "unknown")
        before = self.mode
        refusal = self.nav.set_mode(MODE_OF_NUMBER[custom].nav, self.telemetry.armed, self.telemetry_fresh)
        if refusal:
            return self._deny_mode(BLIMP_MODES[custom], refusal)
        self._mode_entered(before)
        return mav.MAV_RESULT_ACCEPTED

    def _mode_entered(self, before):
        if self.mode != before:           # CURRENT_MODE goes out on every change, not only at its stream rate
            self._queued.append(self._build_current_mode())
        self._take_nav_events()

    def _deny_mode(self, name, why):
        self.counters.mode_changes_denied += 1
        self.status_text(f"Mode {name}: {why}")
        return mav.MAV_RESULT_DENIED

    # --- guided flight and mission commands: command -> handler(params, frame) -> MAV_RESULT -------------------
    def _nav_commands(self):
        return {
            mav.MAV_CMD_NAV_RETURN_TO_LAUNCH: lambda p, f: self._set_mode(NUMBER_OF_NAV[NavMode.RTL]),
            mav.MAV_CMD_NAV_LAND: lambda p, f: self._set_mode(NUMBER_OF_NAV[NavMode.LAND]),
            mav.MAV_CMD_DO_SET_STANDARD_MODE: self._cmd_standard_mode,
            mav.MAV_CMD_DO_REPOSITION: self._cmd_reposition,
            mav.MAV_CMD_DO_SET_HOME: self._cmd_set_home,
            mav.MAV_CMD_DO_CHANGE_SPEED: self._cmd_change_speed,
            mav.MAV_CMD_MISSION_START: self._cmd_mission_start,
            mav.MAV_CMD_DO_SET_MISSION_CURRENT: self._cmd_set_mission_current,
            mav.MAV_CMD_DO_PAUSE_CONTINUE: self._cmd_pause_continue,
        }

    def _cmd_standard_mode(self, p, frame):
        number = STANDARD_MODES.get(_int(p[0]))
        if number is None:
            return self._deny_mode(f"standard {_int(p[0])}", "no mode of this vehicle is that standard mode")
        return self._set_mode(number)

    def _global_ned(self, x, y, z, frame):
        """The local NED point of a position given as COMMAND_INT and the targets give it (frame, degE7) or as
        COMMAND_LONG does (frame None: degrees, altitude AMSL); MissionRejected naming what is wrong."""
        if frame is None:
            return global_position(x, y, z, False, self._geo())
        if frame not in GLOBAL_FRAMES:
            raise ValueError(f"frame {frame}: global frames only")
        return global_position(x * 1e-7, y * 1e-7, z, GLOBAL_FRAMES[frame] == "relative", self._geo())

    def _cmd_reposition(self, p, frame):
        """DO_REPOSITION as QGroundControl and MAVSDK send it: param1 ground speed (< 0: default), param2 flags
        (CHANGE_MODE: switch to LOITER), param4 yaw in radians (NaN: keep), lat/lon/alt."""
        try:
            target = self._global_ned(p[4], p[5], p[6], frame)
            yaw = p[3] if math.isfinite(p[3]) else None
            speed = p[0] if math.isfinite(p[0]) and p[0] > 0 else None
            refusal = self.nav.go_to(target, yaw, speed,
                                     bool(_int(p[1]) & mav.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE),
                                     self.telemetry.armed, self.telemetry_fresh)
        except (ValueError, MissionRejected) as exc:
            self._refusal("reposition", f"Go-to refused: {exc}")
            return mav.MAV_RESULT_DENIED
        if refusal:
            self._refusal("reposition", f"Go-to refused: {refusal}")
            return mav.MAV_RESULT_DENIED
        self._mode_entered(-1)
        return mav.MAV_RESULT_ACCEPTED

    def _cmd_set_home(self, p, frame):
        try:
            if _int(p[0]) == 1:
                if not self.telemetry_fresh:
                    raise ValueError("no position to use")
                home = tuple(self.telemetry.position_ned_m.tolist())
            elif _int(p[0]) == 0:
                home = self._global_ned(p[4], p[5], p[6], frame)
            else:
                raise ValueError(f"param1 {p[0]!r}: 1 (here) or 0 (the position given)")
            self.nav.set_home(home)
        except (ValueError, MissionRejected) as exc:
            self._refusal("set_home", f"Set home refused: {exc}")
            return mav.MAV_RESULT_DENIED
        lat, lon, alt = self.geodetic(home)
        self.status_text(f"Home set: {lat:.6f}, {lon:.6f}, {alt:.1f} m", mav.MAV_SEVERITY_INFO)
        self._queued.append(self._build_home_position())
        return mav.MAV_RESULT_ACCEPTED

    def _cmd_change_speed(self, p, frame):
        speed = p[1]
        if speed == -1.0:
            return mav.MAV_RESULT_ACCEPTED             # "no change"
        try:
            self.nav.set_speed(None if speed == -2.0 else speed)
        except (ValueError, MissionRejected) as exc:
            self._refusal("speed", f"Speed refused: {exc}")
            return mav.MAV_RESULT_DENIED
        return mav.MAV_RESULT_ACCEPTED

    def _cmd_mission_start(self, p, frame):
        before = self.mode
        refusal = self.nav.start_mission(_int(p[0]), self.telemetry.armed, self.telemetry_fresh)
        if refusal:
            self.counters.commands_denied += 1
            self.status_text(f"Mission start refused: {refusal}")
            return mav.MAV_RESULT_DENIED
        self._mode_entered(before)
        return mav.MAV_RESULT_ACCEPTED

    def _cmd_set_mission_current(self, p, frame):
        refusal = self.nav.set_current(_int(p[0]))
        if refusal:
            self.status_text(f"Set current item refused: {refusal}")
            return mav.MAV_RESULT_DENIED
        self._queued.append(self._build_mission_current())
        return mav.MAV_RESULT_ACCEPTED

    def _cmd_pause_continue(self, p, frame):
        return self._set_mode(NUMBER_OF_NAV[NavMode.AUTO if _int(p[0]) == 1 else NavMode.HOLD])

    def _on_set_mode(self, msg, reply, broadcast):
        if msg.target_system != self.config.system_id:
            self.counters.wrong_target += 1
            return
        self._set_mode(int(msg.custom_mode))

    # --- position and velocity targets --------------------------------------------------------------------------
    def _target(self, mask, position_ned, velocity_ned, yaw, yaw_rate, what):
        """A SET_POSITION_TARGET_*: a position (LOITER's target) or a velocity (VELOCITY mode), as the type mask
        says; accelerations, forces and position with velocity together are refused."""
        use_pos, use_vel = not mask & IGNORE_POSITION, not mask & IGNORE_VELOCITY
        try:
            if (mask & IGNORE_POSITION) not in (0, IGNORE_POSITION) or (mask & IGNORE_VELOCITY) not in (
                    0, IGNORE_VELOCITY):
                raise ValueError("only all three position or all three velocity components together")
            if (mask & IGNORE_ACCEL) != IGNORE_ACCEL:     # (FORCE_SET only qualifies them: QGC sets it, 0xFFF8)
                raise ValueError("accelerations and forces are not followed")
            if use_pos == use_vel:
                raise ValueError("a position or a velocity, one of them")
            if use_pos:
                heading = None if mask & IGNORE_YAW else yaw
                refusal = self.nav.go_to(tuple(position_ned().tolist()), heading, None, change_mode=False)
            else:
                rate = 0.0 if mask & IGNORE_YAW_RATE else yaw_rate
                refusal = self.nav.velocity_target(velocity_ned(), rate, self.clock())
        except (ValueError, MissionRejected) as exc:
            self._refusal(what, f"{what} refused: {exc}")
            return
        if refusal:
            self._refusal(what, f"{what} refused: {refusal}")

    def _on_set_position_target_local_ned(self, msg, reply, broadcast):
        if not self._addressed(msg):
            return
        frame, t = msg.coordinate_frame, self.telemetry
        psi = t.euler()[2]

        def heading_to_ned(v):                     # BODY frames: x forward, y right about the heading, z down
            return np.array([*rz(v[0], v[1], psi), v[2]])

        def position():
            xyz = np.array([msg.x, msg.y, msg.z], dtype=float)
            if frame == mav.MAV_FRAME_LOCAL_NED:
                return xyz
            if frame == mav.MAV_FRAME_LOCAL_OFFSET_NED:
                return t.position_ned_m + xyz
            if frame == mav.MAV_FRAME_BODY_OFFSET_NED:
                return t.position_ned_m + heading_to_ned(xyz)
            raise ValueError(f"frame {frame} for a position (LOCAL_NED, LOCAL_OFFSET_NED, BODY_OFFSET_NED)")

        def velocity():
            v = np.array([msg.vx, msg.vy, msg.vz], dtype=float)
            if frame in (mav.MAV_FRAME_LOCAL_NED, mav.MAV_FRAME_LOCAL_OFFSET_NED):
                return v
            if frame in (mav.MAV_FRAME_BODY_NED, mav.MAV_FRAME_BODY_OFFSET_NED):
                return heading_to_ned(v)
            raise ValueError(f"frame {frame} for a velocity (LOCAL_NED, BODY_NED)")

        self._target(msg.type_mask, position, velocity, msg.yaw, msg.yaw_rate, "Position target")

    def _on_set_position_target_global_int(self, msg, reply, broadcast):
        if not self._addressed(msg):
            return
        frame = msg.coordinate_frame

        def position():
            return np.array(self._global_ned(msg.lat_int, msg.lon_int, msg.alt, frame))

        def velocity():
            return np.array([msg.vx, msg.vy, msg.vz], dtype=float)

        self._target(msg.type_mask, position, velocity, msg.yaw, msg.yaw_rate, "Global position target")

    def _set_interval(self, msg_id, interval_us):
        name = STREAM_OF_ID.get(msg_id)
        if name is None:
            self.counters.commands_unsupported += 1
            return mav.MAV_RESULT_UNSUPPORTED
        if interval_us == -1:
            self.set_rate(name, 0.0)
        elif interval_us == 0:
            self.set_rate(name, self.config.rates_hz.get(name, STREAMS[name][1]))
        elif interval_us > 0:
            self.set_rate(name, 1e6 / interval_us)
        else:
            return mav.MAV_RESULT_DENIED
        return mav.MAV_RESULT_ACCEPTED

    # parameters
    def _param_value(self, param_id, index=None):
        got = self.params.get(param_id)
        if got is None:
            return None
        ids = self.params.ids()
        value, ptype = got
        return mav.MAVLink_param_value_message(param_id.encode(), float(value), ptype, len(ids),
                                               ids.index(param_id) if index is None else index)

    def _on_param_request_list(self, msg, reply, broadcast):
        if not self._addressed(msg):
            return
        missing = []
        for i, pid in enumerate(self.params.ids()):
            m = self._param_value(pid, i)
            if m is not None:
                reply(m)
            else:
                missing.append(pid)
        if missing:                  # values not known yet (the sim's, before the first refresh): sent when they are
            self._pending_params.append((self.clock() + PARAM_PENDING_S, reply, missing))

    def _send_pending_params(self, now):
        keep = []
        for deadline, reply, missing in self._pending_params:
            still = []
            for pid in missing:
                m = self._param_value(pid)
                if m is not None:
                    reply(m)
                else:
                    still.append(pid)
            if still and now < deadline:
                keep.append((deadline, reply, still))
        self._pending_params = keep

    def _on_param_request_read(self, msg, reply, broadcast):
        if not self._addressed(msg):
            return
        ids = self.params.ids()
        if msg.param_index >= 0:
            pid = ids[msg.param_index] if msg.param_index < len(ids) else None
        else:
            pid = _text(msg.param_id)
            pid = pid if pid in ids else None
        m = self._param_value(pid) if pid is not None else None
        if m is None:
            self.status_text(f"Param {_text(msg.param_id) or msg.param_index}: unknown")
        else:
            reply(m)

    def _on_param_set(self, msg, reply, broadcast):
        if not self._addressed(msg):
            return
        pid = _text(msg.param_id)
        if pid not in self.params.ids():
            self.counters.param_sets_rejected += 1
            self.status_text(f"Param {pid}: unknown")
            return

        def done(ok, reason=""):
            m = self._param_value(pid)
            if ok:
                if m is not None:
                    broadcast(m)            # every ground station sees the change
                return
            self.counters.param_sets_rejected += 1
            self.status_text(f"{pid}: {reason}")
            if m is not None:
                reply(m)                    # always a PARAM_VALUE, with the value kept

        self.params.set(pid, param_set_value(msg.param_value, msg.param_type), done)

    # missions (mission.py): each message to the protocol, once it is addressed to this vehicle
    def _mission_handler(self, handle):
        def handler(msg, reply, broadcast):
            if self._addressed(msg):
                handle(msg, reply)
        return handler

    def _on_mission_set_current(self, msg, reply, broadcast):
        if not self._addressed(msg):
            return
        refusal = self.nav.set_current(int(msg.seq))
        if refusal:
            self.status_text(f"Set current item refused: {refusal}")
        reply(self._build_mission_current())

    # manual control: a wrench request in MANUAL, the sticks of VELOCITY and LOITER
    def _on_manual_control(self, msg, reply, broadcast):
        if msg.target not in (0, self.config.system_id):      # 0: every vehicle
            self.counters.wrong_target += 1
            return
        if self.nav.mode not in (NavMode.MANUAL, NavMode.VELOCITY, NavMode.LOITER):
            return
        self.counters.manual_inputs += 1
        c = self.config

        def axis(v, center=0):
            return 0.0 if v == 0x7FFF else max(-1.0, min(1.0, (v - center) / (1000.0 - center if center else 1000)))

        # MAVLink's axes are the body's FRD ones: x forward, y right, r yaw right; z is throttle, up
        surge, sway, yaw = axis(msg.x), axis(msg.y), axis(msg.r)
        heave_up = axis(msg.z, c.manual_z_center)
        self._manual_active = True
        self._manual_last = self.clock()
        if self.nav.mode != NavMode.MANUAL:
            self.nav.set_sticks(surge, sway, heave_up, yaw)
            return
        wrench_frd = np.array([surge * c.manual_max_force_n, sway * c.manual_max_force_n,
                               -heave_up * c.manual_max_force_n, 0.0, 0.0, yaw * c.manual_max_moment_nm])
        self.actions.manual_wrench(wrench_frd)

    # time
    def _on_timesync(self, msg, reply, broadcast):
        if msg.tc1 == 0:
            reply(mav.MAVLink_timesync_message(time.monotonic_ns(), msg.ts1))

    def _on_ping(self, msg, reply, broadcast):
        if msg.target_system == 0 and msg.target_component == 0:
            reply(mav.MAVLink_ping_message(msg.time_usec, msg.seq, msg.get_srcSystem(), msg.get_srcComponent()))

    def allow_unsigned(self, _mav, msg_id) -> bool:
        """With signing on: link housekeeping may come unsigned; everything else is refused and counted."""
        return msg_id in UNSIGNED_ALLOWED      # a refusal comes back as BAD_DATA and is counted once, in handle
