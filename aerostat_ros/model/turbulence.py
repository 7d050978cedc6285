"""Dryden turbulence of MIL-F-8785C (docs/model.md §19.2), without ROS: the intensities and scale lengths by
altitude and severity, the spectra, their shaping filters, exact discretisation and the hull's spatial averaging,
and ``DrydenTurbulence``, seeded and stepped on the numba kernel.  ``model/wind.py`` composes it with the mean wind
and the gusts."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np
from numba import njit

FT_M = 0.3048
KNOT_MPS = 0.514444
MAX_WIND_MPS = 100.0      # no component of any wind input beyond this (a stratospheric jet is ~60 m/s)

# --- Dryden turbulence (MIL-F-8785C) ------------------------------------------------------------------------

SEVERITIES = ("light", "moderate", "severe")
# Low altitude: wind speed at 20 ft, by severity (MIL-F-8785C 3.7.3.1)
W20_MPS = {"light": 15.0 * KNOT_MPS, "moderate": 30.0 * KNOT_MPS, "severe": 45.0 * KNOT_MPS}
# High altitude: probability of exceedance of each severity (MIL-F-8785C 3.7.2.1, Fig. 7)
SEVERITY_POE = {"light": 1e-2, "moderate": 1e-3, "severe": 1e-5}
# The probability-of-exceedance table (MIL-F-8785C Fig. 7 as JSBSim's FGWinds tabulates it): sigma in ft/s
# by altitude (ft, columns) for P = 2e-1, 1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6 (rows).
POE_ALTITUDES_FT = (500.0, 1750.0, 3750.0, 7500.0, 15000.0, 25000.0, 35000.0, 45000.0, 55000.0, 65000.0,
                    75000.0, 80000.0)
POE_PROBABILITIES = (2e-1, 1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6)
POE_SIGMA_FTPS = (
    (3.2, 2.2, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    (4.2, 3.6, 3.3, 1.6, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    (6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0),
    (8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0.0, 0.0, 0.0),
    (11.8, 13.0, 16.0, 15.1, 11.6, 9.7, 8.1, 8.2, 7.9, 4.9, 3.2, 2.1),
    (15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1),
    (18.7, 21.5, 28.4, 30.2, 30.7, 31.0, 25.2, 23.1, 17.5, 10.7, 8.4, 7.2),
)
LOW_ALTITUDE_FT = 1000.0
HIGH_ALTITUDE_FT = 2000.0
HIGH_ALTITUDE_SCALE_FT = 1750.0
MIN_ALTITUDE_FT = 10.0        # the low-altitude forms vanish at the ground; held at 10 ft below it (as JSBSim)
REFERENCE_SPEED_FLOOR_MPS = 1.0   # default floor of the frozen-field reference speed (§19.2)


def _low_altitude(h_ft: float, severity: str):
    """sigma (u, v, w) m/s and L (u, v, w) m below 1000 ft (MIL-F-8785C 3.7.3.1)."""
    h_ft = max(h_ft, MIN_ALTITUDE_FT)
    k = 0.177 + 0.000823 * h_ft
    sigma_w = 0.1 * W20_MPS[severity]
    sigma_u = sigma_w / k ** 0.4
    scale_w = h_ft * FT_M
    scale_u = h_ft / k ** 1.2 * FT_M
    return np.array([sigma_u, sigma_u, sigma_w]), np.array([scale_u, scale_u, scale_w])


def _high_altitude(h_ft: float, severity: str):
    """sigma (equal on all axes) from the exceedance table and L = 1750 ft above 2000 ft."""
    row = POE_PROBABILITIES.index(SEVERITY_POE[severity])
    sigma = float(np.interp(h_ft, POE_ALTITUDES_FT, POE_SIGMA_FTPS[row])) * FT_M
    return np.full(3, sigma), np.full(3, HIGH_ALTITUDE_SCALE_FT * FT_M)


def dryden_intensity_and_scale(altitude_m: float, severity: str):
    """(sigma_uvw m/s, L_uvw m) of MIL-F-8785C at an altitude above ground: the low-altitude forms below
    1000 ft, the exceedance table above 2000 ft, linear in between (§19.2)."""
    if severity not in SEVERITIES:
        raise ValueError(f"turbulence severity must be one of {SEVERITIES}, got {severity!r}")
    h_ft = altitude_m / FT_M
    if h_ft <= LOW_ALTITUDE_FT:
        return _low_altitude(h_ft, severity)
    if h_ft >= HIGH_ALTITUDE_FT:
        return _high_altitude(h_ft, severity)
    s_lo, l_lo = _low_altitude(LOW_ALTITUDE_FT, severity)
    s_hi, l_hi = _high_altitude(HIGH_ALTITUDE_FT, severity)
    f = (h_ft - LOW_ALTITUDE_FT) / (HIGH_ALTITUDE_FT - LOW_ALTITUDE_FT)
    return s_lo + f * (s_hi - s_lo), l_lo + f * (l_hi - l_lo)


def dryden_psd(omega_radps, sigma_mps: float, scale_m: float, speed_mps: float, axis: str):
    """The one-sided Dryden PSD Phi(omega), (m/s)^2 per rad/s, integral over omega >= 0 = sigma^2 (§19.2):
    u: (2 sigma^2 tau / pi) / (1 + (tau omega)^2);
    v, w: (sigma^2 tau / pi)(1 + 3 (tau omega)^2) / (1 + (tau omega)^2)^2, tau = L / V."""
    tau = scale_m / speed_mps
    x2 = (tau * np.asarray(omega_radps, dtype=float)) ** 2
    if axis == "u":
        return 2.0 * sigma_mps ** 2 * tau / math.pi / (1.0 + x2)
    return sigma_mps ** 2 * tau / math.pi * (1.0 + 3.0 * x2) / (1.0 + x2) ** 2


def shaping_filter(sigma_mps: float, scale_m: float, speed_mps: float, axis: str):
    """State space (A, B, C) of the Dryden shaping filter G(s) driven by unit white noise (two-sided PSD 1):
    G_u = sigma sqrt(2 tau) / (1 + tau s),  G_v,w = sigma sqrt(tau) (1 + sqrt(3) tau s) / (1 + tau s)^2, so that
    |G(i omega)|^2 = pi Phi(omega) (§19.2).  Strictly proper: the output has no direct noise feed-through."""
    tau = scale_m / speed_mps
    if axis == "u":
        return (np.array([[-1.0 / tau]]), np.array([[1.0]]), np.array([[sigma_mps * math.sqrt(2.0 * tau) / tau]]))
    # (1 + sqrt3 tau s) / (tau^2 (s + 1/tau)^2), controllable canonical form
    a1, a0 = 2.0 / tau, 1.0 / tau ** 2
    gain = sigma_mps * math.sqrt(tau) / tau ** 2
    return (np.array([[0.0, 1.0], [-a0, -a1]]), np.array([[0.0], [1.0]]),
            np.array([[gain, gain * math.sqrt(3.0) * tau]]))


def exact_discretization(a, b, dt_s: float):
    """(Phi, S) of dx = A x dt + B dW sampled every dt: Phi = e^{A dt}, S S^T = Qd = int_0^dt e^{As} B B^T e^{A^T s} ds
    (Van Loan's method), so the sampled process has exactly the continuous one's statistics (§19.2)."""
    from scipy.linalg import expm

    n = a.shape[0]
    m = np.zeros((2 * n, 2 * n))
    m[:n, :n] = -a
    m[:n, n:] = b @ b.T
    m[n:, n:] = a.T
    e = expm(m * dt_s)
    phi = e[n:, n:].T
    qd = phi @ e[:n, n:]
    return phi, psd_sqrt(qd)


def psd_sqrt(q) -> np.ndarray:
    """The symmetric square root S of a covariance (S S^T = q), robust where q is near singular."""
    vals, vecs = np.linalg.eigh(0.5 * (q + q.T))
    return (vecs * np.sqrt(np.clip(vals, 0.0, None))) @ vecs.T


def stationary_covariance(a, b):
    """P with A P + P A^T + B B^T = 0: the filter's state covariance in steady state."""
    from scipy.linalg import solve_continuous_lyapunov

    return solve_continuous_lyapunov(a, -b @ b.T)


def averaged_filter(a, b, c, averaging_time_s: float):
    """The shaping filter followed by 1 / (1 + T_b s): the turbulence averaged over the hull (§19.2).  T_b = 0
    returns the filter unchanged."""
    if averaging_time_s <= 0:
        return a, b, c
    n = a.shape[0]
    a2 = np.zeros((n + 1, n + 1))
    a2[:n, :n] = a
    a2[n, :n] = c[0] / averaging_time_s
    a2[n, n] = -1.0 / averaging_time_s
    b2 = np.vstack([b, [[0.0]]])
    c2 = np.zeros((1, n + 1))
    c2[0, n] = 1.0
    return a2, b2, c2


MAX_FILTER_STATES = 3


@njit(cache=True, inline="always")
def filter_output(state, c, axes, out):
    """out = axes (C x): the three axes' filters' outputs y = C x (padded to 3 states) in the frame whose columns
    ``axes`` holds (§19.2).  With ``filter_update``, the one Dryden step: the engine and the Gymnasium batch call
    both, output at a sample's state, then the update to the next."""
    out[0] = out[1] = out[2] = 0.0
    for ax in range(3):
        y = c[ax, 0] * state[ax, 0] + c[ax, 1] * state[ax, 1] + c[ax, 2] * state[ax, 2]
        out[0] += axes[0, ax] * y
        out[1] += axes[1, ax] * y
        out[2] += axes[2, ax] * y


@njit(cache=True, inline="always")
def filter_update(state, phi, root, ax, n0, n1, n2):
    """x <- Phi x + S nu for axis ``ax``'s filter (exact discretization, §19.2), nu = (n0, n1, n2) standard
    normals."""
    x0, x1, x2 = state[ax, 0], state[ax, 1], state[ax, 2]
    f, r = phi[ax], root[ax]
    state[ax, 0] = f[0, 0] * x0 + f[0, 1] * x1 + f[0, 2] * x2 + r[0, 0] * n0 + r[0, 1] * n1 + r[0, 2] * n2
    state[ax, 1] = f[1, 0] * x0 + f[1, 1] * x1 + f[1, 2] * x2 + r[1, 0] * n0 + r[1, 1] * n1 + r[1, 2] * n2
    state[ax, 2] = f[2, 0] * x0 + f[2, 1] * x1 + f[2, 2] * x2 + r[2, 0] * n0 + r[2, 1] * n1 + r[2, 2] * n2


@njit(cache=True)
def run_filters(state, phi, root, c, noise, axes, out):
    """out[k] = the turbulence at sample k (``filter_output``), then the state moves to sample k + 1 on noise[k]
    (``filter_update``): n samples from the current state."""
    for k in range(out.shape[0]):
        filter_output(state, c, axes, out[k])
        for ax in range(3):
            filter_update(state, phi, root, ax, noise[k, ax, 0], noise[k, ax, 1], noise[k, ax, 2])


@dataclass
class DrydenTurbulence:
    """Dryden turbulence (MIL-F-8785C) at one point, sampled every dt_s with exact discrete updates (§19.2).

    u is along the mean wind's horizontal direction (north when calm), v across it to the right, w down;
    ``speed_mps`` is the frozen-field reference speed; ``averaging_length_m`` (the hull diameter, or 0) low-passes
    the field with T_b = length / speed, the hull's average over its size.  Seeded: the same seed gives the same
    series however it is cut into calls of :meth:`advance`.
    """

    sigma_mps: tuple          # (sigma_u, sigma_v, sigma_w)
    scale_m: tuple            # (L_u, L_v, L_w)
    speed_mps: float
    dt_s: float
    seed: int = 0
    averaging_length_m: float = 0.0
    severity: Optional[str] = None
    altitude_m: Optional[float] = None

    def __post_init__(self):
        sig = np.asarray(self.sigma_mps, dtype=float).reshape(3)
        scl = np.asarray(self.scale_m, dtype=float).reshape(3)
        if not (np.all(np.isfinite(sig)) and np.all(sig >= 0) and np.all(sig <= MAX_WIND_MPS)):
            raise ValueError(f"turbulence intensities must be finite, in [0, {MAX_WIND_MPS:g}] m/s, got {sig}")
        if not (np.all(np.isfinite(scl)) and np.all(scl > 0) and np.all(scl <= 1e5)):
            raise ValueError(f"turbulence scale lengths must be finite, in (0, 1e5] m, got {scl}")
        if not (math.isfinite(self.speed_mps) and 0 < self.speed_mps <= 1e3):
            raise ValueError(f"turbulence reference speed must be in (0, 1000] m/s, got {self.speed_mps}")
        if not (math.isfinite(self.dt_s) and 0 < self.dt_s <= 10.0):
            raise ValueError(f"turbulence step must be in (0, 10] s, got {self.dt_s}")
        if not (math.isfinite(self.averaging_length_m) and 0 <= self.averaging_length_m <= 1e4):
            raise ValueError(f"turbulence averaging length must be in [0, 1e4] m, got {self.averaging_length_m}")
        self.sigma_mps, self.scale_m = tuple(sig.tolist()), tuple(scl.tolist())
        self.seed = int(self.seed)
        t_b = self.averaging_length_m / self.speed_mps
        self.phi = np.zeros((3, MAX_FILTER_STATES, MAX_FILTER_STATES))
        self.root = np.zeros_like(self.phi)
        self.c = np.zeros((3, MAX_FILTER_STATES))
        self._stationary = []
        for ax, name in enumerate("uvw"):
            a, b, c = averaged_filter(*shaping_filter(max(sig[ax], 1e-300), scl[ax], self.speed_mps, name), t_b)
            n = a.shape[0]
            phi, root = exact_discretization(a, b, self.dt_s)
            self.phi[ax, :n, :n], self.root[ax, :n, :n] = phi, root
            self.c[ax, :n] = c[0] if sig[ax] > 0 else 0.0
            self._stationary.append(psd_sqrt(stationary_covariance(a, b)))
        self.reset()

    @property
    def averaging_time_s(self) -> float:
        return self.averaging_length_m / self.speed_mps

    @classmethod
    def for_severity(cls, severity: str, altitude_m: float, dt_s: float, seed: int = 0,
                     speed_mps: float = REFERENCE_SPEED_FLOOR_MPS, averaging_length_m: float = 0.0):
        """The MIL-F-8785C intensities and scales of a severity at an altitude above ground."""
        sigma, scale = dryden_intensity_and_scale(altitude_m, severity)
        return cls(tuple(sigma), tuple(scale), speed_mps, dt_s, seed, averaging_length_m, severity, altitude_m)

    def reset(self, seed: Optional[int] = None):
        """Start again from the seed: the filter states drawn from their stationary distribution (no start-up
        transient), then the driving noise."""
        if seed is not None:
            self.seed = int(seed)
        self._rng = np.random.Generator(np.random.SFC64(self.seed))   # a third faster than PCG64 here
        self._state = np.zeros((3, MAX_FILTER_STATES))
        for ax in range(3):
            chol = self._stationary[ax]
            self._state[ax, : chol.shape[0]] = chol @ self._rng.standard_normal(chol.shape[0])

    def stationary_state(self, normals) -> np.ndarray:
        """(3, 3) filter states from 9 standard normals (3 per axis): a draw from their stationary distribution."""
        state = np.zeros((3, MAX_FILTER_STATES))
        nu = np.asarray(normals, dtype=float).reshape(3, MAX_FILTER_STATES)
        for ax in range(3):
            chol = self._stationary[ax]
            state[ax, : chol.shape[0]] = chol @ nu[ax, : chol.shape[0]]
        return state

    def advance(self, n: int, axes=None, out=None) -> np.ndarray:
        """(n, 3) turbulence at this step and the next n - 1, as (u, v, w), or in the frame whose columns are
        ``axes`` (the turbulence axes in NED); into ``out`` if given.  The state moves on n steps."""
        noise = self._rng.standard_normal((n, 3, MAX_FILTER_STATES))
        out = np.empty((n, 3)) if out is None else out
        run_filters(self._state, self.phi, self.root, self.c, noise, np.eye(3) if axes is None else axes, out)
        return out


def turbulence_axes_to_ned(mean_ned_mps) -> np.ndarray:
    """The matrix whose columns are the turbulence axes (u along the mean wind's horizontal direction, v to its
    right, w down) in NED; north/east/down when the horizontal mean wind is below 1 mm/s."""
    n, e = float(mean_ned_mps[0]), float(mean_ned_mps[1])
    speed = math.hypot(n, e)
    if speed < 1e-3:
        return np.eye(3)
    cu, su = n / speed, e / speed
    return np.array([[cu, -su, 0.0], [su, cu, 0.0], [0.0, 0.0, 1.0]])
