"""The MAVLink vehicle: what QGroundControl, MAVProxy and MAVSDK need from an autopilot, for the simulated
aerostat.  No ROS: the node feeds it the simulator's samples (``take_*``) and gives it two hooks (``Actions`` for
arming, reset and manual wrenches; a ``ParameterStore`` for the parameter protocol); it answers each message
through a reply callable and says which messages are due (``due``).

A facade over modules of one job each: the flight modes and their encodings (modes), the stream schedule
(streams), the message builders (messages), the command table (commands), position targets and manual control
(guided), the parameter protocol (param_protocol), missions (mission), FTP (ftp) and the component information
(component_info).  It keeps the state they share
(telemetry, the navigator, the counters, the queue of messages for every ground station) and the one addressing
rule.  Every time it reads is its injected clock's.

Identity: MAV_TYPE_AIRSHIP, MAV_AUTOPILOT_GENERIC, component 1, MAVLink 2.  The modes, go-to, missions, the fence
and the failsafes are the navigator's (aerostat_ros.control.navigator); this module speaks MAVLink for it, and the
node sends its Guidance to the controller.  A mode that cannot be entered is DENIED with a STATUSTEXT saying why.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from aerostat_ros.control.link_watch import LinkWatch
from aerostat_ros.control.navigator import EventKind, NavConfig, Navigator, NavMode, target_of
from aerostat_ros.model.state import WRENCH_SIZE
from aerostat_ros.param import defaults_from

from . import guided
from . import messages as build
from . import mavlink2 as mav
from .arming import Arming
from .battery import BatteryConfig, BatteryMonitor
from .monitors import Monitors
from .commands import Commands
from .component_info import MSG_ID_COMPONENT_METADATA, ComponentInformation
from .ftp import FtpServer
from .intake import Intake
from .mission import FENCE, MISSION, RALLY, Geo, MissionProtocol, RawItem
from .modes import (BLIMP_MODES, MODE_OF_NUMBER, NUMBER_OF_NAV, ModeDenied, available_modes_monitor, base_mode,
                    current_mode)
from .param_protocol import ParameterStore, ParamProtocol
from .params import VEHICLE_PARAMS
from .estimator import EstimatorTelemetry
from .loop_health import LoopHealth
from .sensors import SensorTelemetry
from .streams import STREAMS, StreamSchedule
from .telemetry import Telemetry

# what MAV_CMD_REQUEST_MESSAGE can ask for beyond the streams
ON_REQUEST = (mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION, mav.MAVLINK_MSG_ID_AVAILABLE_MODES_MONITOR,
              MSG_ID_COMPONENT_METADATA)
# messages that signing lets through unsigned (link housekeeping only)
UNSIGNED_ALLOWED = (mav.MAVLINK_MSG_ID_HEARTBEAT, mav.MAVLINK_MSG_ID_RADIO_STATUS)
REFUSAL_TEXT_PERIOD_S = 5.0      # a stream of refused targets gets one STATUSTEXT per this period
SEVERITY = {"info": mav.MAV_SEVERITY_INFO, "notice": mav.MAV_SEVERITY_NOTICE, "warning": mav.MAV_SEVERITY_WARNING,
            "critical": mav.MAV_SEVERITY_CRITICAL}
STALE_TELEMETRY_S = 2.0


@dataclass
@defaults_from(VEHICLE_PARAMS)
class VehicleConfig:
    """What the vehicle is told at start: each field that a parameter holds takes its default from the vehicle's
    table (mavlink/params.py), which says its unit, range and meaning; the bridge fills it with ``config_from``."""
    system_id: int
    home_lat_deg: float
    home_lon_deg: float
    home_alt_m: float                     # the model's altitude (the bridge passes it: demo_15m flies at sea level)
    mission_item0_home: bool              # ArduPilot's mission convention: item 0 is home, not flown
    manual_max_force_n: float
    manual_max_moment_nm: float
    manual_timeout_s: float
    manual_z_center: int
    state_source: str                     # estimate: the poses are the estimator's, its status gates the position modes
    thrust_max_n: float = 100.0           # the model's (the bridge passes it)
    nav: NavConfig = field(default_factory=NavConfig)
    battery: BatteryConfig = field(default_factory=BatteryConfig)
    rates_hz: dict = field(default_factory=lambda: {k: r for k, (_, r) in STREAMS.items()})


@dataclass
class Counters:
    """What the vehicle refused or handled, for /diagnostics."""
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


def addressed_to(msg, system_id: int) -> bool:
    """The one addressing rule: a message with a target is for this vehicle when its target system is 0 (every
    vehicle) or this one, its target component 0 or the autopilot's, and (FTP) its target network 0.  A message
    without a target (HEARTBEAT, TIMESYNC, PING) is for everyone."""
    system = getattr(msg, "target_system", getattr(msg, "target", 0))
    component = getattr(msg, "target_component", 0)
    network = getattr(msg, "target_network", 0)
    return system in (0, system_id) and component in (0, mav.MAV_COMP_ID_AUTOPILOT1) and network == 0


class Vehicle:
    """One simulated aerostat as a MAVLink autopilot (see the module's docstring)."""

    def __init__(self, config: VehicleConfig, actions: Actions = None, params: ParameterStore = None, clock=None,
                 unix_clock=None):
        self.config = config
        self.actions = actions or Actions()
        self.clock = clock or time.monotonic             # every interval and time-out here
        self.unix_clock = unix_clock or time.time        # SYSTEM_TIME's Unix time only
        self.telemetry = Telemetry()
        self.arming = Arming(self.telemetry, self.clock)     # the armed state's one owner
        self.truth = Telemetry()                  # the simulator's truth (SIM_STATE); the same poses on the truth
        self.sensors = SensorTelemetry(self.clock)
        self.estimator = EstimatorTelemetry(self.clock, config.state_source == "estimate")
        self.battery = BatteryMonitor(config.battery, self.clock)
        self.loop = LoopHealth(self.status_text)
        config.nav.origin_alt_m = config.home_alt_m       # home is the NED origin (one config: parameter sets reach it)
        self.nav = Navigator(config.nav)
        self.link = LinkWatch(self.nav)           # the ground-station link's time-outs, on this clock
        self.monitors = Monitors(self.estimator, self.battery, self.nav, self.telemetry,
                                 lambda text, warning: self.status_text(
                                     text, mav.MAV_SEVERITY_WARNING if warning else mav.MAV_SEVERITY_INFO))
        self.counters = Counters()
        self.missions = MissionProtocol(self._load_mission, self.geo, self.clock, self.status_text, self._home_item)
        self.params = ParamProtocol(params or ParameterStore(), self.clock, self._param_refused)
        described = getattr(self.params.store, "metadata", list)()        # a store may describe nothing
        self.component_info = ComponentInformation(described, ".".join(map(str, build.VERSION)))
        self.ftp = FtpServer(self.component_info.files)
        self.schedule = StreamSchedule(self.clock, config.rates_hz)
        self.commands = Commands(self)
        self.intake = Intake(self.telemetry, self.truth, self.sensors, self.estimator, self.loop, self.nav,
                             self.counters, self.clock, self.status_text, self.battery)
        self._refusal_texts = {}     # kind -> when its last STATUSTEXT went out
        self._manual_active = False
        self._manual_last = -math.inf
        self._queued = []            # status texts and mode changes, broadcast with the next streams
        self._text_id = 0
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

    # --- out: streams, queued messages, status texts ------------------------------------------------------------
    def set_rate(self, name: str, rate_hz: float):
        """rate_hz <= 0 stops the stream."""
        self.schedule.set_rate(name, rate_hz)

    def due(self, now=None) -> list:
        """The messages to broadcast now: queued ones, then the streams that are due.  Also the vehicle's own
        time-outs: parameter values owed, mission transfers, the ground-station failsafe, manual control."""
        now = self.clock() if now is None else now
        self.params.send_pending(now)
        self.missions.tick()
        self.link.check(now, self.telemetry.armed)
        self.monitors.check()
        self._take_nav_events()
        self._check_manual_timeout(now)
        out = list(self._queued)
        self._queued.clear()
        for name in self.schedule.due(now):
            if name != "heartbeat" and not self.telemetry.received:
                continue
            try:
                m = self.build(STREAMS[name][0])
            except Exception:  # noqa: BLE001 - one message that cannot be built must not stop the others
                self.counters.build_errors += 1
                continue
            if m is not None:            # None: nothing to say now (no target, no fence)
                out.append(m)
        return out

    def queue(self, message):
        """A message for every ground station, sent with the next ``due``."""
        self._queued.append(message)

    def status_text(self, text: str, severity=mav.MAV_SEVERITY_WARNING):
        """Queue a STATUSTEXT for every ground station (in chunks with one id when it is long)."""
        if len(text.encode("utf-8", "replace")) > build.STATUSTEXT_CHUNK:
            self._text_id = self._text_id % 0xFFFF + 1      # one id for the chunks of one text
        self._queued.extend(build.status_texts(text, severity, self._text_id))

    def refusal(self, kind, text, counter="targets_rejected"):
        """A refusal (of a target, unless ``counter`` names another of the Counters): counted always, told at most
        once per REFUSAL_TEXT_PERIOD_S per kind."""
        setattr(self.counters, counter, getattr(self.counters, counter) + 1)
        now = self.clock()
        if now - self._refusal_texts.get(kind, -math.inf) >= REFUSAL_TEXT_PERIOD_S:
            self._refusal_texts[kind] = now
            self.status_text(text)

    def _param_refused(self, text, counted=True):
        if counted:
            self.counters.param_sets_rejected += 1
        self.status_text(text)

    def _take_nav_events(self):
        """The navigator's news to the ground stations: texts, items reached, its own mode changes, a disarm."""
        for e in self.nav.drain_events():
            if e.kind == EventKind.TEXT:
                self.status_text(e.value, SEVERITY.get(e.severity, mav.MAV_SEVERITY_INFO))
            elif e.kind == EventKind.REACHED:
                self.queue(build.mission_item_reached(e.value))
                self.queue(self.build(mav.MAVLINK_MSG_ID_MISSION_CURRENT))
            elif e.kind == EventKind.MODE:
                self.queue(self.build(mav.MAVLINK_MSG_ID_CURRENT_MODE))
                self.queue(self.build(mav.MAVLINK_MSG_ID_HEARTBEAT))
            elif e.kind == EventKind.DISARM and self.telemetry.armed:
                self.actions.arm(False, self._disarm_done)

    def _disarm_done(self, result, text=""):
        if result == mav.MAV_RESULT_ACCEPTED:
            self.arming.answered(False)
            self.status_text("LAND: thrust off, disarmed", mav.MAV_SEVERITY_NOTICE)
        else:
            self.status_text(f"LAND: disarm failed: {text}", mav.MAV_SEVERITY_CRITICAL)

    # --- state ----------------------------------------------------------------------------------------------
    @property
    def telemetry_fresh(self) -> bool:
        return self.telemetry.received and self.clock() - self.telemetry.updated_monotonic < STALE_TELEMETRY_S

    def prearm_failure(self) -> str:
        if not self.telemetry_fresh:
            return "no simulator data"
        if self.telemetry.sim_fault:
            return f"simulator fault: {self.telemetry.sim_fault}"
        if not self.estimator.attitude_ok:
            return "estimator: attitude not good yet (aligning)"
        return self.battery.prearm_failure()

    def health(self) -> tuple:
        """(level, text) for /diagnostics: level 'ok', 'warn' or 'error'.  The simulator's fault and stale data are
        errors, as the HEARTBEAT's MAV_STATE_CRITICAL is; a failsafe in force is a warning."""
        t = self.telemetry
        if not t.received:
            return "warn", "no simulator data yet"
        if not self.telemetry_fresh:
            return "error", "simulator data stale"
        if t.sim_fault:
            return "error", f"simulator fault: {t.sim_fault}"
        if self.nav.failsafe:
            return "warn", f"failsafe: {self.nav.failsafe}"
        if self.loop.problem():
            return "warn", self.loop.problem()
        return "ok", "streaming"

    def system_status(self):
        t = self.telemetry
        if not t.received:
            return mav.MAV_STATE_BOOT
        if t.sim_fault or not self.telemetry_fresh or self.nav.failsafe:
            return mav.MAV_STATE_CRITICAL
        return mav.MAV_STATE_ACTIVE if t.armed else mav.MAV_STATE_STANDBY

    def geodetic(self, ned_m=None):
        """(lat, lon, alt AMSL) of a local NED point (default: the vehicle's)."""
        return build.geodetic(self.telemetry.position_ned_m if ned_m is None else ned_m, self.config)

    def geo(self) -> Geo:
        c = self.config
        return Geo(c.home_lat_deg, c.home_lon_deg, c.home_alt_m, self.geodetic(self.nav.home_ned_m)[2])

    def _home_item(self):
        """The home position as a mission's item 0 (a NAV_WAYPOINT, global), when missions follow ArduPilot's
        convention; else None."""
        if not self.config.mission_item0_home:
            return None
        lat, lon, alt = self.geodetic(self.nav.home_ned_m)
        return RawItem(0, mav.MAV_FRAME_GLOBAL, mav.MAV_CMD_NAV_WAYPOINT, 0, 1, 0.0, 0.0, 0.0, 0.0,
                       int(round(lat * 1e7)), int(round(lon * 1e7)), float(alt))

    def _load_mission(self, mission_type, assembled):
        if mission_type == MISSION:
            self.nav.load_mission(assembled)
        elif mission_type == FENCE:
            self.nav.load_fence(assembled)
        elif mission_type == RALLY:
            self.nav.load_rally(assembled)
        self._take_nav_events()

    # --- modes ------------------------------------------------------------------------------------------------
    def set_mode(self, custom) -> int:
        """Enter the Blimp mode ``custom``: the MAV_RESULT (DENIED, with a STATUSTEXT saying why)."""
        if custom not in BLIMP_MODES:
            return self.deny_mode(ModeDenied(str(custom), "unknown"))
        before = self.mode
        refusal = self.nav.set_mode(MODE_OF_NUMBER[custom].nav, self.telemetry.armed, self.telemetry_fresh)
        if refusal:
            return self.deny_mode(ModeDenied(BLIMP_MODES[custom], refusal))
        self.mode_entered(before)
        return mav.MAV_RESULT_ACCEPTED

    def mode_entered(self, before):
        if self.mode != before:           # CURRENT_MODE goes out on every change, not only at its stream rate
            self.queue(self.build(mav.MAVLINK_MSG_ID_CURRENT_MODE))
        self._take_nav_events()

    def deny_mode(self, denied: ModeDenied) -> int:
        self.counters.mode_changes_denied += 1
        self.status_text(str(denied))
        return mav.MAV_RESULT_DENIED

    # --- manual control's time-out ----------------------------------------------------------------------------
    def manual_heard(self):
        self._manual_active = True
        self._manual_last = self.clock()

    def _check_manual_timeout(self, now):
        if self._manual_active and now - self._manual_last > self.config.manual_timeout_s:
            self._manual_active = False
            if self.nav.mode == NavMode.MANUAL:
                self.actions.manual_wrench(np.zeros(WRENCH_SIZE))
            self.nav.set_sticks(None, None, None, None)

    # --- messages ---------------------------------------------------------------------------------------------
    def _builders(self):
        """What the vehicle sends: message id -> a callable that builds it from the current state."""
        t, c, nav = self.telemetry, self.config, self.nav
        return {
            mav.MAVLINK_MSG_ID_HEARTBEAT:
                lambda: build.heartbeat(base_mode(nav.mode, t.armed), self.mode, self.system_status()),
            mav.MAVLINK_MSG_ID_SYS_STATUS:
                lambda: build.sys_status(nav.config.fence_enable, not self.prearm_failure(), nav.fence_breached,
                                         not (t.sim_fault or not self.telemetry_fresh),
                                         _or_bits(_or_bits(self.sensors.status_bits(), self.loop.control_bits()),
                                                  self.battery.status_bits()),
                                         self.estimator.attitude_ok, self.battery.sys_status_fields()),
            mav.MAVLINK_MSG_ID_BATTERY_STATUS: self.battery.battery_status,
            mav.MAVLINK_MSG_ID_ATTITUDE: lambda: build.attitude(t),
            mav.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: lambda: build.attitude_quaternion(t),
            mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: lambda: build.global_position_int(t, c),
            mav.MAVLINK_MSG_ID_LOCAL_POSITION_NED: lambda: build.local_position_ned(t),
            mav.MAVLINK_MSG_ID_GPS_RAW_INT: lambda: self.sensors.gps_raw_int(build.usec(t)),
            mav.MAVLINK_MSG_ID_HIGHRES_IMU: lambda: self.sensors.highres_imu(build.usec(t)),
            mav.MAVLINK_MSG_ID_SCALED_PRESSURE: lambda: self.sensors.scaled_pressure(build.boot_ms(t)),
            mav.MAVLINK_MSG_ID_VFR_HUD: lambda: build.vfr_hud(t, c),
            mav.MAVLINK_MSG_ID_HOME_POSITION: lambda: build.home_position(t, nav.home_ned_m, c),
            mav.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: build.extended_sys_state,
            mav.MAVLINK_MSG_ID_SYSTEM_TIME: lambda: build.system_time(t, self.unix_clock()),
            mav.MAVLINK_MSG_ID_DEBUG_VECT: lambda: build.nacelle(t),
            mav.MAVLINK_MSG_ID_ACTUATOR_OUTPUT_STATUS: lambda: build.actuator_output_status(t),
            mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION: lambda: build.autopilot_version(self.uid),
            MSG_ID_COMPONENT_METADATA: lambda: self.component_info.message(build.boot_ms(t)),
            mav.MAVLINK_MSG_ID_CURRENT_MODE: lambda: current_mode(self.mode),
            mav.MAVLINK_MSG_ID_WIND_COV: lambda: build.wind_cov(t, c),
            mav.MAVLINK_MSG_ID_WIND: lambda: build.wind(t),
            mav.MAVLINK_MSG_ID_AVAILABLE_MODES_MONITOR: available_modes_monitor,
            mav.MAVLINK_MSG_ID_MISSION_CURRENT: lambda: build.mission_current(nav, nav.mode == NavMode.AUTO),
            mav.MAVLINK_MSG_ID_POSITION_TARGET_GLOBAL_INT:
                lambda: build.position_target(t, target_of(nav.guidance), nav.target_heading_rad, c),
            mav.MAVLINK_MSG_ID_FENCE_STATUS: lambda: build.fence_status(nav),
            mav.MAVLINK_MSG_ID_EKF_STATUS_REPORT: self.estimator.ekf_status_report,
            mav.MAVLINK_MSG_ID_ESTIMATOR_STATUS: lambda: self.estimator.estimator_status(build.usec(t)),
            mav.MAVLINK_MSG_ID_SIM_STATE:
                lambda: build.sim_state(self.truth if self.truth.received else t, c),
        }

    def build(self, msg_id: int):
        """The message ``msg_id`` from the current state (KeyError for one the vehicle does not send)."""
        return self.builders[msg_id]()

    def can_build(self, msg_id):
        return msg_id in self.builders

    # --- incoming ---------------------------------------------------------------------------------------------
    def handle(self, msg, reply, broadcast):
        """One received message.  reply(m) answers the sender; broadcast(m) reaches every ground station.  A
        message for another vehicle or component is counted and left alone (``addressed_to``)."""
        kind = msg.get_type()
        if kind == "BAD_DATA":
            if "signature" in str(getattr(msg, "reason", "")):
                self.counters.unsigned_refused += 1      # refused by signing (unsigned, forged or replayed)
            else:
                self.counters.malformed += 1
            return
        self.counters.messages += 1
        handler = self.handlers.get(msg.get_msgId())
        if handler is None:
            return
        if not addressed_to(msg, self.config.system_id):
            self.counters.wrong_target += 1
            return
        handler(msg, reply, broadcast)

    def _handlers(self):
        """What the vehicle answers: message id -> handler(msg, reply, broadcast); the rest is counted only."""
        missions, params = self.missions, self.params

        def of(handle):                 # a handler of (msg, reply)
            return lambda msg, reply, broadcast: handle(msg, reply)

        return {
            mav.MAVLINK_MSG_ID_HEARTBEAT: self._on_heartbeat,
            mav.MAVLINK_MSG_ID_COMMAND_LONG: self._on_command_long,
            mav.MAVLINK_MSG_ID_COMMAND_INT: self._on_command_int,
            mav.MAVLINK_MSG_ID_SET_MODE: lambda msg, reply, broadcast: self.set_mode(int(msg.custom_mode)),
            mav.MAVLINK_MSG_ID_PARAM_REQUEST_LIST: of(params.on_request_list),
            mav.MAVLINK_MSG_ID_PARAM_REQUEST_READ: of(params.on_request_read),
            mav.MAVLINK_MSG_ID_PARAM_SET: params.on_set,
            mav.MAVLINK_MSG_ID_MISSION_REQUEST_LIST: of(missions.on_request_list),
            mav.MAVLINK_MSG_ID_MISSION_COUNT: of(missions.on_count),
            mav.MAVLINK_MSG_ID_MISSION_CLEAR_ALL: of(missions.on_clear),
            mav.MAVLINK_MSG_ID_MISSION_ITEM_INT: of(missions.on_item),
            mav.MAVLINK_MSG_ID_MISSION_ITEM: of(missions.on_item),
            mav.MAVLINK_MSG_ID_MISSION_REQUEST_INT: of(missions.on_request),
            mav.MAVLINK_MSG_ID_MISSION_REQUEST: of(lambda msg, reply: missions.on_request(msg, reply, as_int=False)),
            mav.MAVLINK_MSG_ID_MISSION_SET_CURRENT: self._on_mission_set_current,
            mav.MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED:
                lambda msg, reply, broadcast: guided.on_set_position_target_local_ned(self, msg, reply, broadcast),
            mav.MAVLINK_MSG_ID_SET_POSITION_TARGET_GLOBAL_INT:
                lambda msg, reply, broadcast: guided.on_set_position_target_global_int(self, msg, reply, broadcast),
            mav.MAVLINK_MSG_ID_MANUAL_CONTROL:
                lambda msg, reply, broadcast: guided.on_manual_control(self, msg, reply, broadcast),
            mav.MAVLINK_MSG_ID_TIMESYNC: self._on_timesync,
            mav.MAVLINK_MSG_ID_PING: self._on_ping,
            mav.MAVLINK_MSG_ID_FILE_TRANSFER_PROTOCOL: self._on_file_transfer_protocol,
        }

    def _on_heartbeat(self, msg, reply, broadcast):
        if msg.type == mav.MAV_TYPE_GCS:
            self.counters.gcs_heartbeats += 1
            self.link.heartbeat(self.clock())

    def _on_command_long(self, msg, reply, broadcast):
        self.commands.handle(msg, reply, msg.command, [msg.param1, msg.param2, msg.param3, msg.param4, msg.param5,
                                                       msg.param6, msg.param7])

    def _on_command_int(self, msg, reply, broadcast):
        self.commands.handle(msg, reply, msg.command, [msg.param1, msg.param2, msg.param3, msg.param4, msg.x,
                                                       msg.y, msg.z], frame=msg.frame)

    def _on_mission_set_current(self, msg, reply, broadcast):
        refusal = self.nav.set_current(int(msg.seq))
        if refusal:
            self.status_text(f"Set current item refused: {refusal}")
        reply(self.build(mav.MAVLINK_MSG_ID_MISSION_CURRENT))

    def _on_file_transfer_protocol(self, msg, reply, broadcast):
        answers = self.ftp.answers(msg)
        if answers is None:
            self.counters.malformed += 1
            return
        for answer in answers:
            reply(answer)

    def _on_timesync(self, msg, reply, broadcast):
        if msg.tc1 == 0:                 # a request: answered with this vehicle's clock, in ns
            reply(mav.MAVLink_timesync_message(int(self.clock() * 1e9), msg.ts1))

    def _on_ping(self, msg, reply, broadcast):
        if msg.target_system == 0 and msg.target_component == 0:      # a ping request, not an answer to ours
            reply(mav.MAVLink_ping_message(msg.time_usec, msg.seq, msg.get_srcSystem(), msg.get_srcComponent()))

    def allow_unsigned(self, _mav, msg_id) -> bool:
        """With signing on: link housekeeping may come unsigned; everything else is refused and counted."""
        return msg_id in UNSIGNED_ALLOWED      # a refusal comes back as BAD_DATA and is counted once, in handle


def _or_bits(a, b) -> tuple:
    """Two (present, enabled, healthy) SYS_STATUS bit sets as one."""
    return tuple(x | y for x, y in zip(a, b))
