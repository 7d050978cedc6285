"""The model as a Python object: one parameter set, packed once, over the compiled kernel.

>>> m = Model()                       # demo_15m
>>> xd = m.derivative(zero_state())   # rest is an equilibrium (docs/model.md §15 C12)
"""

import math

import numpy as np

from . import kernel
from .errors import FAULTS, NonFiniteInputError, NonFiniteStateError
from .params import AerostatParams
from .wind import WindProfile
from .state import (AUX_LZ, AUX_NAMES, AUX_SIZE, AUX_TENSION, LX, LX_DOT, LY, LY_DOT, P, PHI, PSI, Q, R, STATE_NAMES,
                    STATE_SIZE,
                    THETA, U, V, W, WRENCH_NAMES, WRENCH_SIZE, Z_D)


def pack(params: AerostatParams) -> np.ndarray:
    """The kernel's parameter vector: each element from its source in kernel.py's one list (``_packed``)."""
    return np.array([float(source(params)) for source in kernel.PACKED_SOURCES])


def as_wrench(tau) -> np.ndarray:
    """A 6-element body wrench [X, Y, Z, L, M, N] (FRD) from None (zero) or any 6-sequence."""
    if tau is None:
        return np.zeros(WRENCH_SIZE)
    w = np.asarray(tau, dtype=float).reshape(-1)
    if w.shape != (WRENCH_SIZE,):
        raise ValueError(f"a body wrench has {WRENCH_SIZE} elements {WRENCH_NAMES}, got {w.size}")
    return w


def as_state(x) -> np.ndarray:
    s = np.asarray(x, dtype=float).reshape(-1)
    if s.shape != (STATE_SIZE,):
        raise ValueError(f"a state has {STATE_SIZE} elements, got {s.size}")
    return s


class Model:
    """The double-body aerostat model for one parameter set."""

    def __init__(self, params: AerostatParams = None):
        self.params = params if params is not None else AerostatParams()
        self.packed = pack(self.params)
        self.steady_profile = WindProfile.constant(self.params.wind_ned_mps).table   # the file's constant wind
        self.spline = self.params.derived.spline
        self._xd = np.empty(STATE_SIZE)
        self._aux = np.empty(AUX_SIZE)
        self._work = np.empty((5, STATE_SIZE))

    # --- evaluation -----------------------------------------------------------------------------------
    def derivative(self, x, tau=None, t: float = 0.0) -> np.ndarray:
        """x_dot; raises a ModelFault subclass on a fault."""
        x, tau = as_state(x), as_wrench(tau)
        xd = np.empty(STATE_SIZE)
        st = kernel.evaluate(x, tau, self.packed, self.spline, xd, self._aux)
        if st != kernel.OK:
            self.raise_fault(st, t, x, tau, self._aux)
        return xd

    def outputs(self, x, tau=None, t: float = 0.0) -> dict:
        """Named auxiliary outputs (tension, lz, incidence, airspeed, aero and sling wrenches)."""
        x, tau = as_state(x), as_wrench(tau)
        aux = np.empty(AUX_SIZE)
        st = kernel.evaluate(x, tau, self.packed, self.spline, self._xd, aux)
        if st != kernel.OK:
            self.raise_fault(st, t, x, tau, aux)
        return dict(zip(AUX_NAMES, aux.tolist()))

    def step(self, x, tau, dt: float, t: float = 0.0) -> np.ndarray:
        """One RK4 step (tau held); returns the new state, or raises and leaves nothing changed."""
        x, tau = as_state(x), as_wrench(tau)
        out = np.empty(STATE_SIZE)
        st = kernel.rk4_step(x, tau, self.packed, self.spline, dt, out, self._aux, self._work)
        if st != kernel.OK:
            self.raise_fault(st, t, x, tau, self._aux)
        return out

    def set_wind(self, wind_ned_mps, accel_ned_mps2=(0.0, 0.0, 0.0)):
        """The wind that derivative/outputs/step see (NED, m/s; its acceleration, m/s^2)."""
        self.packed[kernel.P_WIND_N:kernel.P_WIND_D + 1] = wind_ned_mps
        self.packed[kernel.P_WIND_AN:kernel.P_WIND_AD + 1] = accel_ned_mps2

    @property
    def wind_ned_mps(self) -> np.ndarray:
        """The wind the model holds now (the last step's, after step_in_place)."""
        return self.packed[kernel.P_WIND_N:kernel.P_WIND_D + 1].copy()

    def step_in_place(self, x: np.ndarray, tau: np.ndarray, dt: float, n_steps: int = 1, t: float = 0.0,
                      wind_series: np.ndarray = None, profile: np.ndarray = None) -> int:
        """Advance ``x`` (float64, 16) in place by n_steps; on a fault, raises with x at the last good step.

        The wind: the mean ``profile`` (rows altitude_m, n, e, d; default the parameter file's constant wind)
        at the hull's altitude plus ``wind_series`` (n_steps + 1 rows, NED; default zero), docs/model.md §19.5.
        """
        if wind_series is None:
            wind_series = np.zeros((n_steps + 1, 3))
        if profile is None:
            profile = self.steady_profile
        st, done = kernel.rk4_steps(x, tau, self.packed, self.spline, dt, n_steps, self._aux, wind_series,
                                    profile)
        if st != kernel.OK:
            self.raise_fault(st, t + done * dt, x, tau, self._aux)
        return done

    # --- faults ---------------------------------------------------------------------------------------
    def raise_fault(self, status, t, x, tau, aux):
        cls = FAULTS[status]
        if cls is NonFiniteInputError:
            bad = [n for n, v in zip(WRENCH_NAMES, tau) if not math.isfinite(v)]
            cause = f"body wrench element(s) {', '.join(bad)} not finite"
        elif cls is NonFiniteStateError:
            bad = [n for n, v in zip(STATE_NAMES, x) if not math.isfinite(v)]
            cause = (f"state element(s) {', '.join(bad)} not finite" if bad
                     else "the integration step produced a non-finite state (it diverged)")
        elif status == kernel.FAULT_SLACK_CABLE:
            cause = (f"sling tension {aux[AUX_TENSION]:.4g} N <= min_tension_n = {self.params.min_tension_n} N "
                     "(slack cable)")
        else:
            l = self.params.sling_length_m
            cause = (f"sling near horizontal in the body frame: lz = {aux[AUX_LZ]:.4g} m <= "
                     f"{self.params.min_sling_lz_ratio} * l = {self.params.min_sling_lz_ratio * l:.4g} m "
                     f"(lx = {x[LX]:.4g} m, ly = {x[LY]:.4g} m)")
        raise cls(t, cause)

    # --- invariants -----------------------------------------------------------------------------------
    def energy(self, x) -> float:
        """Total mechanical energy of docs/model.md §13 (conserved when every dissipation and input is off), J."""
        x = as_state(x)
        p, d = self.params, self.params.derived
        m_b, m_l = d.main_body_mass_kg, p.nacelle_mass_kg
        ixx, iyy, izz = d.inertia_kgm2
        vel = x[[U, V, W]]
        om = x[[P, Q, R]]
        lx, ly, lxd, lyd = x[LX], x[LY], x[LX_DOT], x[LY_DOT]
        lz = math.sqrt(p.sling_length_m ** 2 - lx * lx - ly * ly)
        lzd = -(lx * lxd + ly * lyd) / lz
        r_l = np.array([lx, ly, d.suspension_point_m[2] + lz])
        v_l = vel + np.cross(om, r_l) + np.array([lxd, lyd, lzd])
        rot = rotation_body_to_earth(x[PHI], x[THETA], x[PSI])
        z_l = x[Z_D] + (rot @ r_l)[2]
        kinetic = (0.5 * m_b * vel @ vel + 0.5 * (ixx * om[0] ** 2 + iyy * om[1] ** 2 + izz * om[2] ** 2)
                   + 0.5 * (d.m11_kg * (vel[0] ** 2 + vel[1] ** 2) + d.m33_kg * vel[2] ** 2)
                   + 0.5 * d.m44_kgm2 * (om[0] ** 2 + om[1] ** 2) + 0.5 * m_l * v_l @ v_l)
        g = p.gravity_mps2
        potential = -(m_b - d.density_kgpm3 * d.volume_m3) * g * x[Z_D] - m_l * g * z_l
        return kinetic + potential


def rotation_body_to_earth(phi, theta, psi) -> np.ndarray:
    """R = Rz(psi) Ry(theta) Rx(phi), FRD body to NED earth (docs/model.md §4)."""
    cph, sph, cth, sth, cps, sps = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                                    math.cos(psi), math.sin(psi))
    return np.array([
        [cps * cth, cps * sth * sph - sps * cph, cps * sth * cph + sps * sph],
        [sps * cth, sps * sth * sph + cps * cph, sps * sth * cph - cps * sph],
        [-sth, cth * sph, cth * cph],
    ])

