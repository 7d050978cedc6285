"""Thruster geometry (docs/model.md §9): four tilting thrusters on the hull's equator.

Thruster i sits at r_i = rT e_ri (azimuth 0, 90, 180, 270 deg for i = 1..4: front, right, rear, left) and
turns about its outward radial axis e_ri; delta_i = 0 points the thrust along -z_B (up).
"""

import math

import numpy as np
from numba import njit

from .state import TAU_L, TAU_M, TAU_N, TAU_X, TAU_Y, TAU_Z, WRENCH_SIZE

THRUSTER_COUNT = 4
THRUSTER_NAMES = tuple(f"thruster_{i}" for i in range(1, THRUSTER_COUNT + 1))   # T1..T4, as joints are named
TILT_RANGE_RAD = (-math.pi, math.pi)      # a tilt command: the angle about the radial axis, one turn
AZIMUTHS_RAD = np.radians([0.0, 90.0, 180.0, 270.0])


def _unit_vectors():
    c, s = np.round(np.cos(AZIMUTHS_RAD), 15), np.round(np.sin(AZIMUTHS_RAD), 15)
    e_r = np.stack([c, s, np.zeros(4)], axis=1)      # outward radial
    e_t = np.stack([-s, c, np.zeros(4)], axis=1)     # tangential
    return e_r, e_t


E_RADIAL, E_TANGENTIAL = _unit_vectors()
E_Z = np.array([0.0, 0.0, 1.0])


def thruster_positions_m(arm_m: float) -> np.ndarray:
    """r_i = rT e_ri, 4x3: each thruster's place on the hull's equator in the body frame (FRD), m (§9)."""
    return arm_m * E_RADIAL


def thrust_matrix(tilt_rad, arm_m):
    """h(delta), 6x4: tau_T = h(delta) f (docs/model.md §9.1, paper Eqs. (14)-(15))."""
    delta = np.asarray(tilt_rad, dtype=float)
    if delta.shape != (THRUSTER_COUNT,):
        raise ValueError(f"tilt_rad must have {THRUSTER_COUNT} elements, got shape {delta.shape}")
    h = np.empty((WRENCH_SIZE, THRUSTER_COUNT))
    for i in range(THRUSTER_COUNT):
        d = -np.cos(delta[i]) * E_Z + np.sin(delta[i]) * E_TANGENTIAL[i]    # unit thrust direction
        h[:3, i] = d
        h[3:, i] = np.cross(arm_m * E_RADIAL[i], d)                          # r_i x d_i
    return h


def wrench_from_thrusters(thrust_n, tilt_rad, arm_m):
    """Body wrench [X, Y, Z, L, M, N] (FRD, N and N m) of thrusts f_i at tilts delta_i: h(delta) f, written
    out column by column (docs/model.md §9.1 table) because the sim calls it every physics step."""
    f = np.asarray(thrust_n, dtype=float)
    delta = np.asarray(tilt_rad, dtype=float)
    if f.shape != (THRUSTER_COUNT,) or delta.shape != (THRUSTER_COUNT,):
        raise ValueError(f"thrust_n and tilt_rad must have {THRUSTER_COUNT} elements, got {f.shape}, {delta.shape}")
    out = np.empty(WRENCH_SIZE)
    thruster_wrench(np.ascontiguousarray(f), np.ascontiguousarray(delta), float(arm_m), out)
    return out


@njit(cache=True)
def thruster_wrench(thrust_n, tilt_rad, arm_m, out):
    """wrench_from_thrusters into ``out``, compiled (the allocator and the Gymnasium batch call it per step):
    with fc_i = f_i cos delta_i, fs_i = f_i sin delta_i (§9.1 table),
    X = fs4 - fs2, Y = fs1 - fs3, Z = -(fc1 + fc2 + fc3 + fc4), L = rT (fc4 - fc2), M = rT (fc1 - fc3),
    N = rT (fs1 + fs2 + fs3 + fs4)."""
    cos_t, sin_t = np.empty(THRUSTER_COUNT), np.empty(THRUSTER_COUNT)
    for i in range(THRUSTER_COUNT):
        cos_t[i], sin_t[i] = math.cos(tilt_rad[i]), math.sin(tilt_rad[i])
    thruster_wrench_cs(thrust_n, cos_t, sin_t, arm_m, out)


@njit(cache=True, inline="always")
def thruster_wrench_cs(thrust_n, cos_tilt, sin_tilt, arm_m, out):
    """thruster_wrench from the tilts' cosines and sines (a caller whose tilts rarely move keeps them)."""
    fc0, fc1 = thrust_n[0] * cos_tilt[0], thrust_n[1] * cos_tilt[1]
    fc2, fc3 = thrust_n[2] * cos_tilt[2], thrust_n[3] * cos_tilt[3]
    fs0, fs1 = thrust_n[0] * sin_tilt[0], thrust_n[1] * sin_tilt[1]
    fs2, fs3 = thrust_n[2] * sin_tilt[2], thrust_n[3] * sin_tilt[3]
    out[TAU_X] = fs3 - fs1                        # X: side thrusters T2, T4 tilted
    out[TAU_Y] = fs0 - fs2                        # Y: front and rear T1, T3 tilted
    out[TAU_Z] = -(fc0 + fc1 + fc2 + fc3)         # Z: all four, up when delta = 0
    out[TAU_L] = arm_m * (fc3 - fc1)              # L: T4 - T2 vertical
    out[TAU_M] = arm_m * (fc0 - fc2)              # M: T1 - T3 vertical
    out[TAU_N] = arm_m * (fs0 + fs1 + fs2 + fs3)  # N: tangential components


def extended_thrust_matrix(arm_m):
    """The constant 6x8 B of the extended-thrust formulation (docs/model.md §9.2): tau_T = B u_e,
    u_e = [f1z, f1t, f2z, f2t, f3z, f3t, f4z, f4t], f_iz = f_i cos delta_i (along -z), f_it = f_i sin delta_i."""
    b = np.empty((WRENCH_SIZE, 2 * THRUSTER_COUNT))
    for i in range(THRUSTER_COUNT):
        r = arm_m * E_RADIAL[i]
        b[:3, 2 * i] = -E_Z
        b[3:, 2 * i] = np.cross(r, -E_Z)
        b[:3, 2 * i + 1] = E_TANGENTIAL[i]
        b[3:, 2 * i + 1] = np.cross(r, E_TANGENTIAL[i])
    return b


def split_components(thrust_n, tilt_rad):
    """u_e from (f_i, delta_i): interleaved [f_iz, f_it]."""
    f = np.asarray(thrust_n, dtype=float)
    delta = np.asarray(tilt_rad, dtype=float)
    u = np.empty(2 * THRUSTER_COUNT)
    u[0::2] = f * np.cos(delta)
    u[1::2] = f * np.sin(delta)
    return u


@njit(cache=True)
def commands_from_components(u, previous_tilt, thrust_max_n, zero_thrust_n, thrust_out, tilt_out):
    """(f_i, delta_i) from u_e (docs/model.md §9.2): f = |(f_iz, f_it)|, delta = atan2(f_it, f_iz); where f_i is at
    most zero_thrust_n the thrust is exactly zero and the previous tilt is kept, and rounding above f_max is
    clipped.  The one conversion: both allocators and the Gymnasium batch call it."""
    for i in range(THRUSTER_COUNT):
        f = math.hypot(u[2 * i], u[2 * i + 1])
        if f <= zero_thrust_n:
            thrust_out[i], tilt_out[i] = 0.0, previous_tilt[i]
        else:
            thrust_out[i], tilt_out[i] = min(f, thrust_max_n), math.atan2(u[2 * i + 1], u[2 * i])


def join_components(u_e, previous_tilt_rad=None, zero_thrust_n=1e-9, thrust_max_n=math.inf):
    """(f_i, delta_i) from u_e, arrays (``commands_from_components``; no previous tilt: 0 where f_i is zero)."""
    u = np.ascontiguousarray(u_e, dtype=float).reshape(2 * THRUSTER_COUNT)
    previous = np.zeros(THRUSTER_COUNT) if previous_tilt_rad is None else np.asarray(previous_tilt_rad, float)
    thrust, tilt = np.empty(THRUSTER_COUNT), np.empty(THRUSTER_COUNT)
    commands_from_components(u, np.ascontiguousarray(previous, dtype=float).reshape(THRUSTER_COUNT),
                             float(thrust_max_n), float(zero_thrust_n), thrust, tilt)
    return thrust, tilt
