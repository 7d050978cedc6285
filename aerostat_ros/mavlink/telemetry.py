"""What the MAVLink vehicle takes in from the simulator, checked at the edge (no ROS): every value finite, every
array its size, every time non-negative, every quantity within a bound that a real aerostat and MAVLink's
integer fields can both hold.  A sample that breaks one is refused whole with a ``TelemetryRejected`` naming
the fault; the vehicle keeps streaming its last good state.  Packing then clamps each value to its MAVLink field
(``int_field``, ``float_field``) as a second line of defence, so no message can fail to pack.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from aerostat_ros.model.thrusters import THRUSTER_COUNT
from aerostat_ros.validation import checked_vector

# bounds on what the simulator may report (a real aerostat stays far inside them; MAVLink's fields hold them)
MAX_DISTANCE_M = 1.0e6          # from home, per axis (GLOBAL_POSITION_INT altitude in mm fits int32 up to 2.1e6 m)
MAX_SPEED_MPS = 300.0           # per axis (GLOBAL_POSITION_INT vx, vy, vz in cm/s are int16: 327 m/s)
MAX_RATE_RADPS = 100.0
MAX_THRUST_N = 1.0e6
MAX_TENSION_N = 1.0e7
MAX_SIM_TIME_S = 4.0e6          # ATTITUDE.time_boot_ms is uint32 ms: 49.7 days
QUATERNION_NORM = (0.5, 2.0)    # a quaternion whose norm is outside this is not a rotation (normalised otherwise)
SWING_ANGLES = 2
WIND_VARIANCE_TIME_S = 10.0      # the running mean and variance of the wind (WIND_COV) over about this sim time


class TelemetryRejected(ValueError):
    """A simulator sample the vehicle refuses; the message names the fault."""


@dataclass
class Telemetry:
    """The vehicle's state, in MAVLink's frames (NED earth, FRD body), as the node last saw it."""
    received: bool = False
    updated_monotonic: float = -math.inf
    sim_time_s: float = 0.0
    position_ned_m: np.ndarray = field(default_factory=lambda: np.zeros(3))
    q_ned_frd: np.ndarray = field(default_factory=lambda: np.array([1.0, 0, 0, 0]))
    velocity_ned_mps: np.ndarray = field(default_factory=lambda: np.zeros(3))
    velocity_frd_mps: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rates_frd_radps: np.ndarray = field(default_factory=lambda: np.zeros(3))
    thrust_n: np.ndarray = field(default_factory=lambda: np.zeros(THRUSTER_COUNT))
    tilt_rad: np.ndarray = field(default_factory=lambda: np.zeros(THRUSTER_COUNT))
    swing_rad: np.ndarray = field(default_factory=lambda: np.zeros(SWING_ANGLES))
    tension_n: float = 0.0
    wind_ned_mps: np.ndarray = field(default_factory=lambda: np.zeros(3))
    wind_var_horiz_m2ps2: float = 0.0      # variance of the wind about its running mean (WIND_COV)
    wind_var_vert_m2ps2: float = 0.0
    wind_mean_ned_mps: np.ndarray = field(default_factory=lambda: np.zeros(3))
    wind_time_s: float = -math.inf
    armed: bool = False
    sim_fault: str = ""

    def euler(self):
        from aerostat_ros import frames

        return frames.euler_zyx_from_quat(self.q_ned_frd)

    def fold_wind(self, t_s: float, wind_ned_mps: np.ndarray):
        """A checked wind sample: kept, and folded into the running mean and variance (an exponential window of
        WIND_VARIANCE_TIME_S); a sample that is not later than the last one starts them again."""
        if not math.isfinite(self.wind_time_s) or t_s <= self.wind_time_s:
            self.wind_mean_ned_mps = wind_ned_mps.copy()
            self.wind_var_horiz_m2ps2 = self.wind_var_vert_m2ps2 = 0.0
        else:
            a = 1.0 - math.exp(-(t_s - self.wind_time_s) / WIND_VARIANCE_TIME_S)
            dev = wind_ned_mps - self.wind_mean_ned_mps
            self.wind_mean_ned_mps = self.wind_mean_ned_mps + a * dev
            self.wind_var_horiz_m2ps2 = (1 - a) * (self.wind_var_horiz_m2ps2 + a * float(dev[0] ** 2 + dev[1] ** 2))
            self.wind_var_vert_m2ps2 = (1 - a) * (self.wind_var_vert_m2ps2 + a * float(dev[2] ** 2))
        self.wind_ned_mps, self.wind_time_s = wind_ned_mps, t_s


def _vector(name, values, size, bound):
    return checked_vector(name, values, size, bound, TelemetryRejected)


def check_time(sim_time_s) -> float:
    t = float(sim_time_s)
    if not (math.isfinite(t) and 0.0 <= t <= MAX_SIM_TIME_S):
        raise TelemetryRejected(f"sim time {t!r} s outside [0, {MAX_SIM_TIME_S:g}]")
    return t


def check_pose(sim_time_s, position_ned_m, q_ned_frd, velocity_ned_mps, velocity_frd_mps, rates_frd_radps):
    """The checked odometry sample: (t, position, unit quaternion, velocity NED, velocity FRD, rates)."""
    t = check_time(sim_time_s)
    pos = _vector("position", position_ned_m, 3, MAX_DISTANCE_M)
    q = _vector("orientation", q_ned_frd, 4, QUATERNION_NORM[1])
    norm = float(np.linalg.norm(q))
    if not QUATERNION_NORM[0] <= norm <= QUATERNION_NORM[1]:
        raise TelemetryRejected(f"orientation quaternion of norm {norm:g} is not a rotation")
    vel_ned = _vector("velocity", velocity_ned_mps, 3, MAX_SPEED_MPS)
    vel_frd = _vector("velocity (body)", velocity_frd_mps, 3, MAX_SPEED_MPS)
    rates = _vector("angular rate", rates_frd_radps, 3, MAX_RATE_RADPS)
    return t, pos, q / norm, vel_ned, vel_frd, rates


def check_thrusters(thrust_n, tilt_rad):
    return (_vector("thruster effort", thrust_n, THRUSTER_COUNT, MAX_THRUST_N),
            _vector("thruster position", tilt_rad, THRUSTER_COUNT, 2 * math.pi))


def check_swing(swing_rad):
    return _vector("nacelle swing", swing_rad, SWING_ANGLES, math.pi)


def check_wind(wind_ned_mps):
    return _vector("wind", wind_ned_mps, 3, MAX_SPEED_MPS)


def check_tension(force_n) -> float:
    f = _vector("sling force", force_n, 3, MAX_TENSION_N)
    return float(np.linalg.norm(f))


# --- MAVLink fields ------------------------------------------------------------------------------------------
INT_RANGES = {"int8": (-2 ** 7, 2 ** 7 - 1), "uint8": (0, 2 ** 8 - 1), "int16": (-2 ** 15, 2 ** 15 - 1),
              "uint16": (0, 2 ** 16 - 1), "int32": (-2 ** 31, 2 ** 31 - 1), "uint32": (0, 2 ** 32 - 1),
              "uint64": (0, 2 ** 64 - 1)}
FLOAT32_MAX = 3.4028234663852886e38


def int_field(value, kind: str, invalid: int = 0) -> int:
    """``value`` rounded and clamped into a MAVLink integer field of ``kind`` ('int16', 'uint32', ...); a
    non-finite value becomes ``invalid`` (the field's "unknown" value where MAVLink defines one)."""
    low, high = INT_RANGES[kind]
    v = float(value)
    if not math.isfinite(v):
        return invalid
    return int(min(max(round(v), low), high))


def float_field(value) -> float:
    """A finite value for a MAVLink float field: clamped to float32's range; NaN (MAVLink's "unknown") kept."""
    v = float(value)
    if math.isnan(v):
        return v
    return min(max(v, -FLOAT32_MAX), FLOAT32_MAX)
