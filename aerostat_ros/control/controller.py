"""The station-keeping and path-following controller (docs/model.md §20), without ROS.

A cascade, as ArduPilot Blimp's Loiter: position error -> velocity target (limited by max_speed_mps, the target
on a leash) -> the inner loop: LQR with integral action on the model's linearization (design.py), which turns
the velocity error, the attitude, the rates and the nacelle's swing into a body wrench (FRD) for the allocator,
the trim wrench of the commanded airspeed fed forward.  Heading hold through a yaw-rate target.  The integrators
stop winding while the request is saturated (by this controller's limits or, when it is given, by the
allocator's residual).

Modes (``Mode``): IDLE (zero request), VELOCITY (a velocity and yaw-rate setpoint), POSITION_HOLD (a position and
heading), PATH (waypoints at a speed; at the last one it holds there).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from aerostat_ros.model.dynamics import rotation_body_to_earth
from aerostat_ros.model.geometry import rz_transpose, wrap_pi
from aerostat_ros.model.state import (EULER, LX, LX_DOT, LY, LY_DOT, P, PHI, POSITION, PSI, Q, R, STATE_SIZE,
                                      TAU_L, TAU_M, TAU_X, TAU_Y, THETA, U, V, VELOCITY, W, WRENCH_SIZE)

from aerostat_ros.model.linear import REDUCED_STATES
from aerostat_ros.validation import MAX_POSITION_M, checked_vector

from .design import INTEGRATED, N_REDUCED, GainSchedule
from .params import ControllerParams

MAX_SPEED_SETPOINT_MPS = 100.0
MAX_PATH_WAYPOINTS = 1000           # a path has no more (as a mission has no more items)
FLOW_FRAME_MIN_SPEED_MPS = 0.05     # below this commanded speed the flow frame keeps its last direction
MAX_STEP_S = 0.5                    # a longer gap between updates integrates as this long


class Mode(Enum):
    """What the controller flies: nothing, a velocity, a position hold or a path."""
    IDLE = "idle"
    VELOCITY = "velocity"
    POSITION_HOLD = "position_hold"
    PATH = "path"


class SetpointRejected(ValueError):
    """A setpoint that cannot be flown; the message names the fault (the last good one stays)."""


def _finite_vector(name, values, size, bound):
    return checked_vector(name, values, size, bound, SetpointRejected)


def _finite(name, value, low, high):
    if value is None:
        return None
    v = float(value)
    if not (math.isfinite(v) and low <= v <= high):
        raise SetpointRejected(f"{name} must be finite in [{low:g}, {high:g}], got {value!r}")
    return v


@dataclass(frozen=True)
class IdleSetpoint:
    """Fly nothing: the controller idle.  ``stop`` also asks for a zero wrench at once (LAND: thrust off), where
    plain idle leaves the wrench to another source (MANUAL: the sticks)."""
    stop: bool = False


@dataclass(frozen=True)
class PositionSetpoint:
    """Hold a position (NED, m) and a heading (rad from north; None: the heading when it was set)."""
    position_ned_m: tuple
    heading_rad: float | None = None

    def __post_init__(self):
        object.__setattr__(self, "position_ned_m",
                           tuple(_finite_vector("position", self.position_ned_m, 3, MAX_POSITION_M)))
        object.__setattr__(self, "heading_rad", _finite("heading", self.heading_rad, -100.0, 100.0))


@dataclass(frozen=True)
class VelocitySetpoint:
    """Fly a velocity (NED, m/s) and a yaw rate (rad/s)."""
    velocity_ned_mps: tuple
    yaw_rate_radps: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "velocity_ned_mps",
                           tuple(_finite_vector("velocity", self.velocity_ned_mps, 3, MAX_SPEED_SETPOINT_MPS)))
        object.__setattr__(self, "yaw_rate_radps", _finite("yaw rate", self.yaw_rate_radps, -10.0, 10.0))


@dataclass(frozen=True)
class PathSetpoint:
    """Waypoints (NED, m) flown in order at a speed, each reached within an acceptance radius."""
    waypoints_ned_m: tuple
    speed_mps: float | None = None            # None: path_speed_mps
    acceptance_radius_m: float | None = None  # None: acceptance_radius_m

    def __post_init__(self):
        if len(self.waypoints_ned_m) > MAX_PATH_WAYPOINTS:
            raise SetpointRejected(f"a path has at most {MAX_PATH_WAYPOINTS} waypoints, got "
                                   f"{len(self.waypoints_ned_m)}")
        wps = tuple(tuple(_finite_vector(f"waypoint {i}", w, 3, MAX_POSITION_M))
                    for i, w in enumerate(self.waypoints_ned_m))
        if not wps:
            raise SetpointRejected("a path needs at least one waypoint")
        object.__setattr__(self, "waypoints_ned_m", wps)
        object.__setattr__(self, "speed_mps", _finite("path speed", self.speed_mps, 0.01, MAX_SPEED_SETPOINT_MPS))
        object.__setattr__(self, "acceptance_radius_m",
                           _finite("acceptance radius", self.acceptance_radius_m, 0.01, 1e4))


@dataclass
class ControlOutput:
    """One update's result: the body wrench request (FRD, N and N m) and what the diagnostics show."""
    wrench_frd: np.ndarray
    mode: Mode
    position_error_m: float = 0.0          # horizontal distance to the position target (hold, path)
    velocity_error_mps: float = 0.0        # |velocity - target| (ground frame)
    saturated: bool = False                # the request was clipped to the limits, or the allocator fell short
    integrator_n: np.ndarray = field(default_factory=lambda: np.zeros(3))   # the force the integrators hold
    path_index: int = -1                   # the waypoint being flown to (path), -1 otherwise
    velocity_target_ned_mps: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @classmethod
    def zero(cls, mode: Mode = Mode.IDLE):
        return cls(np.zeros(WRENCH_SIZE), mode)


def to_flow_frame(x, chi):
    """The reduced quantities of a state seen in the body frame turned by chi about z (small roll and pitch)."""
    y = x.copy()
    y[U], y[V] = rz_transpose(x[U], x[V], chi)
    y[P], y[Q] = rz_transpose(x[P], x[Q], chi)
    y[PHI], y[THETA] = rz_transpose(x[PHI], x[THETA], chi)
    y[LX], y[LY] = rz_transpose(x[LX], x[LY], chi)
    y[LX_DOT], y[LY_DOT] = rz_transpose(x[LX_DOT], x[LY_DOT], chi)
    return y


def wrench_to_flow_frame(tau, chi):
    """A body wrench's components in the flow frame (the body frame turned by chi about z)."""
    return wrench_from_flow_frame(tau, -chi)


def wrench_from_flow_frame(tau, chi):
    """A flow-frame wrench's components in the body frame."""
    out = tau.copy()
    out[TAU_X], out[TAU_Y] = rz_transpose(tau[TAU_X], tau[TAU_Y], -chi)
    out[TAU_L], out[TAU_M] = rz_transpose(tau[TAU_L], tau[TAU_M], -chi)
    return out


class StationKeepingController:
    """The controller for one vehicle.  Call :meth:`update` with each state estimate (16 elements, NED/FRD)."""

    def __init__(self, schedule: GainSchedule, params: ControllerParams = ControllerParams()):
        self.schedule = schedule
        self.params = params
        self.mode = Mode.IDLE
        self.setpoint = None
        self.reset()

    def reset(self):
        self.integral = np.zeros(len(INTEGRATED))   # integrals of the velocity errors (flow frame), m
        self.chi = 0.0
        self.t_s = None
        self.last_request = np.zeros(WRENCH_SIZE)      # as sent (within the limits)
        self.last_unclipped = np.zeros(WRENCH_SIZE)    # as computed
        self.path_index = -1
        self.carrot = None
        self.path_speed_mps = self.params.max_speed_mps    # the carrot's speed on the current leg
        self.hold_heading = None

    # --- setpoints -------------------------------------------------------------------------------------------
    def set_position(self, sp: PositionSetpoint, x=None):
        """Hold a position (a mode change to POSITION_HOLD)."""
        self.setpoint = sp
        self.hold_heading = sp.heading_rad if sp.heading_rad is not None else (
            float(x[PSI]) if x is not None else 0.0)
        self.mode = Mode.POSITION_HOLD

    def set_velocity(self, sp: VelocitySetpoint):
        self.setpoint = sp
        self.mode = Mode.VELOCITY

    def set_path(self, sp: PathSetpoint, x):
        """Fly a path from where the vehicle is (x: its state)."""
        self.setpoint = sp
        self.path_waypoints = np.asarray(sp.waypoints_ned_m, dtype=float)     # converted once, not every update
        self.path_index = 0
        self.path_start = np.asarray(x[POSITION], dtype=float).copy()
        self.carrot = self.path_start.copy()
        self.mode = Mode.PATH

    def idle(self):
        self.mode = Mode.IDLE
        self.setpoint = None
        self.reset()

    def hold(self):
        """Its output is not in use (a zero request goes out instead: the state estimate is stale): the
        integrators keep what they hold and do not wind over the gap, and the next update starts from a zero
        request, what was sent."""
        self.t_s = None
        self.last_request = np.zeros(WRENCH_SIZE)
        self.last_unclipped = np.zeros(WRENCH_SIZE)

    # --- the loop --------------------------------------------------------------------------------------------
    def update(self, t_s: float, x, achieved_frd=None) -> ControlOutput:
        """The wrench request for a state estimate at time t_s (s); ``achieved_frd``: what the allocator made of
        the last request (for the anti-windup), if known."""
        x = np.asarray(x, dtype=float)
        if x.shape != (STATE_SIZE,) or not np.all(np.isfinite(x)) or not math.isfinite(t_s):
            raise ValueError("a state estimate is 16 finite values at a finite time")
        if self.mode == Mode.IDLE:
            self.t_s = t_s
            return ControlOutput.zero()
        dt = 0.0 if self.t_s is None else min(max(t_s - self.t_s, 0.0), MAX_STEP_S)
        self.t_s = t_s
        p = self.params
        target_v, yaw_rate, pos_err = self._outer_loop(x, dt)

        # the inner loop in the flow frame (x along the commanded horizontal velocity in the body frame)
        rot = rotation_body_to_earth(*x[EULER])
        v_cmd_b = rot.T @ target_v
        speed = math.hypot(v_cmd_b[0], v_cmd_b[1])
        if speed > FLOW_FRAME_MIN_SPEED_MPS:
            self.chi = math.atan2(v_cmd_b[1], v_cmd_b[0])
        gain, trim_state, trim_wrench = self.schedule.at(speed)
        xf = to_flow_frame(x, self.chi)
        ref = trim_state.copy()
        ref[W] += v_cmd_b[2]
        ref[R] = yaw_rate
        err = np.array([xf[i] - ref[i] for i in REDUCED_STATES])
        vel_err = np.array([xf[i] - ref[i] for i in INTEGRATED])

        # anti-windup: an integrator winds only while its axis is not saturated the way it would push, and unwinds
        # at that rate while it is.  The shortfall is the last request as computed against what came of it:
        # clipped by this controller's limits, then made by the allocator (its achieved wrench, when given).
        made = self.last_request if achieved_frd is None else np.asarray(achieved_frd, dtype=float)
        residual_f = wrench_to_flow_frame(self.last_unclipped - made, self.chi)
        pushes = -np.diag(gain[:len(INTEGRATED), N_REDUCED:]) * vel_err   # d(request on axis k) / dt from winding
        for k in range(len(INTEGRATED)):
            limited = abs(residual_f[k]) > p.saturation_tolerance_n and pushes[k] * residual_f[k] > 0
            if limited:                 # back-calculation: it unwinds at the rate it would have wound
                self.integral[k] -= vel_err[k] * dt
            else:
                self.integral[k] += vel_err[k] * dt
            cap = p.integrator_limit_n / max(abs(gain[k, N_REDUCED + k]), 1e-9)
            self.integral[k] = min(max(self.integral[k], -cap), cap)

        tau_f = trim_wrench - gain @ np.concatenate([err, self.integral])
        request = wrench_from_flow_frame(tau_f, self.chi)
        limits = np.array([p.max_force_n] * 3 + [p.max_moment_nm] * 3)
        clipped = np.clip(request, -limits, limits)
        saturated = bool(np.any(np.abs(request - clipped) > 0.0)) or bool(
            np.any(np.abs(residual_f) > p.saturation_tolerance_n))
        self.last_request, self.last_unclipped = clipped, request
        integ_force = np.array([-gain[k, N_REDUCED + k] * self.integral[k] for k in range(len(INTEGRATED))])
        ground_v = rot @ x[VELOCITY]
        return ControlOutput(clipped, self.mode, pos_err, float(np.linalg.norm(ground_v - target_v)), saturated,
                             integ_force, self.path_index if self.mode == Mode.PATH else -1, target_v)

    def _outer_loop(self, x, dt):
        """(velocity target NED, yaw-rate target, horizontal position error)."""
        p = self.params
        pos = x[POSITION]
        if self.mode == Mode.VELOCITY:
            v = np.asarray(self.setpoint.velocity_ned_mps, dtype=float)
            return self._limit(v), float(np.clip(self.setpoint.yaw_rate_radps, -p.max_yaw_rate_radps,
                                                 p.max_yaw_rate_radps)), 0.0
        cap = p.max_speed_mps
        if self.mode == Mode.PATH:
            target, feed, heading = self._path_target(pos, dt)
            cap = min(cap, self.path_speed_mps)     # a path flies at its speed: catching up on the carrot too
        else:
            target, feed, heading = np.asarray(self.setpoint.position_ned_m, dtype=float), np.zeros(3), \
                self.hold_heading
        err = target - pos
        horiz = math.hypot(err[0], err[1])
        if horiz > p.leash_m:                      # the target on a leash
            err[:2] *= p.leash_m / horiz
        v = self._limit(feed + p.position_gain_per_s * err, cap)
        yaw_rate = float(np.clip(p.heading_gain_per_s * wrap_pi(heading - x[PSI]), -p.max_yaw_rate_radps,
                                 p.max_yaw_rate_radps))
        return v, yaw_rate, horiz

    def _limit(self, v, horizontal_mps=None):
        """v within the horizontal speed (max_speed_mps unless less is given) and the climb rate."""
        p = self.params
        cap = p.max_speed_mps if horizontal_mps is None else horizontal_mps
        out = np.asarray(v, dtype=float).copy()
        h = math.hypot(out[0], out[1])
        if h > cap:
            out[:2] *= cap / h
        out[2] = min(max(out[2], -p.max_climb_mps), p.max_climb_mps)
        return out

    def _path_target(self, pos, dt):
        """(carrot position, velocity feed-forward, heading): the carrot moves along the current leg at the path
        speed, slowing towards its end (path_accel_mps2), no more than the leash ahead of the vehicle; a waypoint
        within the acceptance radius is reached."""
        sp, p = self.setpoint, self.params
        speed = min(sp.speed_mps or p.path_speed_mps, p.max_speed_mps)
        self.path_speed_mps = speed                # the cap on the vehicle: the leg's speed, not the carrot's slowing
        radius = sp.acceptance_radius_m or p.acceptance_radius_m
        wps = self.path_waypoints
        while self.path_index < len(wps) and np.linalg.norm((wps[self.path_index] - pos)[:2]) < radius:
            self.path_index += 1
        if self.path_index >= len(wps):            # the last one reached: hold there
            last = wps[-1]
            self.set_position(PositionSetpoint(tuple(last), self.hold_heading), None)
            self.path_speed_mps = p.max_speed_mps
            return last, np.zeros(3), self.hold_heading
        start = self.path_start if self.path_index == 0 else wps[self.path_index - 1]
        end = wps[self.path_index]
        leg = end - start
        length = float(np.linalg.norm(leg))
        direction = leg / length if length > 1e-9 else np.zeros(3)
        along = float(np.dot(self.carrot - start, direction)) if length > 1e-9 else 0.0
        if np.linalg.norm((self.carrot - start) - along * direction) > 1e-6 or along < 0:
            along = max(float(np.dot(pos - start, direction)), 0.0)   # a new leg: start from the vehicle's projection
        vehicle_along = float(np.dot(pos - start, direction))
        # slower towards the waypoint, so the turn there (or the stop at the last) is flown: v <= sqrt(2 a d)
        speed = min(speed, math.sqrt(2.0 * p.path_accel_mps2 * max(length - along, 0.0)) + FLOW_FRAME_MIN_SPEED_MPS)
        along = min(along + speed * dt, vehicle_along + p.leash_m, length)
        self.carrot = start + along * direction
        heading = math.atan2(direction[1], direction[0]) if length > 1e-9 else (self.hold_heading or 0.0)
        self.hold_heading = heading
        feed = speed * direction if along < length else np.zeros(3)
        return self.carrot, feed, heading
