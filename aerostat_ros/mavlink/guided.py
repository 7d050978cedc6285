"""Guided input that is not a command (no ROS): SET_POSITION_TARGET_LOCAL_NED and _GLOBAL_INT (a position for
LOITER to hold, or a velocity for VELOCITY mode, as the type mask says) and MANUAL_CONTROL (a wrench request in
MANUAL, the sticks of VELOCITY and LOITER).  Handlers over the vehicle's facade; the caller has checked the
addressing."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from aerostat_ros.control.mission_items import MissionRejected
from aerostat_ros.control.navigator import NavMode
from aerostat_ros.model.geometry import rz

from . import mavlink2 as mav
from .commands import global_ned
from .messages import IGNORE_ACCEL, IGNORE_POSITION, IGNORE_VELOCITY, IGNORE_YAW, IGNORE_YAW_RATE


class GuidedTarget(Protocol):
    """What a guided input acts on (the Vehicle facade, mavlink/vehicle.py), each member named here."""

    config: object                   # VehicleConfig: home, the manual-control scales
    counters: object                 # Counters: targets refused, manual inputs
    nav: object                      # the Navigator: the target, the sticks
    telemetry: object                # the pose flown on
    link: object                     # the ground-station link watch (a manual input is a sign of life)
    actions: object                  # Actions: the manual wrench
    clock: object                    # the vehicle's clock

    def refusal(self, kind: str, text: str): ...
    def manual_heard(self): ...

STICK_NONE = 0x7FFF              # MANUAL_CONTROL: this axis is not sent


def target(v: GuidedTarget, mask, position_ned, velocity_ned, yaw, yaw_rate, what):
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
            refusal = v.nav.go_to(tuple(position_ned().tolist()), heading, None, change_mode=False)
        else:
            rate = 0.0 if mask & IGNORE_YAW_RATE else yaw_rate
            refusal = v.nav.velocity_target(velocity_ned(), rate)
            if not refusal:
                v.link.velocity_target(v.clock())
    except (ValueError, MissionRejected) as exc:
        v.refusal(what, f"{what} refused: {exc}")
        return
    if refusal:
        v.refusal(what, f"{what} refused: {refusal}")


def on_set_position_target_local_ned(v: GuidedTarget, msg, reply, broadcast):
    frame, t = msg.coordinate_frame, v.telemetry
    psi = t.euler()[2]

    def heading_to_ned(vec):                   # BODY frames: x forward, y right about the heading, z down
        return np.array([*rz(vec[0], vec[1], psi), vec[2]])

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
        vel = np.array([msg.vx, msg.vy, msg.vz], dtype=float)
        if frame in (mav.MAV_FRAME_LOCAL_NED, mav.MAV_FRAME_LOCAL_OFFSET_NED):
            return vel
        if frame in (mav.MAV_FRAME_BODY_NED, mav.MAV_FRAME_BODY_OFFSET_NED):
            return heading_to_ned(vel)
        raise ValueError(f"frame {frame} for a velocity (LOCAL_NED, BODY_NED)")

    target(v, msg.type_mask, position, velocity, msg.yaw, msg.yaw_rate, "Position target")


def on_set_position_target_global_int(v: GuidedTarget, msg, reply, broadcast):
    frame = msg.coordinate_frame

    def position():
        return np.array(global_ned(v, msg.lat_int, msg.lon_int, msg.alt, frame))

    def velocity():
        return np.array([msg.vx, msg.vy, msg.vz], dtype=float)

    target(v, msg.type_mask, position, velocity, msg.yaw, msg.yaw_rate, "Global position target")


def stick(value, center=0) -> float:
    """A MANUAL_CONTROL axis in [-1, 1] (0 when not sent); ``center`` is the throttle's no-heave value."""
    if value == STICK_NONE:
        return 0.0
    return max(-1.0, min(1.0, (value - center) / (1000.0 - center if center else 1000)))


def on_manual_control(v: GuidedTarget, msg, reply, broadcast):
    """MAVLink's axes are the body's FRD ones: x forward, y right, r yaw right; z is throttle, up."""
    if v.nav.mode not in (NavMode.MANUAL, NavMode.VELOCITY, NavMode.LOITER):
        return
    v.counters.manual_inputs += 1
    c = v.config
    surge, sway, yaw = stick(msg.x), stick(msg.y), stick(msg.r)
    heave_up = stick(msg.z, c.manual_z_center)
    v.manual_heard()
    if v.nav.mode != NavMode.MANUAL:
        v.nav.set_sticks(surge, sway, heave_up, yaw)
        return
    wrench_frd = np.array([surge * c.manual_max_force_n, sway * c.manual_max_force_n,
                           -heave_up * c.manual_max_force_n, 0.0, 0.0, yaw * c.manual_max_moment_nm])
    v.actions.manual_wrench(wrench_frd)
