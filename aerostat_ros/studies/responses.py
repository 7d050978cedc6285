"""The paper's time responses (§3-§4, Figs. 6-25; set-ups of docs/model.md §15): one case is a set of runs, each
a thrust step from an initial state, drawn as one line per run in panels of u, w, q, lx (and p, ly, v, r)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from aerostat_ros.model.dynamics import Model
from aerostat_ros.model.errors import ModelFault
from aerostat_ros.model.integrate import simulate
from aerostat_ros.model.params import AerostatParams
from aerostat_ros.model.state import make_state

from .parallel import SerialExecutor, run_all

LONGITUDINAL = ("u", "w", "q", "lx")
LATERAL = ("v", "p", "r", "ly")
DT_S = 0.01
OUTPUT_DT_S = 0.05


@dataclass(frozen=True)
class Run:
    """One run: a forward thrust step X_T from an initial state, with some parameters changed."""
    group: str                     # the panel column it is drawn in
    label: str                     # its line
    thrust_n: float
    u0_mps: float = 0.0
    v0_mps: float = 0.0
    changes: dict = field(default_factory=dict)    # AerostatParams fields (sling_length_m, nacelle_mass_kg)


@dataclass(frozen=True)
class Case:
    """One response case of the paper: its figures, the checks it reproduces, its runs."""
    name: str
    title: str
    checks: str                    # the §15 checks it reproduces
    channels: tuple
    duration_s: float
    runs: tuple


# grid defaults: the paper's values (§15)
DEFAULT_GRID = {"u0": (3.0, 6.0), "thrusts": None, "v0": 3.0, "slings": (1.0, 5.0, 10.0),
                "masses": (150.0, 300.0, 600.0)}
CASES = ("zero-input", "zero-state", "coupling", "sling", "mass")


def make_case(name: str, u0=None, thrusts=None, v0=None, slings=None, masses=None, duration_s=None) -> Case:
    """The set-up of one case; every grid argument defaults to the paper's."""
    if name == "zero-input":
        runs = tuple(Run("X_T = 0 N", f"u0 = {u:g} m/s", 0.0, u0_mps=u) for u in (u0 or DEFAULT_GRID["u0"]))
        return Case(name, "Zero input: decay from a forward speed (Figs. 6-9)", "C1, C2", LONGITUDINAL,
                    duration_s or 150.0, runs)
    if name == "zero-state":
        runs = tuple(Run("from rest", f"X_T = {t:g} N", t) for t in (thrusts or (50.0, 100.0)))
        return Case(name, "Zero state: forward thrust steps from rest (Figs. 10-13)", "C3, C4", LONGITUDINAL,
                    duration_s or 200.0, runs)
    if name == "coupling":
        v = DEFAULT_GRID["v0"] if v0 is None else v0
        runs = tuple(Run(f"X_T = {t:g} N", f"v0 = {vv:g} m/s", t, v0_mps=vv)
                     for t in (thrusts or (50.0, 100.0)) for vv in (v, 0.0))
        return Case(name, f"Coupling: thrust steps with a side speed v0 = {v:g} m/s (Figs. 14-17)", "C5",
                    LONGITUDINAL + LATERAL, duration_s or 150.0, runs)
    if name == "sling":
        runs = tuple(Run(f"X_T = {t:g} N", f"l = {s:g} m", t, changes={"sling_length_m": s})
                     for t in (thrusts or (50.0, 100.0)) for s in (slings or DEFAULT_GRID["slings"]))
        return Case(name, "Sling length (Figs. 18-21)", "C6, C7", LONGITUDINAL, duration_s or 150.0, runs)
    if name == "mass":
        runs = tuple(Run(f"X_T = {t:g} N", f"mL = {m:g} kg", t, changes={"nacelle_mass_kg": m})
                     for t in (thrusts or (100.0, 150.0)) for m in (masses or DEFAULT_GRID["masses"]))
        return Case(name, "Nacelle mass at fixed total mass (Figs. 22-25)", "C8, C9", LONGITUDINAL,
                    duration_s or 200.0, runs)
    raise ValueError(f"unknown case {name!r}; cases: {', '.join(CASES)}")


def simulate_run(task):
    """One run (a picklable task): {"t": ..., channel: ...} or {"fault": message}; with ``full`` also the whole
    states and outputs ("states", "aux": for writing the run as MCAP)."""
    params, run, channels, duration_s, full = task
    model = Model(params.replace(**run.changes))
    try:
        res = simulate(model, make_state(u=run.u0_mps, v=run.v0_mps), [run.thrust_n, 0, 0, 0, 0, 0],
                       duration_s=duration_s, dt=DT_S, output_dt=OUTPUT_DT_S)
    except ModelFault as fault:
        return {"fault": str(fault)}
    out = {"t": res.t, **{c: res[c] for c in channels}}
    if full:
        out.update(states=res.states, aux=res.aux, wind_ned=res.wind_ned)
    return out


def run_case(params: AerostatParams, case: Case, executor=None, progress=False, full=False) -> list:
    """[(run, data)] for every run of the case, data as simulate_run returns it."""
    tasks = [(params, run, case.channels, case.duration_s, full) for run in case.runs]
    data = run_all(executor or SerialExecutor(), simulate_run, tasks, progress, case.name)
    return list(zip(case.runs, data))


def rows(case: Case, results) -> tuple:
    """(header, rows) of the CSV: one row per run and output time."""
    header = ["case", "group", "label", "thrust_n", "u0_mps", "v0_mps", "sling_length_m", "nacelle_mass_kg",
              "t_s", *case.channels]
    out = []
    for run, data in results:
        if "fault" in data:
            continue
        sling = run.changes.get("sling_length_m", "")
        mass = run.changes.get("nacelle_mass_kg", "")
        cols = np.column_stack([data["t"], *[data[c] for c in case.channels]])
        for r in cols:
            out.append([case.name, run.group, run.label, run.thrust_n, run.u0_mps, run.v0_mps, sling, mass,
                        *(f"{v:.10g}" for v in r)])
    return header, out


def read_csv(path) -> list:
    """[(run, data)] back from a CSV that ``rows`` wrote (to re-plot or re-check saved results)."""
    import csv

    runs = {}
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        channels = [c for c in reader.fieldnames if c in LONGITUDINAL + LATERAL]
        for row in reader:
            key = (row["group"], row["label"])
            if key not in runs:
                changes = {k: float(row[k]) for k in ("sling_length_m", "nacelle_mass_kg") if row[k] != ""}
                run = Run(row["group"], row["label"], float(row["thrust_n"]), float(row["u0_mps"]),
                          float(row["v0_mps"]), changes)
                runs[key] = (run, {"t": [], **{c: [] for c in channels}})
            data = runs[key][1]
            data["t"].append(float(row["t_s"]))
            for c in channels:
                data[c].append(float(row[c]))
    return [(run, {k: np.array(v) for k, v in data.items()}) for run, data in runs.values()]
