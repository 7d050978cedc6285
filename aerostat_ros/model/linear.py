"""Linear analysis: trim in steady straight forward flight, a numerical Jacobian, and named modes.

The trim holds a constant forward thrust X_T and finds (u, w, theta, lx) with every acceleration zero
(u_dot = w_dot = q_dot = lx_ddot = 0, q = 0, lx_dot = 0).  With buoyancy equal to weight there is no free
control to hold altitude, so the flight path angle comes out of the balance; it is tiny (the trim reports
the climb rate).  Position and heading do not enter the windless dynamics and are left out of the Jacobian.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .dynamics import Model, as_wrench
from .state import IGNORABLE_STATES, LX, LX_DOT, LY, LY_DOT, P, PHI, Q, R, STATE_SIZE, THETA, U, V, W, Z_D

REDUCED_STATES = tuple(i for i in range(STATE_SIZE) if i not in IGNORABLE_STATES)


@dataclass(frozen=True)
class Trim:
    """A forward-flight trim: the thrust held, the state and wrench, its speed, pitch and climb rate."""
    thrust_x_n: float
    state: np.ndarray        # 16-element trim state
    wrench: np.ndarray       # the body wrench held
    speed_mps: float
    pitch_rad: float
    climb_rate_mps: float    # -z_dot at trim (tiny)
    residual: float          # max |acceleration| left by the solver


def trim_forward(model: Model, thrust_x_n: float) -> Trim:
    """Steady straight forward flight under a forward thrust X_T (N)."""
    from scipy.optimize import root

    tau = as_wrench([thrust_x_n, 0.0, 0.0, 0.0, 0.0, 0.0])
    p, d = model.params, model.params.derived
    drag_area = d.s_ref_m2 * p.drag_coefficient_cd0 + d.nacelle_area_m2 * p.nacelle_drag_coefficient
    u_guess = math.copysign(math.sqrt(2.0 * abs(thrust_x_n) / (d.density_kgpm3 * drag_area)), thrust_x_n) \
        if drag_area > 0 else 0.0
    unknowns = (U, W, THETA, LX)

    def state_of(z):
        x = np.zeros(STATE_SIZE)
        x[list(unknowns)] = z
        return x

    def residual(z):
        xd = model.derivative(state_of(z), tau)
        return xd[[U, W, Q, LX_DOT]]

    sol = root(residual, np.array([u_guess, 0.0, 0.0, 0.0]), method="hybr", tol=1e-14)
    x = state_of(sol.x)
    res = float(np.max(np.abs(residual(sol.x))))
    if not sol.success and res > 1e-8:
        raise RuntimeError(f"trim at X_T = {thrust_x_n} N did not converge: {sol.message} (residual {res:.3g})")
    xd = model.derivative(x, tau)
    return Trim(thrust_x_n, x, tau, float(np.hypot(x[U], x[W])), float(x[THETA]), float(-xd[Z_D]), res)


def jacobian(model: Model, x, tau=None, states=REDUCED_STATES, step=1e-6) -> np.ndarray:
    """d x_dot / d x over the given state indices (central differences)."""
    x = np.asarray(x, dtype=float)
    tau = as_wrench(tau)
    idx = list(states)
    a = np.empty((len(idx), len(idx)))
    for col, i in enumerate(idx):
        h = step * max(1.0, abs(x[i]))
        xp, xm = x.copy(), x.copy()
        xp[i] += h
        xm[i] -= h
        a[:, col] = (model.derivative(xp, tau)[idx] - model.derivative(xm, tau)[idx]) / (2.0 * h)
    return a


@dataclass(frozen=True)
class Mode:
    """One eigenmode of the linearization, named, with its period, damping and time constant."""
    eigenvalue: complex
    name: str
    plane: str                  # "longitudinal" or "lateral"
    period_s: float             # inf for a real mode
    damping_ratio: float        # -Re / |lambda|
    time_constant_s: float      # -1/Re (negative: growing)
    participation: dict         # participation factors summed by motion (surge, pitch, swing_x, ...)

    @property
    def stable(self) -> bool:
        return self.eigenvalue.real < 0.0


# Groups of the reduced state, by the motion they describe (for naming modes).
_MOTION = {
    "surge": (U,), "sway": (V,), "heave": (W,), "roll": (PHI, P), "pitch": (THETA, Q), "yaw": (R,),
    "swing_x": (LX, LX_DOT), "swing_y": (LY, LY_DOT),
}
_LONGITUDINAL_MOTIONS = ("surge", "heave", "pitch", "swing_x")


def _name(lam: complex, share: dict, plane: str) -> str:
    oscillatory = abs(lam.imag) > 1e-9
    swing = share["swing_x"] + share["swing_y"]
    if oscillatory:
        hull_axis = "pitch" if plane == "longitudinal" else "roll"
        if swing > share[hull_axis]:
            return "nacelle short-period " + ("fore-aft" if plane == "longitudinal" else "lateral")
        return "hull long-period " + hull_axis
    top = max(("surge", "sway", "heave", "yaw", "roll", "pitch"), key=share.get)
    if swing > share[top]:
        return "nacelle swing subsidence"
    return {"roll": "roll subsidence", "pitch": "pitch subsidence"}.get(top, top)


def modes(model: Model, x, tau=None) -> list:
    """Eigenvalues of the Jacobian at (x, tau), each named by its participation factors
    (|right x left eigenvector| per state, which are scale-free and sum to one), sorted by frequency."""
    idx = list(REDUCED_STATES)
    a = jacobian(model, x, tau)
    lam, vec = np.linalg.eig(a)
    left = np.linalg.inv(vec)
    out = []
    for k in np.argsort(np.abs(lam.imag) + 1e-6 * lam.real):
        lk = complex(lam[k])
        if lk.imag < -1e-9:             # list each pair once, by its upper half-plane member
            continue
        part = np.abs(vec[:, k] * left[k, :])
        part = part / (part.sum() or 1.0)
        share = {m: float(sum(part[idx.index(i)] for i in states)) for m, states in _MOTION.items()}
        lon = sum(share[m] for m in _LONGITUDINAL_MOTIONS)
        plane = "longitudinal" if lon >= 0.5 else "lateral"
        mag = abs(lk)
        out.append(Mode(
            eigenvalue=lk, name=_name(lk, share, plane), plane=plane,
            period_s=2.0 * math.pi / abs(lk.imag) if abs(lk.imag) > 1e-9 else math.inf,
            damping_ratio=-lk.real / mag if mag > 0 else 0.0,
            time_constant_s=-1.0 / lk.real if lk.real != 0 else math.inf,
            participation=share,
        ))
    return out


def max_real_part(model: Model, thrust_x_n: float) -> float:
    """Largest real part of the eigenvalues at the forward-flight trim for X_T (N)."""
    t = trim_forward(model, thrust_x_n)
    return float(np.max(np.linalg.eigvals(jacobian(model, t.state, t.wrench)).real))


def stability_threshold(model: Model, low_n: float = 1.0, high_n: float = 400.0, tol_n: float = 0.05) -> float:
    """Largest open-loop forward thrust with every trim eigenvalue in the left half plane (bisection).

    Returns ``high_n`` if the trim is still stable there, and raises if it is unstable already at ``low_n``.
    """
    if max_real_part(model, low_n) >= 0.0:
        raise ValueError(f"the trim is unstable already at {low_n} N")
    if max_real_part(model, high_n) < 0.0:
        return high_n
    lo, hi = low_n, high_n
    while hi - lo > tol_n:
        mid = 0.5 * (lo + hi)
        if max_real_part(model, mid) < 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)
