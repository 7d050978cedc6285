"""Time integration: fixed-step RK4 (the compiled kernel, for real time and batches) and an adaptive
reference (scipy DOP853, tight tolerances) for studies and for checking RK4.

Inputs are the body wrench tau = [X, Y, Z, L, M, N] (FRD) over time: None (zero), a constant 6-vector, an
:class:`InputSchedule` (piecewise constant), or a callable ``tau(t)``.  RK4 holds the wrench over each step at
its value at the step's start (zero-order hold, as a controller at the physics rate does); the adaptive
integrator restarts at each break of a schedule, so both see the same input when breaks fall on the step grid.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional, Union

import numpy as np

from . import kernel
from .dynamics import Model, as_state, as_wrench
from .errors import ModelFault
from .params import AerostatParams
from .state import AUX_NAMES, AUX_SIZE, STATE_NAMES, STATE_SIZE, WRENCH_SIZE, Z_D, zero_state
from .wind import WindField, mean_wind_at


@dataclass(frozen=True)
class InputSchedule:
    """A piecewise-constant body wrench: wrenches[i] from times_s[i] until times_s[i+1] (zero before times_s[0])."""

    times_s: np.ndarray
    wrenches: np.ndarray

    def __post_init__(self):
        t = np.asarray(self.times_s, dtype=float).reshape(-1)
        w = np.asarray(self.wrenches, dtype=float).reshape(len(t), WRENCH_SIZE)
        if np.any(np.diff(t) <= 0):
            raise ValueError("InputSchedule.times_s must be strictly increasing")
        object.__setattr__(self, "times_s", t)
        object.__setattr__(self, "wrenches", w)

    @classmethod
    def constant(cls, wrench):
        return cls(np.array([-np.inf]), as_wrench(wrench)[None, :])

    @classmethod
    def step(cls, time_s: float, wrench, before=None):
        """``before`` (default zero) until time_s, then ``wrench``."""
        return cls(np.array([-np.inf, time_s]), np.stack([as_wrench(before), as_wrench(wrench)]))

    def at(self, t):
        """Wrench(es) at time(s) t: shape (6,) for a scalar, (n, 6) for an array."""
        t_arr = np.asarray(t, dtype=float)
        i = np.searchsorted(self.times_s, t_arr, side="right") - 1
        out = np.where((i >= 0)[..., None], self.wrenches[np.clip(i, 0, None)], 0.0)
        return out

    def breaks_within(self, t0: float, t1: float):
        return [float(b) for b in self.times_s if t0 < b < t1]


Inputs = Union[None, np.ndarray, list, tuple, InputSchedule, Callable[[float], np.ndarray]]


def _as_schedule(inputs: Inputs):
    if inputs is None:
        return InputSchedule.constant(np.zeros(WRENCH_SIZE))
    if isinstance(inputs, InputSchedule) or callable(inputs):
        return inputs
    return InputSchedule.constant(inputs)


def _wrench_at(inputs, t):
    if isinstance(inputs, InputSchedule):
        return inputs.at(t)
    return as_wrench(inputs(t))


@dataclass
class SimulationResult:
    """Time histories with named channels: every state (see state.STATE_NAMES) and the auxiliary outputs
    (tension, lz, incidence, airspeed, aero and sling wrenches, see state.AUX_NAMES), plus the input wrench."""

    t: np.ndarray
    states: np.ndarray
    aux: np.ndarray
    wrench: np.ndarray
    method: str
    wind_ned: Optional[np.ndarray] = None      # the wind applied at each sample, NED, m/s (rk4)

    CHANNELS = STATE_NAMES + AUX_NAMES

    def __getitem__(self, name: str) -> np.ndarray:
        if name in STATE_NAMES:
            return self.states[:, STATE_NAMES.index(name)]
        if name in AUX_NAMES:
            return self.aux[:, AUX_NAMES.index(name)]
        raise KeyError(f"unknown channel {name!r}; known: {', '.join(self.CHANNELS)}")

    @property
    def final_state(self) -> np.ndarray:
        return self.states[-1].copy()

    def window(self, t0: float, t1: float) -> np.ndarray:
        """Boolean mask of samples with t0 <= t <= t1."""
        return (self.t >= t0 - 1e-12) & (self.t <= t1 + 1e-12)

    def peak(self, name: str, t0: float, t1: float) -> float:
        """max |channel| over [t0, t1]."""
        return float(np.max(np.abs(self[name][self.window(t0, t1)])))


def simulate(model: Union[Model, AerostatParams, None] = None, x0=None, inputs: Inputs = None, *,
             duration_s: float, dt: float = 0.01, output_dt: Optional[float] = None, method: str = "rk4",
             rtol: float = 1e-10, atol: float = 1e-12, max_step: float = 0.1,
             wind: Optional[WindField] = None) -> SimulationResult:
    """Integrate the model from x0 (default: rest) for duration_s under ``inputs``.

    method "rk4": fixed step dt.  method "adaptive": DOP853 with (rtol, atol, max_step), sampled on the same
    output grid (steady wind only).  output_dt (default dt) must be a multiple of dt.  ``wind``: a WindField
    with the step dt (default: the parameter file's constant wind); it is advanced by the run.  A fault
    raises its ModelFault subclass naming the time and the cause; nothing returns a NaN trajectory.
    """
    if not isinstance(model, Model):
        model = Model(model)
    x0 = zero_state() if x0 is None else as_state(x0).copy()
    if not (dt > 0 and duration_s > 0):
        raise ValueError(f"need dt > 0 and duration_s > 0, got dt = {dt}, duration_s = {duration_s}")
    n_steps = int(round(duration_s / dt))
    stride = 1 if output_dt is None else int(round(output_dt / dt))
    if stride < 1 or abs(stride * dt - (output_dt or dt)) > 1e-9 * stride * dt:
        raise ValueError(f"output_dt = {output_dt} must be a positive multiple of dt = {dt}")
    n_steps -= n_steps % stride
    if not np.all(np.isfinite(x0)):
        model.raise_fault(kernel.FAULT_NONFINITE_STATE, 0.0, x0, np.zeros(WRENCH_SIZE), None)
    inputs = _as_schedule(inputs)
    t_steps = np.arange(n_steps) * dt
    if isinstance(inputs, InputSchedule):
        tau_steps = inputs.at(t_steps)
    else:
        tau_steps = np.array([as_wrench(inputs(t)) for t in t_steps]).reshape(n_steps, WRENCH_SIZE)
    t_out = np.arange(n_steps // stride + 1) * (stride * dt)
    if wind is None:
        profile, series = model.steady_profile, np.zeros((n_steps + 1, 3))
    else:
        if abs(wind.dt_s - dt) > 1e-12:
            raise ValueError(f"the wind field's step {wind.dt_s} s must be the integration step {dt} s")
        profile, series = wind.profile, wind.advance(n_steps)
    if method == "rk4":
        out_x = np.empty((len(t_out), STATE_SIZE))
        out_aux = np.empty((len(t_out), AUX_SIZE))
        x, aux = x0.copy(), np.empty(AUX_SIZE)
        st, done = kernel.rk4_trajectory(x, np.ascontiguousarray(tau_steps), model.packed.copy(), model.spline,
                                         dt, stride, out_x, out_aux, aux, series, np.ascontiguousarray(profile))
        if st != kernel.OK:
            model.raise_fault(st, done * dt, x, tau_steps[min(done, n_steps - 1)], aux)
        wrench = np.vstack([tau_steps[::stride], tau_steps[-1:]])[: len(t_out)]
        mean = mean_wind_at(profile, model.params.altitude_m - out_x[:, Z_D])
        return SimulationResult(t_out, out_x, out_aux, wrench, "rk4", wind_ned=mean + series[::stride])
    if method == "adaptive":
        if wind is not None and not wind.steady or len(profile) > 1:
            raise ValueError("the adaptive integrator takes a steady, uniform wind only; use method 'rk4'")
        return _adaptive(model, x0, inputs, t_out, rtol, atol, max_step)
    raise ValueError(f"unknown method {method!r}; use 'rk4' or 'adaptive'")


def _adaptive(model: Model, x0, inputs, t_out, rtol, atol, max_step) -> SimulationResult:
    from scipy.integrate import solve_ivp

    t_end = float(t_out[-1])
    edges = [0.0]
    if isinstance(inputs, InputSchedule):
        edges += inputs.breaks_within(0.0, t_end)
    edges.append(t_end)
    xd = np.empty(STATE_SIZE)
    aux = np.empty(AUX_SIZE)
    states = np.empty((len(t_out), STATE_SIZE))
    x = x0.copy()
    for a, b in zip(edges[:-1], edges[1:]):
        tau = np.ascontiguousarray(_wrench_at(inputs, a), dtype=float)
        held = isinstance(inputs, InputSchedule)

        def rhs(t, y, tau=tau, held=held):
            w = tau if held else np.ascontiguousarray(_wrench_at(inputs, t), dtype=float)
            st = kernel.evaluate(y, w, model.packed, model.spline, xd, aux)
            if st != kernel.OK:
                model.raise_fault(st, t, y, w, aux)
            return xd.copy()

        mask = (t_out >= a - 1e-12) & (t_out <= b + 1e-12)
        t_eval = np.union1d(t_out[mask], [b])
        sol = solve_ivp(rhs, (a, b), x, method="DOP853", rtol=rtol, atol=atol, max_step=max_step,
                        t_eval=t_eval)
        if sol.status != 0:
            raise ModelFault(float(sol.t[-1]) if len(sol.t) else a, f"adaptive integrator failed: {sol.message}")
        states[mask] = sol.y.T[np.isin(t_eval, t_out[mask])]
        x = sol.y[:, -1].copy()
    out_aux = np.empty((len(t_out), AUX_SIZE))
    wrench = np.empty((len(t_out), WRENCH_SIZE))
    for i, t in enumerate(t_out):
        w = np.ascontiguousarray(_wrench_at(inputs, t), dtype=float)
        wrench[i] = w
        st = kernel.evaluate(states[i], w, model.packed, model.spline, xd, out_aux[i])
        if st != kernel.OK:
            model.raise_fault(st, float(t), states[i], w, out_aux[i])
    return SimulationResult(t_out, states, out_aux, wrench, "adaptive")
