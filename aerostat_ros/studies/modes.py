"""Eigen-analysis against sling length and nacelle mass (docs/model.md §15 C6, C7, C9, C11): the period and damping of
every oscillatory mode at the trim, so that one sees the sling move only the short-period nacelle mode."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aerostat_ros.model.dynamics import Model
from aerostat_ros.model.linear import modes, trim_forward
from aerostat_ros.model.params import AerostatParams
from aerostat_ros.model.state import WRENCH_SIZE, zero_state

from .parallel import SerialExecutor, run_all

CSV_COLUMNS = ("sweep", "value", "thrust_n", "mode", "plane", "period_s", "damping_ratio", "real_per_s",
               "imag_radps")


@dataclass(frozen=True)
class ModeRow:
    """One mode of one point of a sweep (sling length or nacelle mass)."""
    sweep: str              # "sling_length_m" or "nacelle_mass_kg"
    value: float
    thrust_n: float
    mode: str
    plane: str
    period_s: float
    damping_ratio: float
    real_per_s: float
    imag_radps: float


def modes_at(task) -> list:
    """The oscillatory modes at the trim for one parameter change (a picklable task)."""
    params, sweep, value, thrust_n = task
    model = Model(params.replace(**{sweep: value}))
    if thrust_n > 0:
        trim = trim_forward(model, thrust_n)
        x, tau = trim.state, trim.wrench
    else:
        x, tau = zero_state(), np.zeros(WRENCH_SIZE)
    return [ModeRow(sweep, value, thrust_n, m.name, m.plane, m.period_s, m.damping_ratio, m.eigenvalue.real,
                    m.eigenvalue.imag)
            for m in modes(model, x, tau) if np.isfinite(m.period_s)]


def mode_table(params: AerostatParams, slings, masses, thrust_n=50.0, executor=None, progress=False) -> list:
    for name, values in (("sling length", slings), ("nacelle mass", masses)):
        if len(values) == 0:
            raise ValueError(f"the {name} grid needs at least one point")
        if any(not v > 0 for v in values):
            raise ValueError(f"{name} values must be positive, got {list(values)}")
    if thrust_n < 0:
        raise ValueError(f"thrust must be >= 0, got {thrust_n:g}")
    tasks = ([(params, "sling_length_m", float(v), thrust_n) for v in slings]
             + [(params, "nacelle_mass_kg", float(v), thrust_n) for v in masses])
    return [row for rows in run_all(executor or SerialExecutor(), modes_at, tasks, progress, "modes") for row in rows]


def format_table(rows) -> str:
    """A readable table: one line per sweep value, the period (s) and damping ratio of each mode."""
    names = sorted({r.mode for r in rows}, key=lambda n: (("nacelle" in n), n))
    lines = []
    for sweep, unit in (("sling_length_m", "l (m)"), ("nacelle_mass_kg", "mL (kg)")):
        sub = [r for r in rows if r.sweep == sweep]
        if not sub:
            continue
        lines.append(f"{unit:>9} | " + " | ".join(f"{n:^30}" for n in names))
        lines.append(f"{'':>9} | " + " | ".join(f"{'period s':>14} {'damping':>15}" for _ in names))
        for value in sorted({r.value for r in sub}):
            cells = []
            for n in names:
                m = next((r for r in sub if r.value == value and r.mode == n), None)
                cells.append(f"{m.period_s:14.2f} {m.damping_ratio:15.4f}" if m else f"{'-':>14} {'-':>15}")
            lines.append(f"{value:9g} | " + " | ".join(cells))
        lines.append("")
    return "\n".join(lines)
