"""The wind the aerostat flies in (docs/model.md §19), without ROS: a mean wind over altitude, Dryden
turbulence and discrete "1 - cosine" gusts, each a replaceable piece, composed by :class:`WindField`.

Everything is in the earth frame (NED), m/s.  The kernel takes the wind as a per-step input: the mean
profile (a small table it interpolates at the hull's altitude every step) plus a time series of the
time-varying part (turbulence + gusts + an external override) at the step boundaries, linear over each step
(docs/model.md §19.5).

>>> field = WindField(mean=WindProfile.constant((0.0, -1.5, 0.0)),
...                   turbulence=DrydenTurbulence.for_severity("light", altitude_m=100.0, dt_s=0.01, seed=1))
>>> series = field.advance(100)        # (101, 3): now and the next 100 steps
"""

from __future__ import annotations

import math
import dataclasses
from dataclasses import dataclass, field
from typing import Optional, Sequence

import numpy as np
from numba import njit

FT_M = 0.3048
KNOT_MPS = 0.514444

# --- mean wind ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class WindProfile:
    """Mean wind over altitude, NED, m/s: rows (altitude_m, north, east, down), interpolated linearly and held
    constant beyond the first and last rows (§19.1).  One row is a constant wind."""

    altitude_m: tuple
    wind_ned_mps: tuple

    def __post_init__(self):
        alt = np.asarray(self.altitude_m, dtype=float).reshape(-1)
        wind = np.asarray(self.wind_ned_mps, dtype=float).reshape(-1, 3)
        if len(alt) == 0 or len(alt) != len(wind):
            raise ValueError(f"a wind profile needs as many altitudes as wind rows (>= 1), got {len(alt)} "
                             f"altitudes and {len(wind)} rows")
        if not (np.all(np.isfinite(alt)) and np.all(np.isfinite(wind))):
            raise ValueError("a wind profile must be finite")
        if np.any(np.diff(alt) <= 0):
            raise ValueError("wind profile altitudes must be strictly increasing")
        if np.any(np.abs(wind) > MAX_WIND_MPS):
            raise ValueError(f"wind profile components must be within +-{MAX_WIND_MPS:g} m/s")
        object.__setattr__(self, "altitude_m", tuple(alt.tolist()))
        object.__setattr__(self, "wind_ned_mps", tuple(map(tuple, wind.tolist())))
        table = np.column_stack([alt, wind])
        table.setflags(write=False)
        object.__setattr__(self, "_table", table)

    @classmethod
    def constant(cls, wind_ned_mps) -> "WindProfile":
        return cls((0.0,), (tuple(wind_ned_mps),))

    @classmethod
    def from_rows(cls, rows) -> "WindProfile":
        """From rows [altitude_m, north, east, down] (a YAML list of lists)."""
        rows = np.asarray(rows, dtype=float)
        if rows.ndim != 2 or rows.shape[1] != 4:
            raise ValueError(f"wind profile rows must be [altitude_m, north, east, down], got shape {rows.shape}")
        return cls(tuple(rows[:, 0]), tuple(map(tuple, rows[:, 1:])))

    @property
    def table(self) -> np.ndarray:
        """(k, 4) rows for the kernel: altitude_m, n, e, d (read-only, made once)."""
        return self._table

    def at(self, altitude_m: float) -> np.ndarray:
        return mean_wind_at(self.table, altitude_m)


def mean_wind_at(table, altitude_m):
    """The mean wind of profile rows (altitude_m, n, e, d) at an altitude, or (n, 3) at n altitudes: linear,
    held beyond the ends (the kernel's ``mean_wind`` does the same per step)."""
    out = np.stack([np.interp(altitude_m, table[:, 0], table[:, k]) for k in (1, 2, 3)], axis=-1)
    return np.asarray(out, dtype=float)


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
    u: (2 sigma^2 tau / pi) / (1 + (tau omega)^2);  v, w: (sigma^2 tau / pi)(1 + 3 (tau omega)^2) / (1 + (tau omega)^2)^2,
    tau = L / V."""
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


@njit(cache=True)
def _run_filters(state, phi, root, c, noise, axes, out):
    """out[k] = axes (C x_k) over the three axes' filters (padded to 3 states): the turbulence in the frame whose
    columns ``axes`` holds; x_{k+1} = Phi x_k + S nu_k."""
    n = out.shape[0]
    for k in range(n):
        out[k, 0] = out[k, 1] = out[k, 2] = 0.0
    for ax in range(3):
        x0, x1, x2 = state[ax, 0], state[ax, 1], state[ax, 2]
        f, r, cc = phi[ax], root[ax], c[ax]
        e0, e1, e2 = axes[0, ax], axes[1, ax], axes[2, ax]
        for k in range(n):
            y = cc[0] * x0 + cc[1] * x1 + cc[2] * x2
            out[k, 0] += e0 * y
            out[k, 1] += e1 * y
            out[k, 2] += e2 * y
            n0, n1, n2 = noise[k, ax, 0], noise[k, ax, 1], noise[k, ax, 2]
            y0 = f[0, 0] * x0 + f[0, 1] * x1 + f[0, 2] * x2 + r[0, 0] * n0 + r[0, 1] * n1 + r[0, 2] * n2
            y1 = f[1, 0] * x0 + f[1, 1] * x1 + f[1, 2] * x2 + r[1, 0] * n0 + r[1, 1] * n1 + r[1, 2] * n2
            y2 = f[2, 0] * x0 + f[2, 1] * x1 + f[2, 2] * x2 + r[2, 0] * n0 + r[2, 1] * n1 + r[2, 2] * n2
            x0, x1, x2 = y0, y1, y2
        state[ax, 0], state[ax, 1], state[ax, 2] = x0, x1, x2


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

    def advance(self, n: int, axes=None, out=None) -> np.ndarray:
        """(n, 3) turbulence at this step and the next n - 1, as (u, v, w), or in the frame whose columns are
        ``axes`` (the turbulence axes in NED); into ``out`` if given.  The state moves on n steps."""
        noise = self._rng.standard_normal((n, 3, MAX_FILTER_STATES))
        out = np.empty((n, 3)) if out is None else out
        _run_filters(self._state, self.phi, self.root, self.c, noise, np.eye(3) if axes is None else axes, out)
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


# --- discrete gust ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class OneMinusCosineGust:
    """The discrete gust of MIL-F-8785C 3.7.4 (§19.3): v(x) = (v_m / 2)(1 - cos(pi x / d_m)) over the gust
    length d_m, x = V_ref (t - start), along a direction in NED.  ``shape="full"`` rises over d_m and falls back
    over the next d_m (the full 1 - cosine); ``"ramp"`` rises and then holds v_m (the standard's step form)."""

    amplitude_mps: float
    length_m: float
    direction_ned: tuple = (1.0, 0.0, 0.0)
    start_time_s: float = 0.0
    speed_mps: float = 0.0          # the speed the gust passes at; 0: the field's reference speed (§19.3)
    shape: str = "full"

    def __post_init__(self):
        d = np.asarray(self.direction_ned, dtype=float).reshape(-1)
        if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d) < 1e-9:
            raise ValueError(f"gust direction must be a finite non-zero 3-vector (NED), got {self.direction_ned}")
        for name, value, low, high in (("amplitude_mps", self.amplitude_mps, -MAX_WIND_MPS, MAX_WIND_MPS),
                                       ("length_m", self.length_m, 1e-3, 1e5),
                                       ("start_time_s", self.start_time_s, 0.0, 1e9),
                                       ("speed_mps", self.speed_mps, 0.0, 1e3)):
            if not (math.isfinite(value) and low <= value <= high):
                raise ValueError(f"gust {name} must be in [{low:g}, {high:g}], got {value}")
        if self.shape not in ("full", "ramp"):
            raise ValueError(f"gust shape must be 'full' or 'ramp', got {self.shape!r}")
        object.__setattr__(self, "direction_ned", tuple((d / np.linalg.norm(d)).tolist()))

    @property
    def rise_time_s(self) -> float:
        return self.length_m / (self.speed_mps if self.speed_mps > 0 else REFERENCE_SPEED_FLOOR_MPS)

    def magnitude(self, t_s) -> np.ndarray:
        """The gust speed along its direction at time(s) t_s, m/s."""
        x = (np.asarray(t_s, dtype=float) - self.start_time_s) / self.rise_time_s    # x / d_m
        end = 2.0 if self.shape == "full" else 1.0
        v = 0.5 * self.amplitude_mps * (1.0 - np.cos(math.pi * np.clip(x, 0.0, end)))
        return v

    def velocity(self, t_s) -> np.ndarray:
        """(..., 3) NED gust velocity."""
        return self.magnitude(t_s)[..., None] * np.asarray(self.direction_ned)


# --- the field -------------------------------------------------------------------------------------------------


@dataclass
class WindField:
    """Mean profile + turbulence + gusts at the vehicle (§19.4).  The time-varying part is produced step by step
    with :meth:`advance`; the mean is interpolated at the hull's altitude by the kernel from :attr:`profile`."""

    mean: WindProfile = field(default_factory=lambda: WindProfile.constant((0.0, 0.0, 0.0)))
    turbulence: Optional[DrydenTurbulence] = None
    gusts: Sequence[OneMinusCosineGust] = ()
    t_s: float = 0.0
    dt_s: float = 0.01
    reference_speed_mps: float = REFERENCE_SPEED_FLOOR_MPS   # the frozen-field speed the pieces were made for

    def __post_init__(self):
        self.gusts = list(self.gusts)
        if self.turbulence is not None and abs(self.turbulence.dt_s - self.dt_s) > 1e-12:
            raise ValueError(f"turbulence step {self.turbulence.dt_s} s differs from the field's {self.dt_s} s")
        self._axes = turbulence_axes_to_ned(self.mean.at(self.mean.altitude_m[0]))
        self._next_turbulence = None

    @classmethod
    def constant(cls, wind_ned_mps=(0.0, 0.0, 0.0), dt_s: float = 0.01) -> "WindField":
        return cls(WindProfile.constant(wind_ned_mps), dt_s=dt_s)

    @property
    def steady(self) -> bool:
        """True when only the mean acts (the series is all zeros)."""
        return self.turbulence is None and not self.gusts

    @property
    def profile(self) -> np.ndarray:
        return self.mean.table

    def set_axes_from_mean(self, mean_ned_mps):
        """Align the turbulence axes with a mean wind (the one at the vehicle's altitude)."""
        self._axes = turbulence_axes_to_ned(mean_ned_mps)

    def advance(self, n: int) -> np.ndarray:
        """(n + 1, 3) NED time-varying wind at the current time and the next n steps; time moves on n steps (the
        last row is the first of the next call)."""
        out = np.empty((n + 1, 3))
        if self.turbulence is not None:
            out[0] = self.peek_turbulence()
            self.turbulence.advance(n, self._axes, out[1:])
            self._next_turbulence = out[n].copy()
        else:
            out[:] = 0.0
        if self.gusts:
            t = self.t_s + np.arange(n + 1) * self.dt_s
            for gust in self.gusts:
                out += gust.velocity(t)
        self.t_s += n * self.dt_s
        return out

    def peek_turbulence(self) -> np.ndarray:
        """The turbulence now (NED), without advancing."""
        if self._next_turbulence is None:
            self._next_turbulence = self.turbulence.advance(1, self._axes)[0]
        return self._next_turbulence

    def peek(self) -> np.ndarray:
        """The time-varying part now, without advancing."""
        out = np.zeros(3)
        if self.turbulence is not None:
            out += self.peek_turbulence()
        for gust in self.gusts:
            out += gust.velocity(self.t_s)
        return out

    def reset(self, t_s: float = 0.0):
        self.t_s = t_s
        self._next_turbulence = None
        if self.turbulence is not None:
            self.turbulence.reset()


# --- configuration ------------------------------------------------------------------------------------------

TURBULENCE_LEVELS = ("none",) + SEVERITIES + ("custom",)


@dataclass(frozen=True)
class WindConfig:
    """What a user sets (a YAML ``wind:`` section, node parameters, a study's options); :func:`build_wind_field`
    makes the field (§19.4).

    mean_ned_mps            constant mean wind, NED, m/s (used when no profile is given)
    profile_rows            rows (altitude_m, n, e, d) of a mean-wind profile, or () for the constant mean
    turbulence              none | light | moderate | severe (MIL-F-8785C at the vehicle's altitude) | custom
    sigma_mps, scale_m      (u, v, w) intensities and scale lengths for ``custom``
    seed                    turbulence seed
    reference_speed_floor_mps   the frozen-field reference speed is max(|horizontal mean wind|, this)
    averaging_length_m      turbulence averaged over this length (None: the hull diameter; 0: a point)
    gusts                   OneMinusCosineGust pieces (their speed_mps is replaced by the reference speed
                            when 0)
    """

    mean_ned_mps: tuple = (0.0, 0.0, 0.0)
    profile_rows: tuple = ()
    turbulence: str = "none"
    sigma_mps: tuple = (0.0, 0.0, 0.0)
    scale_m: tuple = (100.0, 100.0, 100.0)
    seed: int = 0
    reference_speed_floor_mps: float = REFERENCE_SPEED_FLOOR_MPS
    averaging_length_m: Optional[float] = None
    gusts: tuple = ()

    def __post_init__(self):
        mean = np.asarray(self.mean_ned_mps, dtype=float).reshape(-1)
        if mean.shape != (3,) or not np.all(np.isfinite(mean)) or np.any(np.abs(mean) > MAX_WIND_MPS):
            raise ValueError(f"mean wind must be 3 finite values within +-{MAX_WIND_MPS:g} m/s (NED), got "
                             f"{self.mean_ned_mps}")
        object.__setattr__(self, "mean_ned_mps", tuple(mean.tolist()))
        if self.profile_rows:
            WindProfile.from_rows(self.profile_rows)          # raises on a bad table
        if self.turbulence not in TURBULENCE_LEVELS:
            raise ValueError(f"turbulence must be one of {TURBULENCE_LEVELS}, got {self.turbulence!r}")
        if not (math.isfinite(self.reference_speed_floor_mps) and 0.01 <= self.reference_speed_floor_mps <= 100):
            raise ValueError(f"reference_speed_floor_mps must be in [0.01, 100] m/s, got "
                             f"{self.reference_speed_floor_mps}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or not (
                0 <= int(self.seed) < 2 ** 63):
            raise ValueError(f"seed must be an integer in [0, 2^63), got {self.seed!r}")
        if self.turbulence == "custom":
            DrydenTurbulence(self.sigma_mps, self.scale_m, 1.0, 0.01)           # raises on bad values
        if self.averaging_length_m is not None and not (
                isinstance(self.averaging_length_m, (int, float)) and math.isfinite(self.averaging_length_m)
                and 0 <= self.averaging_length_m <= 1e4):
            raise ValueError(f"averaging_length_m must be null or in [0, 1e4] m, got {self.averaging_length_m!r}")
        if not all(isinstance(g, OneMinusCosineGust) for g in self.gusts):
            raise ValueError("gusts must be OneMinusCosineGust pieces")

    @property
    def mean(self) -> WindProfile:
        if self.profile_rows:
            return WindProfile.from_rows(self.profile_rows)
        return WindProfile.constant(self.mean_ned_mps)

    @classmethod
    def from_dict(cls, d: dict) -> "WindConfig":
        """From a YAML ``wind:`` mapping; unknown keys are an error that names them."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise ValueError(f"unknown wind key(s) {unknown}; known: {sorted(known)}")
        try:
            d = dict(d)
            if "gusts" in d:
                d["gusts"] = tuple(g if isinstance(g, OneMinusCosineGust) else OneMinusCosineGust(**g)
                                   for g in d["gusts"])
            if "profile_rows" in d:
                d["profile_rows"] = tuple(tuple(float(v) for v in row) for row in d["profile_rows"])
            for key in ("mean_ned_mps", "sigma_mps", "scale_m"):
                if key in d:
                    d[key] = tuple(d[key])
            return cls(**d)
        except TypeError as exc:          # a wrong shape or type in the YAML: a ValueError naming it
            raise ValueError(f"wind: {exc}") from None


def reference_speed(mean_ned_mps, floor_mps: float) -> float:
    """V_ref = max(|horizontal mean wind|, floor) (§19.2)."""
    return max(math.hypot(float(mean_ned_mps[0]), float(mean_ned_mps[1])), floor_mps)


def build_wind_field(config: WindConfig, altitude_m: float, dt_s: float, hull_diameter_m: float,
                     t_s: float = 0.0) -> WindField:
    """The field a vehicle at ``altitude_m`` (above ground) flies in, stepped every dt_s from time t_s."""
    mean = config.mean
    mean_here = mean.at(altitude_m)
    v_ref = reference_speed(mean_here, config.reference_speed_floor_mps)
    length = hull_diameter_m if config.averaging_length_m is None else config.averaging_length_m
    turbulence = None
    if config.turbulence in SEVERITIES:
        turbulence = DrydenTurbulence.for_severity(config.turbulence, altitude_m, dt_s, int(config.seed), v_ref,
                                                   length)
    elif config.turbulence == "custom":
        turbulence = DrydenTurbulence(config.sigma_mps, config.scale_m, v_ref, dt_s, int(config.seed), length)
    gusts = [g if g.speed_mps > 0 else dataclasses.replace(g, speed_mps=v_ref) for g in config.gusts]
    field_ = WindField(mean, turbulence, gusts, t_s=t_s, dt_s=dt_s, reference_speed_mps=v_ref)
    field_.set_axes_from_mean(mean_here)
    return field_
