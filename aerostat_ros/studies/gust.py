"""Open-loop responses to a "1 - cosine" gust from each axis (docs/model.md §19.3): a head gust along the hull's
x axis, a side gust along y, a vertical gust along z, each at a few amplitudes, drawn like the paper's
response figures (one column per axis, one line per amplitude)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aerostat_ros.model.dynamics import Model
from aerostat_ros.model.errors import ModelFault
from aerostat_ros.model.integrate import simulate
from aerostat_ros.model.linear import trim_forward
from aerostat_ros.model.params import AerostatParams
from aerostat_ros.model.state import zero_state
from aerostat_ros.model.wind import OneMinusCosineGust, WindField

from .parallel import SerialExecutor, run_all

DT_S = 0.01
OUTPUT_DT_S = 0.05

# axis -> (the air's direction in NED for a hull facing north, the channels drawn)
AXES = {
    "head gust (x)": ((-1.0, 0.0, 0.0), ("u", "w", "q", "lx", "tension")),   # from ahead: the air moves aft
    "side gust (y)": ((0.0, -1.0, 0.0), ("v", "p", "r", "ly", "tension")),   # from the right: the air moves left
    "vertical gust (z)": ((0.0, 0.0, -1.0), ("w", "z", "tension")),          # an up-gust (symmetric: no pitch)
}
CHANNELS = ("x", "y", "z", "u", "v", "w", "p", "q", "r", "lx", "ly", "theta", "phi", "tension")
COLUMNS = ("axis", "amplitude_mps", "t") + CHANNELS + ("wind_n", "wind_e", "wind_d")


@dataclass(frozen=True)
class GustRun:
    """One gust run: the axis it comes from, its amplitude, length and timing, the thrust held."""
    axis: str
    amplitude_mps: float
    length_m: float
    speed_mps: float
    start_s: float
    thrust_n: float
    duration_s: float


def runs(amplitudes=(1.0, 2.0, 4.0), length_m=15.0, speed_mps=3.0, start_s=5.0, thrust_n=0.0, duration_s=120.0):
    return [GustRun(axis, a, length_m, speed_mps, start_s, thrust_n, duration_s) for axis in AXES for a in amplitudes]


def run_one(args):
    """One gust run (a picklable task): the time histories, or {'fault': cause}."""
    params, run = args
    model = Model(params)
    direction, _ = AXES[run.axis]
    x0 = zero_state()
    tau = None
    if run.thrust_n > 0:
        trim = trim_forward(model, run.thrust_n)
        x0, tau = trim.state, trim.wrench
    gust = OneMinusCosineGust(run.amplitude_mps, run.length_m, direction, run.start_s, run.speed_mps)
    field = WindField(gusts=[gust], dt_s=DT_S)
    try:
        res = simulate(model, x0, tau, duration_s=run.duration_s, dt=DT_S, output_dt=OUTPUT_DT_S, wind=field)
    except ModelFault as fault:
        return {"fault": str(fault)}
    data = {"t": res.t}
    data.update({name: res[name] for name in CHANNELS})
    data["wind_n"], data["wind_e"], data["wind_d"] = res.wind_ned.T
    return data


def run_all_gusts(params: AerostatParams, gust_runs, executor=None, progress=False):
    results = run_all(executor or SerialExecutor(), run_one, [(params, r) for r in gust_runs], progress, "gusts")
    return list(zip(gust_runs, results))


def rows(results):
    out = []
    for run, data in results:
        if "fault" in data:
            continue
        for i in range(len(data["t"])):
            out.append([run.axis, f"{run.amplitude_mps:g}"] + [f"{data[c][i]:.9g}" for c in COLUMNS[2:]])
    return COLUMNS, out


def peak_response(data, channel, after_s=0.0) -> float:
    """max |channel| after a time."""
    t = np.asarray(data["t"])
    return float(np.max(np.abs(np.asarray(data[channel])[t >= after_s])))
