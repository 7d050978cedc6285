"""COMMAND_LONG and COMMAND_INT: a dispatch table, command -> handler, over the vehicle's facade (no ROS).  Each
handler returns the MAV_RESULT the COMMAND_ACK carries, or None when it acknowledges later itself (arming and
reboot wait for the simulator).  A command nobody handles is UNSUPPORTED and counted."""

from __future__ import annotations

import math
from typing import Protocol

from aerostat_ros.control.mission_items import MissionRejected
from aerostat_ros.control.navigator import NavMode

from . import mavlink2 as mav
from .mission import GLOBAL_FRAMES, global_position
from .modes import NUMBER_OF_NAV, STANDARD_MODES, ModeDenied, available_modes, mode_of_set_mode
from .streams import MAX_STREAM_RATE_HZ, STREAM_OF_ID, STREAMS

FORCE_ARM_MAGIC = 21196
# the parameters a command cannot do without (indices from 0): NaN or inf there is DENIED, never read as 0
REQUIRED = {
    mav.MAV_CMD_COMPONENT_ARM_DISARM: (0,),
    mav.MAV_CMD_DO_SET_MODE: (0, 1),
    mav.MAV_CMD_DO_SET_STANDARD_MODE: (0,),
    mav.MAV_CMD_DO_SET_MISSION_CURRENT: (0,),
    mav.MAV_CMD_DO_PAUSE_CONTINUE: (0,),
    mav.MAV_CMD_REQUEST_MESSAGE: (0,),
    mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN: (0,),
    mav.MAV_CMD_SET_MESSAGE_INTERVAL: (0, 1),
    mav.MAV_CMD_DO_SET_HOME: (0,),
}


def int_param(value) -> int:
    """A command parameter as an integer; unused parameters come as NaN (MAVSDK), which reads as 0."""
    return int(round(value)) if math.isfinite(value) else 0


class CommandTarget(Protocol):
    """What a command acts on (the Vehicle facade, mavlink/vehicle.py), each member named here."""

    config: object                   # VehicleConfig: home, the system id
    counters: object                 # Counters: what was refused or handled
    nav: object                      # the Navigator: modes, missions, go-to, speed
    telemetry: object                # the pose flown on (armed, position)
    actions: object                  # Actions: arm and reset, answered later
    mode: int                        # the custom mode now
    telemetry_fresh: bool
    arming: object                   # Arming: the armed state's owner (an accepted arm or disarm goes there)

    def status_text(self, text: str, severity=None): ...
    def refusal(self, kind: str, text: str): ...
    def build(self, msg_id): ...
    def can_build(self, msg_id) -> bool: ...
    def queue(self, msg): ...
    def set_rate(self, name: str, rate_hz: float): ...
    def set_mode(self, custom) -> int: ...
    def mode_entered(self, before): ...
    def deny_mode(self, denied) -> int: ...
    def prearm_failure(self) -> str: ...
    def geodetic(self, ned_m): ...


class Commands:
    """The commands the vehicle answers; ``table`` maps each MAV_CMD to its handler(msg, reply, params, frame)."""

    def __init__(self, vehicle: CommandTarget):
        self.v = vehicle
        self.table = {
            mav.MAV_CMD_COMPONENT_ARM_DISARM: self.arm,
            mav.MAV_CMD_DO_SET_MODE: self.set_mode,
            mav.MAV_CMD_NAV_RETURN_TO_LAUNCH: lambda msg, reply, p, f: vehicle.set_mode(NUMBER_OF_NAV[NavMode.RTL]),
            mav.MAV_CMD_NAV_LAND: lambda msg, reply, p, f: vehicle.set_mode(NUMBER_OF_NAV[NavMode.LAND]),
            mav.MAV_CMD_DO_SET_STANDARD_MODE: self.standard_mode,
            mav.MAV_CMD_DO_REPOSITION: self.reposition,
            mav.MAV_CMD_DO_SET_HOME: self.set_home,
            mav.MAV_CMD_DO_CHANGE_SPEED: self.change_speed,
            mav.MAV_CMD_MISSION_START: self.mission_start,
            mav.MAV_CMD_DO_SET_MISSION_CURRENT: self.set_mission_current,
            mav.MAV_CMD_DO_PAUSE_CONTINUE: self.pause_continue,
            mav.MAV_CMD_REQUEST_MESSAGE: self.request_message,
            mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
                lambda msg, reply, p, f: self._accept_and_send(msg, reply, p, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION),
            mav.MAV_CMD_GET_HOME_POSITION:
                lambda msg, reply, p, f: self._accept_and_send(msg, reply, p, mav.MAVLINK_MSG_ID_HOME_POSITION),
            mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN: self.reboot,
            mav.MAV_CMD_SET_MESSAGE_INTERVAL: self.set_interval,
        }

    def handle(self, msg, reply, command, params, frame=None):
        """One command, answered with its COMMAND_ACK (now, or when its handler acknowledges)."""
        v = self.v
        v.counters.commands += 1
        handler = self.table.get(command)
        missing = [i + 1 for i in REQUIRED.get(command, ()) if not math.isfinite(params[i])]
        if handler is None:
            v.counters.commands_unsupported += 1
            result = mav.MAV_RESULT_UNSUPPORTED
        elif missing:
            v.refusal(f"command_{command}", f"Command {command}: param{'s' if len(missing) > 1 else ''} "
                                            f"{', '.join(map(str, missing))} must be a number", "commands_denied")
            result = mav.MAV_RESULT_DENIED
        else:
            result = handler(msg, reply, params, frame)
        if result is not None:
            ack(reply, msg, command, result)

    # --- arming, modes, reboot ------------------------------------------------------------------------------
    def arm(self, msg, reply, p, frame):
        v = self.v
        arm = p[0] >= 0.5
        force = int_param(p[1]) == FORCE_ARM_MAGIC
        failure = v.prearm_failure()
        if arm and failure and not (force and v.telemetry_fresh):
            v.counters.commands_denied += 1
            v.status_text(f"Arm refused: {failure}", mav.MAV_SEVERITY_CRITICAL)
            return mav.MAV_RESULT_DENIED

        def done(result, text=""):
            if result == mav.MAV_RESULT_ACCEPTED:
                v.arming.answered(arm)         # the heartbeat shows it at once
            elif text:
                v.status_text(text, mav.MAV_SEVERITY_ERROR)
            ack(reply, msg, mav.MAV_CMD_COMPONENT_ARM_DISARM, result)

        v.actions.arm(arm, done)
        return None

    def set_mode(self, msg, reply, p, frame):
        try:
            number = mode_of_set_mode(int_param(p[0]), int_param(p[1]), int_param(p[2]))
        except ModeDenied as exc:
            return self.v.deny_mode(exc)
        return self.v.set_mode(number)

    def standard_mode(self, msg, reply, p, frame):
        number = STANDARD_MODES.get(int_param(p[0]))
        if number is None:
            return self.v.deny_mode(ModeDenied(f"standard {int_param(p[0])}",
                                               "no mode of this vehicle is that standard mode"))
        return self.v.set_mode(number)

    def reboot(self, msg, reply, p, frame):
        """param1 = 1 (reboot the autopilot) resets the simulation to its initial state, disarmed, as a SITL
        reboot does; 0 does nothing; a shutdown or a bootloader restart is not something a simulator does."""
        v = self.v
        action = int_param(p[0])
        if action == 0:
            return mav.MAV_RESULT_ACCEPTED
        if action != 1:
            v.counters.commands_unsupported += 1
            return mav.MAV_RESULT_UNSUPPORTED

        def done(result, text=""):
            if result == mav.MAV_RESULT_ACCEPTED:
                before = v.mode
                v.nav.set_mode(NavMode.MANUAL)
                v.mode_entered(before)
                v.status_text("Reboot: simulation reset to its initial state", mav.MAV_SEVERITY_NOTICE)
            elif text:
                v.status_text(text, mav.MAV_SEVERITY_ERROR)
            ack(reply, msg, mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, result)

        v.actions.reset_simulation(done)
        return None

    # --- messages on request, stream intervals ----------------------------------------------------------------
    def request_message(self, msg, reply, p, frame):
        v = self.v
        msg_id = int_param(p[0])
        if msg_id == mav.MAVLINK_MSG_ID_AVAILABLE_MODES:
            modes = available_modes(int_param(p[1]))
            ack(reply, msg, mav.MAV_CMD_REQUEST_MESSAGE, mav.MAV_RESULT_ACCEPTED if modes else mav.MAV_RESULT_DENIED)
            for m in modes:
                reply(m)
            return None
        if not v.can_build(msg_id):
            v.counters.commands_unsupported += 1
            return mav.MAV_RESULT_UNSUPPORTED
        m = v.build(msg_id)
        ack(reply, msg, mav.MAV_CMD_REQUEST_MESSAGE,
            mav.MAV_RESULT_ACCEPTED if m is not None else mav.MAV_RESULT_DENIED)
        if m is not None:
            reply(m)
        return None

    def _accept_and_send(self, msg, reply, p, msg_id):
        command = (mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES if msg_id == mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION
                   else mav.MAV_CMD_GET_HOME_POSITION)
        ack(reply, msg, command, mav.MAV_RESULT_ACCEPTED)
        reply(self.v.build(msg_id))
        return None

    def set_interval(self, msg, reply, p, frame):
        v = self.v
        msg_id, interval_us = int_param(p[0]), int_param(p[1])
        name = STREAM_OF_ID.get(msg_id)
        if name is None:
            v.counters.commands_unsupported += 1
            return mav.MAV_RESULT_UNSUPPORTED
        if interval_us == -1:
            v.set_rate(name, 0.0)
        elif interval_us == 0:
            v.set_rate(name, v.config.rates_hz.get(name, STREAMS[name][1]))
        elif interval_us > 0:
            if 1e6 / interval_us > MAX_STREAM_RATE_HZ:
                v.refusal("interval", f"Message interval {interval_us} us: at most {MAX_STREAM_RATE_HZ:g} Hz "
                                      f"({1e6 / MAX_STREAM_RATE_HZ:g} us)", "commands_denied")
                return mav.MAV_RESULT_DENIED
            v.set_rate(name, 1e6 / interval_us)
        else:
            return mav.MAV_RESULT_DENIED
        return mav.MAV_RESULT_ACCEPTED

    # --- guided flight and missions ---------------------------------------------------------------------------
    def reposition(self, msg, reply, p, frame):
        """DO_REPOSITION as QGroundControl and MAVSDK send it: param1 ground speed (< 0: default), param2 flags
        (CHANGE_MODE: switch to LOITER), param4 yaw in radians (NaN: keep), lat/lon/alt."""
        v = self.v
        try:
            target = global_ned(v, p[4], p[5], p[6], frame)
            yaw = p[3] if math.isfinite(p[3]) else None
            speed = p[0] if math.isfinite(p[0]) and p[0] > 0 else None
            refusal = v.nav.go_to(target, yaw, speed, bool(int_param(p[1]) & mav.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE),
                                  v.telemetry.armed, v.telemetry_fresh)
        except (ValueError, MissionRejected) as exc:
            v.refusal("reposition", f"Go-to refused: {exc}")
            return mav.MAV_RESULT_DENIED
        if refusal:
            v.refusal("reposition", f"Go-to refused: {refusal}")
            return mav.MAV_RESULT_DENIED
        v.mode_entered(-1)
        return mav.MAV_RESULT_ACCEPTED

    def set_home(self, msg, reply, p, frame):
        v = self.v
        try:
            if int_param(p[0]) == 1:
                if not v.telemetry_fresh:
                    raise ValueError("no position to use")
                home = tuple(v.telemetry.position_ned_m.tolist())
            elif int_param(p[0]) == 0:
                home = global_ned(v, p[4], p[5], p[6], frame)
            else:
                raise ValueError(f"param1 {p[0]!r}: 1 (here) or 0 (the position given)")
            v.nav.set_home(home)
        except (ValueError, MissionRejected) as exc:
            v.refusal("set_home", f"Set home refused: {exc}")
            return mav.MAV_RESULT_DENIED
        lat, lon, alt = v.geodetic(home)
        v.status_text(f"Home set: {lat:.6f}, {lon:.6f}, {alt:.1f} m", mav.MAV_SEVERITY_INFO)
        v.queue(v.build(mav.MAVLINK_MSG_ID_HOME_POSITION))
        return mav.MAV_RESULT_ACCEPTED

    def change_speed(self, msg, reply, p, frame):
        speed = p[1]
        if speed == -1.0:
            return mav.MAV_RESULT_ACCEPTED             # "no change"
        try:
            self.v.nav.set_speed(None if speed == -2.0 else speed)
        except (ValueError, MissionRejected) as exc:
            self.v.refusal("speed", f"Speed refused: {exc}")
            return mav.MAV_RESULT_DENIED
        return mav.MAV_RESULT_ACCEPTED

    def mission_start(self, msg, reply, p, frame):
        v = self.v
        before = v.mode
        refusal = v.nav.start_mission(int_param(p[0]), v.telemetry.armed, v.telemetry_fresh)
        if refusal:
            v.counters.commands_denied += 1
            v.status_text(f"Mission start refused: {refusal}")
            return mav.MAV_RESULT_DENIED
        v.mode_entered(before)
        return mav.MAV_RESULT_ACCEPTED

    def set_mission_current(self, msg, reply, p, frame):
        v = self.v
        refusal = v.nav.set_current(int_param(p[0]))
        if refusal:
            v.status_text(f"Set current item refused: {refusal}")
            return mav.MAV_RESULT_DENIED
        v.queue(v.build(mav.MAVLINK_MSG_ID_MISSION_CURRENT))
        return mav.MAV_RESULT_ACCEPTED

    def pause_continue(self, msg, reply, p, frame):
        return self.v.set_mode(NUMBER_OF_NAV[NavMode.AUTO if int_param(p[0]) == 1 else NavMode.HOLD])


def ack(reply, msg, command, result):
    reply(mav.MAVLink_command_ack_message(command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()))


def global_ned(vehicle, x, y, z, frame):
    """The local NED point of a position given as COMMAND_INT and the targets give it (frame, degE7) or as
    COMMAND_LONG does (frame None: degrees, altitude AMSL); MissionRejected naming what is wrong."""
    if frame is None:
        return global_position(x, y, z, False, vehicle.geo())
    if frame not in GLOBAL_FRAMES:
        raise ValueError(f"frame {frame}: global frames only")
    return global_position(x * 1e-7, y * 1e-7, z, GLOBAL_FRAMES[frame] == "relative", vehicle.geo())
