"""The closed loop's stability envelope beside the open loop's (paper Fig. 26): for each nacelle-to-main-body mass
ratio at fixed total mass, the largest forward airspeed whose trim is stable, open loop (the envelope of
studies/envelope.py) and with the reference controller (control/, its gain schedule as flown, integrators
included), up to the fastest trim the thrusters can hold (docs/model.md §20)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aerostat_ros.control.design import closed_loop_matrix, design, trim_at_speed
from aerostat_ros.model.dynamics import Model
from aerostat_ros.model.linear import jacobian, trim_forward
from aerostat_ros.model.params import AerostatParams

from .envelope import nacelle_mass_for_ratio, threshold
from .parallel import SerialExecutor, run_all

CSV_COLUMNS = ("mass_ratio", "nacelle_mass_kg", "reachable_speed_mps", "open_loop_max_speed_mps",
               "closed_loop_max_speed_mps", "closed_loop_stable_everywhere", "closed_loop_least_damping",
               "closed_loop_max_real_per_s")
SCHEDULE_POINTS = 9
CHECK_POINTS = 25


@dataclass(frozen=True)
class ClosedLoopPoint:
    """One mass ratio of the closed-loop envelope: the speeds open and closed loop hold."""
    mass_ratio: float
    nacelle_mass_kg: float
    reachable_speed_mps: float         # the trim airspeed at the largest forward force
    open_loop_max_speed_mps: float     # the open loop's largest stable trim speed (capped at reachable)
    closed_loop_max_speed_mps: float   # the closed loop's: every checked speed up to it is stable
    stable_everywhere: bool            # the closed loop is stable at every checked speed up to reachable
    least_damping: float               # the least damping ratio of the closed loop over the speeds
    max_real_per_s: float              # its largest real part over the speeds
    speeds_mps: tuple = ()
    open_loop_max_real: tuple = ()
    closed_loop_max_real: tuple = ()


def closed_loop_point(task) -> ClosedLoopPoint:
    """One mass ratio (a picklable task)."""
    params, ratio, max_force_n = task
    mass = nacelle_mass_for_ratio(params, ratio)
    model = Model(params.replace(nacelle_mass_kg=mass))
    reachable = trim_forward(model, max_force_n).speed_mps
    schedule = design(model, np.linspace(0.0, reachable, SCHEDULE_POINTS))
    t_open, bounded = threshold(model, 1.0, max_force_n, 0.05)
    open_speed = trim_forward(model, t_open).speed_mps if bounded else reachable
    speeds = np.linspace(0.0, reachable, CHECK_POINTS)
    ol, cl, damping = [], [], []
    for v in speeds:
        trim = trim_at_speed(model, float(v))
        gain, _, _ = schedule.at(float(v))
        lam = np.linalg.eigvals(closed_loop_matrix(model, trim, gain))
        ol.append(float(np.max(np.linalg.eigvals(jacobian(model, trim.state, trim.wrench)).real)))
        cl.append(float(lam.real.max()))
        damping.append(float(np.min(-lam.real / np.abs(lam))))
    stable = [r < 0 for r in cl]
    n_ok = len(stable) if all(stable) else stable.index(False)
    cl_speed = float(speeds[n_ok - 1]) if n_ok > 0 else 0.0
    return ClosedLoopPoint(ratio, mass, reachable, min(open_speed, reachable), cl_speed, all(stable),
                           min(damping), max(cl), tuple(speeds), tuple(ol), tuple(cl))


def closed_loop_envelope(params: AerostatParams, ratios, max_force_n: float = 200.0, executor=None,
                         progress=False) -> list:
    ratios = [float(r) for r in ratios]
    bad = [r for r in ratios if not (math.isfinite(r) and r > 0)]
    if not ratios or bad:
        raise ValueError(f"mass ratios must be positive (at least one), got {bad or ratios}")
    if not (math.isfinite(max_force_n) and max_force_n > 0):
        raise ValueError(f"the largest forward force must be positive, got {max_force_n}")
    return run_all(executor or SerialExecutor(), closed_loop_point, [(params, r, max_force_n) for r in ratios],
                   progress, "closed loop")


def rows(points):
    return CSV_COLUMNS, [[f"{p.mass_ratio:.6g}", f"{p.nacelle_mass_kg:.6g}", f"{p.reachable_speed_mps:.6g}",
                          f"{p.open_loop_max_speed_mps:.6g}", f"{p.closed_loop_max_speed_mps:.6g}",
                          p.stable_everywhere, f"{p.least_damping:.6g}", f"{p.max_real_per_s:.6g}"]
                         for p in points]


def speed_rows(points):
    """Per mass ratio and speed: the largest real part of the open and the closed loop's eigenvalues."""
    return ("mass_ratio", "speed_mps", "open_loop_max_real_per_s", "closed_loop_max_real_per_s"), [
        [f"{p.mass_ratio:.6g}", f"{v:.6g}", f"{o:.6g}", f"{c:.6g}"]
        for p in points for v, o, c in zip(p.speeds_mps, p.open_loop_max_real, p.closed_loop_max_real)]

