"""Statistics of the hull's and the nacelle's motion in Dryden turbulence over many seeds (docs/model.md §19.2):
per seed, the RMS and 95th percentile of pitch, roll and the sling's swing angle, the range of the sling
tension and the horizontal drift; then their mean and spread over the seeds.  Each seed is one task on any
concurrent.futures executor (a process pool, or a Dask cluster), and a seed's result does not depend on where
it ran."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from aerostat_ros.model.dynamics import Model, rotation_body_to_earth
from aerostat_ros.model.errors import ModelFault
from aerostat_ros.model.integrate import simulate
from aerostat_ros.model.params import AerostatParams
from aerostat_ros.model.linear import trim_forward
from aerostat_ros.model.state import EULER, VELOCITY, WRENCH_SIZE, zero_state
from aerostat_ros.model.wind import WindConfig, build_wind_field

from .parallel import SerialExecutor, run_all

DT_S = 0.01
OUTPUT_DT_S = 0.1
SETTLE_S = 60.0           # the attitude statistics leave out the first minute (the start in the mean wind)
STATS = ("pitch_rms_deg", "pitch_p95_deg", "roll_rms_deg", "roll_p95_deg", "swing_rms_deg", "swing_p95_deg",
         "tension_range_n", "drift_m")
COLUMNS = ("seed",) + STATS


@dataclass(frozen=True)
class TurbulenceRun:
    """What each seed of the turbulence study flies: the wind, the duration, the thrust held."""
    config: WindConfig            # the wind; its seed is replaced by each run's
    duration_s: float = 600.0
    thrust_n: float = 0.0         # forward thrust held (0: drifting)


def swing_angle_rad(lx, ly, sling_length_m):
    """The sling's angle from the body's z axis."""
    lxy = np.hypot(lx, ly)
    return np.arctan2(lxy, np.sqrt(np.clip(sling_length_m ** 2 - lxy ** 2, 0.0, None)))


def start_in_the_air(model, thrust_n: float, wind_ned_mps):
    """(x0, tau): at rest relative to the air about it (moving with the wind), or at the forward trim through the
    air under thrust_n; a vehicle dropped at rest into a moving air mass would start with an impulse no real
    flight has."""
    tau = np.zeros(WRENCH_SIZE)
    x0 = zero_state()
    if thrust_n > 0:
        trim = trim_forward(model, thrust_n)
        x0, tau = trim.state.copy(), trim.wrench
    x0[VELOCITY] += rotation_body_to_earth(*x0[EULER]).T @ np.asarray(wind_ned_mps, dtype=float)
    return x0, tau


def seed_stats(args) -> dict:
    """One seed (a picklable task): its statistics, or {'seed': s, 'fault': cause}."""
    params, run, seed = args
    config = dataclasses.replace(run.config, seed=int(seed))
    field = build_wind_field(config, params.altitude_m, DT_S, 2.0 * params.hull_semi_axis_a_m)
    model = Model(params)
    try:
        x0, tau = start_in_the_air(model, run.thrust_n, field.mean.at(params.altitude_m) + field.peek())
        res = simulate(model, x0, tau, duration_s=run.duration_s, dt=DT_S, output_dt=OUTPUT_DT_S, wind=field)
    except ModelFault as fault:
        return {"seed": int(seed), "fault": str(fault)}
    late = res.t >= min(SETTLE_S, 0.5 * run.duration_s)
    pitch, roll = np.degrees(res["theta"][late]), np.degrees(res["phi"][late])
    pitch, roll = pitch - pitch.mean(), roll - roll.mean()          # about their means (the steady trim)
    swing = np.degrees(swing_angle_rad(res["lx"], res["ly"], params.sling_length_m))[late]
    tension = res["tension"][late]
    drift = float(np.hypot(res["x"][-1] - res["x"][0], res["y"][-1] - res["y"][0]))
    return {"seed": int(seed),
            "pitch_rms_deg": float(np.sqrt(np.mean(pitch ** 2))),
            "pitch_p95_deg": float(np.percentile(np.abs(pitch), 95)),
            "roll_rms_deg": float(np.sqrt(np.mean(roll ** 2))), "roll_p95_deg": float(np.percentile(np.abs(roll), 95)),
            "swing_rms_deg": float(np.sqrt(np.mean(swing ** 2))), "swing_p95_deg": float(np.percentile(swing, 95)),
            "tension_range_n": float(tension.max() - tension.min()), "drift_m": drift}


TASKS_PER_SWEEP = 32     # seeds go to the executor in about this many tasks (a task per seed costs a scheduler
                         # round trip and a copy of the parameters each; measured on Dask: 1.4x instead of 1.8x)


def seeds_stats(args) -> list:
    """seed_stats for a batch of seeds (one task)."""
    params, run, seeds = args
    return [seed_stats((params, run, s)) for s in seeds]


def sweep(params: AerostatParams, run: TurbulenceRun, seeds, executor=None, progress=False) -> list:
    """seed_stats for every seed, in the order of seeds, in batches of consecutive seeds (a seed's result does
    not depend on its batch)."""
    seeds = [int(s) for s in seeds]
    size = max(1, -(-len(seeds) // TASKS_PER_SWEEP))
    batches = [seeds[i:i + size] for i in range(0, len(seeds), size)]
    done = run_all(executor or SerialExecutor(), seeds_stats, [(params, run, b) for b in batches], progress,
                   "seed batches")
    return [r for batch in done for r in batch]


def summary(results) -> dict:
    """stat -> (mean, p95) over the seeds that ran to the end."""
    good = [r for r in results if "fault" not in r]
    if not good:
        return {}
    return {k: (float(np.mean([r[k] for r in good])), float(np.percentile([r[k] for r in good], 95))) for k in STATS}


def rows(results):
    return COLUMNS, [[r["seed"]] + [f"{r[k]:.9g}" for k in STATS] for r in results if "fault" not in r]
