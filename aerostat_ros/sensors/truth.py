"""What the sensors measure, from the model's state and its derivative (docs/sensors.md §2): the motion of a
point fixed to the hull (a mount, given in the body frame, FRD), the specific force there, and the rotation.  Pure
helpers, each with its formula; the model's frames (NED earth, FRD body) throughout."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aerostat_ros.model.dynamics import rotation_body_to_earth
from aerostat_ros.model.state import PHI, POSITION, PSI, RATES, THETA, VELOCITY

from .kernels import point_acceleration


@dataclass(frozen=True)
class Truth:
    """The hull's true motion at one instant (NED earth, FRD body)."""
    t_s: float
    position_ned_m: np.ndarray
    rotation: np.ndarray             # R, body (FRD) to earth (NED)
    velocity_frd_mps: np.ndarray     # hull-centre velocity in B
    rates_frd_radps: np.ndarray      # omega in B
    accel_frd_mps2: np.ndarray       # d(v)/dt in B (the state's derivative, not the inertial acceleration)
    angular_accel_frd_radps2: np.ndarray
    altitude_origin_m: float         # altitude above mean sea level of the NED origin
    gravity_mps2: float

    @classmethod
    def of_state(cls, t_s, x, x_dot, altitude_origin_m: float, gravity_mps2: float) -> "Truth":
        """The truth of a state and its derivative (views into them: read it before they change)."""
        return cls(t_s, x[POSITION], rotation_body_to_earth(x[PHI], x[THETA], x[PSI]), x[VELOCITY], x[RATES],
                   x_dot[VELOCITY], x_dot[RATES], altitude_origin_m, gravity_mps2)


def cross(a, b) -> np.ndarray:
    """a x b of two 3-vectors (np.cross costs ~30 us a call on arrays this small)."""
    a0, a1, a2 = a[0], a[1], a[2]
    b0, b1, b2 = b[0], b[1], b[2]
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def point_position_ned(truth: Truth, r_frd) -> np.ndarray:
    """p_P = p + R r: where a point r of the body is."""
    return truth.position_ned_m + truth.rotation @ np.asarray(r_frd, float)


def point_velocity_ned(truth: Truth, r_frd) -> np.ndarray:
    """v_P = R (v + omega x r): its velocity over the earth."""
    return truth.rotation @ (truth.velocity_frd_mps + cross(truth.rates_frd_radps, r_frd))


def point_acceleration_frd(truth: Truth, r_frd) -> np.ndarray:
    """a_P in B: dv/dt + omega x v (the hull centre's inertial acceleration) + omega_dot x r + omega x (omega x r)
    (the lever arm's tangential and centripetal terms); compiled (sensors/kernels.py), as the IMU calls it every
    sample."""
    out = np.empty(3)
    point_acceleration(truth.velocity_frd_mps, truth.rates_frd_radps, truth.accel_frd_mps2,
                       truth.angular_accel_frd_radps2, np.asarray(r_frd, float), out)
    return out


def specific_force_frd(truth: Truth, r_frd) -> np.ndarray:
    """f = a_P - R^T g, g = (0, 0, g) in NED: what an accelerometer reads (-g along z, i.e. up, when still and
    level)."""
    return point_acceleration_frd(truth, r_frd) - truth.rotation.T @ np.array([0.0, 0.0, truth.gravity_mps2])


def point_altitude_m(truth: Truth, r_frd) -> float:
    """Altitude above mean sea level of a point of the body: h_0 - z_P."""
    return truth.altitude_origin_m - float(point_position_ned(truth, r_frd)[2])
