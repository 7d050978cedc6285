"""The inner loop's design (docs/model.md §20): LQR with integral action on the model's own linearization at
forward-flight trims, scheduled over the airspeed.

The hull is axisymmetric, so flight at speed V in any horizontal direction is the forward-flight trim seen in a
frame turned about the body's z axis (the "flow frame", x along the commanded velocity).  The design is made
once per speed for forward flight; the controller turns the state into the flow frame, applies the gain, and
turns the wrench back.  States: the reduced state of model.linear (everything but position and heading) plus
three integrals of the velocity error (u, v, w).  Inputs: the body wrench (X, Y, Z, L, M, N).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aerostat_ros.model.dynamics import Model, as_wrench
from aerostat_ros.model.linear import REDUCED_STATES, jacobian, trim_forward
from aerostat_ros.model.state import LX, LX_DOT, LY, LY_DOT, P, PHI, Q, R, THETA, U, V, W, WRENCH_SIZE, zero_state

INTEGRATED = (U, V, W)                 # the velocity errors the loop integrates
N_REDUCED = len(REDUCED_STATES)
N_AUG = N_REDUCED + len(INTEGRATED)


@dataclass(frozen=True)
class Weights:
    """Bryson's rule: each state and input weighted by 1 / (its acceptable excursion)^2 (units in the names)."""
    velocity_mps: float = 0.1          # u, v, w error
    attitude_rad: float = math.radians(2.0)
    rate_radps: float = math.radians(1.0)
    yaw_rate_radps: float = math.radians(2.0)
    swing_m: float = 0.05              # lx, ly
    swing_rate_mps: float = 0.05
    integral_m: float = 0.5            # integral of a velocity error (a position error's worth)
    force_n: float = 100.0             # X, Y, Z
    moment_nm: float = 300.0           # L, M, N

    def q_matrix(self) -> np.ndarray:
        scale = {U: self.velocity_mps, V: self.velocity_mps, W: self.velocity_mps, PHI: self.attitude_rad,
                 THETA: self.attitude_rad, P: self.rate_radps, Q: self.rate_radps, R: self.yaw_rate_radps,
                 LX: self.swing_m, LY: self.swing_m, LX_DOT: self.swing_rate_mps, LY_DOT: self.swing_rate_mps}
        diag = [1.0 / scale[i] ** 2 for i in REDUCED_STATES] + [1.0 / self.integral_m ** 2] * len(INTEGRATED)
        return np.diag(diag)

    def r_matrix(self) -> np.ndarray:
        return np.diag([1.0 / self.force_n ** 2] * 3 + [1.0 / self.moment_nm ** 2] * 3)


def input_matrix(model: Model, x, tau, step_n: float = 1e-3) -> np.ndarray:
    """d x_dot / d tau over the reduced states (central differences; the dynamics are affine in tau)."""
    x, tau = np.asarray(x, dtype=float), as_wrench(tau)
    idx = list(REDUCED_STATES)
    b = np.empty((N_REDUCED, WRENCH_SIZE))
    for k in range(WRENCH_SIZE):
        tp, tm = tau.copy(), tau.copy()
        tp[k] += step_n
        tm[k] -= step_n
        b[:, k] = (model.derivative(x, tp)[idx] - model.derivative(x, tm)[idx]) / (2 * step_n)
    return b


def augmented(model: Model, x, tau):
    """(A, B) of the reduced state plus the velocity-error integrals: d/dt int e = x[INTEGRATED] - target."""
    a, b = jacobian(model, x, tau), input_matrix(model, x, tau)
    aa = np.zeros((N_AUG, N_AUG))
    aa[:N_REDUCED, :N_REDUCED] = a
    for k, i in enumerate(INTEGRATED):
        aa[N_REDUCED + k, REDUCED_STATES.index(i)] = 1.0
    bb = np.zeros((N_AUG, WRENCH_SIZE))
    bb[:N_REDUCED] = b
    return aa, bb


def lqr(a, b, q, r) -> np.ndarray:
    """K of u = -K x minimising the integral of x'Qx + u'Ru (the continuous algebraic Riccati equation)."""
    from scipy.linalg import solve_continuous_are

    p = solve_continuous_are(a, b, q, r)
    return np.linalg.solve(r, b.T @ p)


@dataclass(frozen=True)
class TrimPoint:
    """Steady forward flight at an airspeed: the state and the wrench that holds it (hover at 0)."""
    speed_mps: float
    state: np.ndarray
    wrench: np.ndarray


def trim_at_speed(model: Model, speed_mps: float) -> TrimPoint:
    """The forward-flight trim whose airspeed is speed_mps (the thrust found by a 1-D root search)."""
    if speed_mps <= 1e-6:
        return TrimPoint(0.0, zero_state(), np.zeros(WRENCH_SIZE))
    from scipy.optimize import brentq

    high = 1.0
    while trim_forward(model, high).speed_mps < speed_mps:
        high *= 2.0
        if high > 1e6:
            raise ValueError(f"no trim reaches {speed_mps} m/s")
    thrust = brentq(lambda t: trim_forward(model, t).speed_mps - speed_mps, 0.0, high, xtol=1e-9)
    t = trim_forward(model, thrust)
    return TrimPoint(speed_mps, t.state.copy(), t.wrench.copy())


@dataclass(frozen=True)
class GainSchedule:
    """LQR gains and trims at a grid of forward airspeeds, interpolated linearly between them."""
    speeds_mps: np.ndarray           # (k,)
    gains: np.ndarray                # (k, 6, N_AUG)
    trim_states: np.ndarray          # (k, 16)
    trim_wrenches: np.ndarray        # (k, 6)

    def at(self, speed_mps: float):
        """(K, trim state, trim wrench) at an airspeed (held beyond the grid)."""
        s = self.speeds_mps
        if len(s) == 1:
            return self.gains[0], self.trim_states[0], self.trim_wrenches[0]
        v = min(max(speed_mps, s[0]), s[-1])
        i = int(np.clip(np.searchsorted(s, v) - 1, 0, len(s) - 2))
        f = (v - s[i]) / (s[i + 1] - s[i])
        return tuple((1 - f) * a[i] + f * a[i + 1] for a in (self.gains, self.trim_states, self.trim_wrenches))


def design(model: Model, speeds_mps, weights: Weights = Weights()) -> GainSchedule:
    """The gain schedule over the given airspeeds."""
    speeds = np.asarray(sorted(float(v) for v in speeds_mps))
    gains, states, wrenches = [], [], []
    q, r = weights.q_matrix(), weights.r_matrix()
    for v in speeds:
        t = trim_at_speed(model, v)
        a, b = augmented(model, t.state, t.wrench)
        gains.append(lqr(a, b, q, r))
        states.append(t.state)
        wrenches.append(t.wrench)
    return GainSchedule(speeds, np.array(gains), np.array(states), np.array(wrenches))


def closed_loop_matrix(model: Model, trim: TrimPoint, gain: np.ndarray) -> np.ndarray:
    """A - B K of the augmented system at a trim."""
    a, b = augmented(model, trim.state, trim.wrench)
    return a - b @ gain


def max_forward_speed(model: Model, max_forward_force_n: float) -> float:
    """The trim airspeed at the largest forward force the thrusters can give."""
    return trim_forward(model, max_forward_force_n).speed_mps

