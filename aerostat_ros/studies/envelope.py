"""The stability envelope (paper Fig. 26, docs/model.md §15 C10): for nacelle-to-main-body mass ratios at fixed total
mass, the largest open-loop forward thrust with every trim eigenvalue in the left half plane, and the trim speed there.

Each point: bracket the threshold (doubling from a stable thrust until the trim is unstable), bisect on the sign
of the largest real part, then confirm it in the time domain: from the trim at (1 - margin) and (1 + margin)
times the threshold, nudged by a small heave speed, the deviation must decay below and grow above.  Each run
lasts long enough for the linear prediction to change the amplitude about tenfold (4 / |max Re|, within
[100, 4000] s)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aerostat_ros.model.dynamics import Model
from aerostat_ros.model.errors import ModelFault
from aerostat_ros.model.integrate import simulate
from aerostat_ros.model.linear import max_real_part, stability_threshold, trim_forward
from aerostat_ros.model.params import AerostatParams
from aerostat_ros.model.state import W

from .parallel import SerialExecutor, run_all

CSV_COLUMNS = ("mass_ratio", "nacelle_mass_kg", "max_thrust_n", "max_speed_mps")
CONFIRM_DT_S = 0.02
NUDGE_MPS = 0.01


@dataclass(frozen=True)
class EnvelopePoint:
    """One mass ratio of the envelope: the largest stable forward thrust and its trim speed."""
    mass_ratio: float
    nacelle_mass_kg: float
    max_thrust_n: float
    max_speed_mps: float
    bounded: bool                  # False: still stable at the bracket's top (max_thrust_n is a lower bound)
    below_thrust_n: float = math.nan
    below_max_real: float = math.nan
    below_decays: bool | None = None
    above_thrust_n: float = math.nan
    above_max_real: float = math.nan
    above_grows: bool | None = None

    @property
    def confirmed(self) -> bool:
        return bool(self.below_decays) and bool(self.above_grows)


def nacelle_mass_for_ratio(params: AerostatParams, ratio: float) -> float:
    """mL for mL / mB = ratio with the total mass of ``params`` kept (buoyancy still equals weight)."""
    total = params.derived.total_mass_kg
    return total * ratio / (1.0 + ratio)


def threshold(model: Model, low_n: float, high_n: float, tol_n: float) -> tuple:
    """(thrust, bounded): bracket by doubling from low_n up to high_n, then bisect to tol_n
    (linear.stability_threshold)."""
    if max_real_part(model, low_n) >= 0:
        raise ValueError(f"the trim is unstable already at {low_n:g} N; lower --low")
    lo, hi = low_n, min(2 * low_n, high_n)
    while max_real_part(model, hi) < 0:
        if hi >= high_n:
            return high_n, False
        lo, hi = hi, min(2 * hi, high_n)
    return stability_threshold(model, lo, hi, tol_n), True


def _deviation_ratio(model: Model, thrust_n: float, sigma: float):
    """(late / early peak of |w - w_trim|) after a nudge from the trim at thrust_n."""
    trim = trim_forward(model, thrust_n)
    duration = float(np.clip(4.0 / max(abs(sigma), 1e-9), 100.0, 4000.0))
    x0 = trim.state.copy()
    x0[W] += NUDGE_MPS
    res = simulate(model, x0, trim.wrench, duration_s=duration, dt=CONFIRM_DT_S, output_dt=0.1)
    dev = np.abs(res["w"] - trim.state[W])
    t = res.t
    early = dev[(t >= 0.1 * duration) & (t <= 0.3 * duration)].max()
    late = dev[(t >= 0.7 * duration) & (t <= 0.9 * duration)].max()
    return late / early


def envelope_point(task) -> EnvelopePoint:
    """One mass ratio (a picklable task)."""
    params, ratio, low_n, high_n, tol_n, margin, confirm = task
    mass = nacelle_mass_for_ratio(params, ratio)
    model = Model(params.replace(nacelle_mass_kg=mass))
    t_max, bounded = threshold(model, low_n, high_n, tol_n)
    point = dict(mass_ratio=ratio, nacelle_mass_kg=mass, max_thrust_n=t_max,
                 max_speed_mps=trim_forward(model, t_max).speed_mps, bounded=bounded)
    if confirm and bounded:
        below, above = t_max * (1 - margin), t_max * (1 + margin)
        s_below, s_above = max_real_part(model, below), max_real_part(model, above)
        try:
            decays = _deviation_ratio(model, below, s_below) < 1.0
        except ModelFault:
            decays = False
        try:
            grows = _deviation_ratio(model, above, s_above) > 1.0
        except ModelFault:         # a fault (slack cable, ...) on the unstable side is growth too
            grows = True
        point.update(below_thrust_n=below, below_max_real=s_below, below_decays=bool(decays),
                     above_thrust_n=above, above_max_real=s_above, above_grows=bool(grows))
    return EnvelopePoint(**point)


def mass_ratios(low: float, high: float, points: int) -> np.ndarray:
    if points < 1:
        raise ValueError(f"the grid needs at least one point, got {points}")
    if not (0 < low <= high):
        raise ValueError(f"mass ratios must satisfy 0 < min <= max, got {low:g} .. {high:g}")
    return np.linspace(low, high, points) if points > 1 else np.array([low])


def envelope(params: AerostatParams, ratios, low_n=1.0, high_n=10_000.0, tol_n=0.05, margin=0.15, confirm=True,
             executor=None, progress=False) -> list:
    """[EnvelopePoint] for each mass ratio, computed on ``executor`` (any concurrent.futures.Executor)."""
    ratios = [float(r) for r in ratios]
    if not ratios:
        raise ValueError("the grid needs at least one mass ratio")
    bad = [r for r in ratios if not (math.isfinite(r) and r > 0)]
    if bad:
        raise ValueError(f"mass ratios must be positive, got {bad}")
    if not (0 < margin < 1):
        raise ValueError(f"margin must be in (0, 1), got {margin:g}")
    tasks = [(params, r, low_n, high_n, tol_n, margin, confirm) for r in ratios]
    return run_all(executor or SerialExecutor(), envelope_point, tasks, progress, "envelope")
