"""aerostat-study: reproduce the paper's responses, its stability envelope (Fig. 26) and the mode tables, for the
demo aerostat or any parameter set, as CSV and PNG files.

  aerostat-study responses --case zero-state            Figs. 10-13 (C3, C4)
  aerostat-study envelope --points 50                   Fig. 26 (C10)
  aerostat-study modes --slings 1 2 5 10                periods and damping against l and mL (C6, C7, C11)
  aerostat-study gust --amplitudes 1 2 4                open-loop responses to a 1 - cosine gust on each axis
  aerostat-study turbulence --seeds 200 --level moderate   motion statistics in Dryden turbulence over seeds
  aerostat-study closed-loop --points 20               the closed loop's envelope beside Fig. 26
  aerostat-study rl-eval --policy MODULE:CALLABLE --baselines   a policy over the Gymnasium evaluation suite
  aerostat-study endurance --latitude 30 --date 2026-12-21 --wind 2 4 6   station keeping through days and nights

Sweeps run in parallel on a concurrent.futures process pool (--executor, --workers) with a progress bar, or on a
Dask cluster: --executor dask [--scheduler tcp://HOST:PORT] (no address: a LocalCluster of --workers)."""

from __future__ import annotations

import argparse
import math

import sys
import time
from pathlib import Path

import numpy as np

from aerostat_ros.model.errors import ModelFault
from aerostat_ros.model.params import ParameterError, load_params, preset
from aerostat_ros.model.wind import SEVERITIES, WindConfig
from aerostat_ros.studies import checks, closed_loop, endurance, envelope, gust, modes, responses, turbulence
from aerostat_ros.studies.parallel import EXECUTORS, make_executor

PROG = "aerostat-study"


class UsageError(Exception):
    """A command line that cannot be run; its message says why."""


class Parser(argparse.ArgumentParser):
    """argparse that reports a bad argument in one line (and exits 2)."""

    def error(self, message):
        raise UsageError(message)


def positive_floats(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text}")
    return value


def non_negative(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
    return value


def parser():
    common = Parser(add_help=False)
    src = common.add_mutually_exclusive_group()
    src.add_argument("--preset", default=None, help="model parameter preset (demo_15m, stratospheric; default "
                     "demo_15m, for endurance stratospheric)")
    src.add_argument("--params", type=Path, help="model parameter YAML (see config/demo_15m.yaml)")
    common.add_argument("--out", type=Path, default=Path("study"), help="output folder (default ./study)")
    common.add_argument("--executor", choices=EXECUTORS, default="process",
                        help="where tasks run: process pool (default), thread pool, or serial")
    common.add_argument("--workers", type=int, default=None, help="pool size (default: the CPU count)")
    common.add_argument("--scheduler", default=None,
                        help="with --executor dask: the scheduler's address, tcp://HOST:PORT (default: a "
                             "LocalCluster of --workers processes)")
    common.add_argument("--no-progress", action="store_true", help="no progress bar")

    ap = Parser(prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True, parser_class=Parser)

    r = sub.add_parser("responses", parents=[common], help="time responses of one of the paper's set-ups")
    r.add_argument("--case", required=True, choices=responses.CASES)
    r.add_argument("--thrusts", type=non_negative, nargs="+", help="forward thrust steps X_T, N")
    r.add_argument("--u0", type=non_negative, nargs="+", help="initial forward speeds (zero-input), m/s")
    r.add_argument("--v0", type=non_negative, help="initial side speed (coupling), m/s")
    r.add_argument("--slings", type=positive_floats, nargs="+", help="sling lengths (sling case), m")
    r.add_argument("--masses", type=positive_floats, nargs="+", help="nacelle masses (mass case), kg")
    r.add_argument("--duration", type=positive_floats, help="simulated time, s (default: the paper's)")
    r.add_argument("--mcap", action="store_true",
                   help="also write the runs as MCAP (ROS 2 profile), run k under /run_k: aerostat-plot, Foxglove")

    e = sub.add_parser("envelope", parents=[common], help="the stability envelope against the mass ratio")
    e.add_argument("--ratio-min", type=positive_floats, default=0.05, help="smallest mL/mB (default 0.05)")
    e.add_argument("--ratio-max", type=positive_floats, default=2.5, help="largest mL/mB (default 2.5)")
    e.add_argument("--points", type=int, default=50, help="number of mass ratios (default 50)")
    e.add_argument("--tol", type=positive_floats, default=0.05, help="bisection tolerance, N (default 0.05)")
    e.add_argument("--max-thrust", type=positive_floats, default=10_000.0,
                   help="top of the thrust bracket, N (default 10000)")
    e.add_argument("--margin", type=positive_floats, default=0.15,
                   help="time-domain checks at (1 -/+ margin) x the threshold (default 0.15)")
    e.add_argument("--no-confirm", action="store_true", help="skip the time-domain confirmation runs")

    m = sub.add_parser("modes", parents=[common], help="mode periods and damping against l and mL")
    m.add_argument("--slings", type=positive_floats, nargs="+", default=[1.0, 2.0, 5.0, 10.0, 20.0])
    m.add_argument("--masses", type=positive_floats, nargs="+", default=[75.0, 150.0, 300.0, 600.0])
    m.add_argument("--thrust", type=non_negative, default=50.0, help="trim thrust, N (0 = hover; default 50)")

    g = sub.add_parser("gust", parents=[common], help="open-loop responses to a 1 - cosine gust on each axis")
    g.add_argument("--amplitudes", type=positive_floats, nargs="+", default=[1.0, 2.0, 4.0], help="m/s")
    g.add_argument("--length", type=positive_floats, default=15.0, help="gust length d_m, m (default 15)")
    g.add_argument("--speed", type=positive_floats, default=3.0,
                   help="speed the gust passes at, m/s (default 3: it rises over d_m / 3 s)")
    g.add_argument("--start", type=non_negative, default=5.0, help="gust start, s (default 5)")
    g.add_argument("--thrust", type=non_negative, default=0.0, help="forward trim thrust, N (default 0: at rest)")
    g.add_argument("--duration", type=positive_floats, default=120.0, help="simulated time, s (default 120)")

    t = sub.add_parser("turbulence", parents=[common], help="motion statistics in Dryden turbulence over seeds")
    t.add_argument("--seeds", type=int, default=50, help="number of seeds, 0 .. N-1 (default 50)")
    t.add_argument("--level", choices=SEVERITIES, default="moderate", help="MIL-F-8785C severity (default moderate)")
    t.add_argument("--mean-wind", type=float, nargs=3, default=[0.0, -1.5, 0.0], metavar=("N", "E", "D"),
                   help="mean wind, NED m/s (default 0 -1.5 0: 1.5 m/s from the east)")
    t.add_argument("--thrust", type=non_negative, default=0.0, help="forward thrust held, N (default 0: drifting)")
    t.add_argument("--duration", type=positive_floats, default=600.0, help="simulated time per seed, s (default 600)")

    c = sub.add_parser("closed-loop", parents=[common], help="the closed loop's stability envelope beside Fig. 26")
    c.add_argument("--ratio-min", type=positive_floats, default=0.05, help="smallest mL/mB (default 0.05)")
    c.add_argument("--ratio-max", type=positive_floats, default=2.5, help="largest mL/mB (default 2.5)")
    c.add_argument("--points", type=int, default=20, help="number of mass ratios (default 20)")
    c.add_argument("--max-force", type=positive_floats, default=200.0,
                   help="largest forward force of the thrusters, N (default 200: two of 100 N tilted fully)")

    v = sub.add_parser("rl-eval", parents=[common], help="a policy over the Gymnasium evaluation suite (docs/gym.md)")
    v.add_argument("--policy", action="append", default=[],
                   help="MODULE:CALLABLE (a callable on a batch of observations, or a class made with (config, "
                        "num_envs)), or a baseline: lqr, zero, random; repeatable")
    v.add_argument("--baselines", action="store_true", help="also the baselines lqr, zero and random")
    v.add_argument("--suite", choices=("small", "big"), default="small", help="16 or 1000 episodes (default small)")
    v.add_argument("--regime", nargs="+", default=["light"],
                   help="wind regimes: calm, light, moderate, strong, or all (default light)")
    v.add_argument("--task", choices=("station_keeping", "path_following"), default="station_keeping")
    v.add_argument("--action-mode", choices=("wrench", "wrench6", "thrusters"), default=None,
                   help="the action space a policy given as MODULE:CALLABLE flies (default: its class's "
                        "action_mode, else wrench)")
    v.add_argument("--episode-s", type=positive_floats, default=3600.0, help="episode length, s (default 3600)")
    v.add_argument("--chunk", type=int, default=8, help="episodes per task, flown as one vector environment")

    n = sub.add_parser("endurance", parents=[common], help="station keeping through days and nights on the energy "
                       "the hull's array and battery have (docs/studies.md)")
    n.add_argument("--latitude", type=float, default=30.0, help="station latitude, deg (default 30)")
    n.add_argument("--longitude", type=float, default=0.0, help="station longitude, deg (default 0)")
    n.add_argument("--date", nargs="+", default=["2026-03-20"],
                   help="start dates or instants, ISO 8601 (a date alone starts at 00:00 UTC; default the March "
                        "equinox)")
    n.add_argument("--wind", type=non_negative, nargs="+", default=[4.0], help="mean wind speeds, m/s (default 4)")
    n.add_argument("--wind-from", type=float, default=270.0, help="direction the wind blows from, deg (default 270)")
    n.add_argument("--hours", type=positive_floats, default=48.0, help="flight length, h (default 48)")
    n.add_argument("--energy", action="append", default=[], metavar="NAME=VALUE",
                   help="an energy figure of energy/params.py other than its default (battery_capacity_wh=40000); "
                        "repeatable")
    return ap


def instant(text: str) -> str:
    """An ISO 8601 date (00:00 UTC) or instant."""
    return f"{text}T00:00:00Z" if len(text) == 10 else text


def energy_values(pairs) -> dict:
    """NAME=VALUE pairs as the energy parameters' values, each of its parameter's type."""
    from aerostat_ros.energy.params import PARAMS
    from aerostat_ros.param import by_name

    table, out = by_name(PARAMS), {}
    for pair in pairs:
        name, sep, text = pair.partition("=")
        if not sep or name not in table:
            raise UsageError(f"--energy {pair!r}: NAME=VALUE with a name of energy/params.py "
                             f"({', '.join(table)})")
        kind = table[name].kind
        try:
            out[name] = (float(text) if kind == "double" else int(text) if kind == "integer" else
                         text.lower() == "true" if kind == "bool" else
                         [float(v) for v in text.split(",")] if kind == "double_array" else text)
        except ValueError:
            raise UsageError(f"--energy {pair!r}: {text!r} is not a {kind}") from None
    return out


DEFAULT_PRESETS = {"endurance": "stratospheric"}      # the others: demo_15m


def load_model_params(args):
    if args.params:
        return load_params(args.params)
    return preset(args.preset or DEFAULT_PRESETS.get(args.command, "demo_15m"))


def cmd_responses(args, params, executor):
    case = responses.make_case(args.case, u0=args.u0, thrusts=args.thrusts, v0=args.v0, slings=args.slings,
                               masses=args.masses, duration_s=args.duration)
    results = responses.run_case(params, case, executor, progress=not args.no_progress, full=args.mcap)
    for run, data in results:
        if "fault" in data:
            print(f"{run.group}, {run.label}: stopped by a model fault, left out: {data['fault']}", file=sys.stderr)
    stem = args.case.replace("-", "_")
    from aerostat_ros.studies import output

    csv_path = output.write_csv(args.out / f"{stem}.csv", *responses.rows(case, results))
    png = output.response_figure(args.out / f"{stem}.png", case, results)
    print(f"{case.title}: {len(case.runs)} runs of {case.duration_s:g} s -> {csv_path}, {png}")
    if args.mcap:
        from aerostat_ros.recording.study_mcap import write_run
        from aerostat_ros.recording.writer import Ros2McapWriter

        path = args.out / f"{stem}.mcap"
        writer = Ros2McapWriter(path)
        try:
            for k, (run, data) in enumerate(results, start=1):
                if "fault" not in data:
                    write_run(writer, f"/run_{k}", params.replace(**run.changes), data["t"], data["states"],
                              data["aux"], data["wind_ned"])
                    print(f"  /run_{k}: {run.group}, {run.label}")
        finally:
            writer.close()
        print(f"  -> {path} (aerostat-plot {path} --namespace /run_1)")
    for c in checks.evaluate(args.case, params, results):
        verdict = "pass" if c.passed else "FAIL"
        print(f"  {c.id} {verdict if c.judged else 'n/a'}: {c.detail}")


def cmd_envelope(args, params, executor):
    if args.ratio_min > args.ratio_max:
        raise ValueError(f"--ratio-min {args.ratio_min:g} is above --ratio-max {args.ratio_max:g}")
    ratios = envelope.mass_ratios(args.ratio_min, args.ratio_max, args.points)
    points = envelope.envelope(params, ratios, high_n=args.max_thrust, tol_n=args.tol, margin=args.margin,
                               confirm=not args.no_confirm, executor=executor, progress=not args.no_progress)
    from aerostat_ros.studies import output

    rows = [[f"{p.mass_ratio:.6g}", f"{p.nacelle_mass_kg:.6g}", f"{p.max_thrust_n:.6g}", f"{p.max_speed_mps:.6g}"]
            for p in points]
    csv_path = output.write_csv(args.out / "envelope.csv", envelope.CSV_COLUMNS, rows)
    conf_cols = ["mass_ratio", "below_thrust_n", "below_max_real_per_s", "below_decays", "above_thrust_n",
                 "above_max_real_per_s", "above_grows", "bounded"]
    conf = [[f"{p.mass_ratio:.6g}", f"{p.below_thrust_n:.6g}", f"{p.below_max_real:.6g}", p.below_decays,
             f"{p.above_thrust_n:.6g}", f"{p.above_max_real:.6g}", p.above_grows, p.bounded] for p in points]
    output.write_csv(args.out / "envelope_confirmation.csv", conf_cols, conf)
    png = output.envelope_figure(args.out / "envelope.png", points)
    print(f"stability envelope, {len(points)} mass ratios {ratios[0]:g} .. {ratios[-1]:g} -> {csv_path}, {png}")
    shown = sorted(set(range(0, len(points), max(1, len(points) // 10))) | {len(points) - 1})
    for p in (points[i] for i in shown):
        print(f"  mL/mB {p.mass_ratio:6.3f}  mL {p.nacelle_mass_kg:7.1f} kg  X_T,max {p.max_thrust_n:8.2f} N"
              f"{'' if p.bounded else ' (still stable: lower bound)'}  u {p.max_speed_mps:6.3f} m/s")
    if not args.no_confirm:
        bad = [p.mass_ratio for p in points if p.bounded and not p.confirmed]
        print(f"  time-domain confirmation: {len(points) - len(bad)} of {len(points)} points"
              + (f"; not confirmed at mL/mB = {', '.join(f'{r:g}' for r in bad)}" if bad else ""))
    thrusts = [p.max_thrust_n for p in points]
    monotonic = all(b > a for a, b in zip(thrusts, thrusts[1:]))
    speeds = [p.max_speed_mps for p in points]
    print(f"  C10 {'pass' if monotonic and all(b > a for a, b in zip(speeds, speeds[1:])) else 'FAIL'}: "
          f"X_T,max and its speed increase monotonically with mL/mB")


def cmd_modes(args, params, executor):
    rows = modes.mode_table(params, args.slings, args.masses, args.thrust, executor, progress=not args.no_progress)
    from aerostat_ros.studies import output

    csv_path = output.write_csv(args.out / "modes.csv", modes.CSV_COLUMNS,
                                [[r.sweep, f"{r.value:g}", f"{r.thrust_n:g}", r.mode, r.plane, f"{r.period_s:.6g}",
                                  f"{r.damping_ratio:.6g}", f"{r.real_per_s:.6g}", f"{r.imag_radps:.6g}"]
                                 for r in rows])
    png = output.modes_figure(args.out / "modes.png", rows)
    where = f"trim at X_T = {args.thrust:g} N" if args.thrust > 0 else "hover"
    print(f"modes at {where} -> {csv_path}, {png}\n")
    print(modes.format_table(rows))


def cmd_gust(args, params, executor):
    from aerostat_ros.studies import output

    gust_runs = gust.runs(tuple(args.amplitudes), args.length, args.speed, args.start, args.thrust, args.duration)
    results = gust.run_all_gusts(params, gust_runs, executor, progress=not args.no_progress)
    for run, data in results:
        if "fault" in data:
            print(f"{run.axis}, {run.amplitude_mps:g} m/s: stopped by a model fault, left out: {data['fault']}",
                  file=sys.stderr)
    csv_path = output.write_csv(args.out / "gust.csv", *gust.rows(results))
    png = output.gust_figure(args.out / "gust.png", {a: c for a, (_, c) in gust.AXES.items()}, results)
    print(f"1 - cosine gusts, d_m = {args.length:g} m at {args.speed:g} m/s, {len(gust_runs)} runs -> {csv_path}, "
          f"{png}")
    for run, data in results:
        if "fault" not in data:
            channels = [c for c in gust.AXES[run.axis][1] if c not in ("z", "tension")]
            peaks = ", ".join(f"{c} {gust.peak_response(data, c, run.start_s):.3g}" for c in channels)
            span = np.ptp(data["tension"])
            print(f"  {run.axis:18s} {run.amplitude_mps:4g} m/s: peaks {peaks}; tension range {span:.4g} N")


def cmd_turbulence(args, params, executor):
    from aerostat_ros.studies import output

    if args.seeds < 1:
        raise UsageError(f"--seeds must be >= 1, got {args.seeds}")
    run = turbulence.TurbulenceRun(WindConfig(mean_ned_mps=tuple(args.mean_wind), turbulence=args.level),
                                   args.duration, args.thrust)
    results = turbulence.sweep(params, run, range(args.seeds), executor, progress=not args.no_progress)
    faults = [r for r in results if "fault" in r]
    for r in faults:
        print(f"seed {r['seed']}: stopped by a model fault, left out: {r['fault']}", file=sys.stderr)
    csv_path = output.write_csv(args.out / "turbulence.csv", *turbulence.rows(results))
    png = output.turbulence_figure(args.out / "turbulence.png", results, turbulence.STATS)
    print(f"{args.level} turbulence, mean wind {args.mean_wind} m/s NED, {args.seeds} seeds x {args.duration:g} s"
          f" -> {csv_path}, {png}")
    for name, (mean, p95) in turbulence.summary(results).items():
        print(f"  {name:16s} mean {mean:9.4g}   p95 over seeds {p95:9.4g}")


def cmd_closed_loop(args, params, executor):
    from aerostat_ros.studies import output

    if args.ratio_min > args.ratio_max:
        raise ValueError(f"--ratio-min {args.ratio_min:g} is above --ratio-max {args.ratio_max:g}")
    ratios = envelope.mass_ratios(args.ratio_min, args.ratio_max, args.points)
    points = closed_loop.closed_loop_envelope(params, ratios, args.max_force, executor, not args.no_progress)
    csv_path = output.write_csv(args.out / "closed_loop.csv", *closed_loop.rows(points))
    output.write_csv(args.out / "closed_loop_speeds.csv", *closed_loop.speed_rows(points))
    png = output.closed_loop_figure(args.out / "closed_loop.png", points)
    print(f"closed-loop envelope, {len(points)} mass ratios {ratios[0]:g} .. {ratios[-1]:g} -> {csv_path}, {png}")
    for p in points:
        print(f"  mL/mB {p.mass_ratio:6.3f}  reachable {p.reachable_speed_mps:5.2f} m/s  open loop stable to "
              f"{p.open_loop_max_speed_mps:5.2f}  closed loop to {p.closed_loop_max_speed_mps:5.2f} m/s"
              f"  least damping {p.least_damping:.3f}")
    everywhere = all(p.stable_everywhere for p in points)
    print(f"  closed loop stable at every reachable speed for every mass ratio: {'yes' if everywhere else 'NO'}")


def cmd_rl_eval(args, params, executor):
    from aerostat_ros.gym import evaluation
    from aerostat_ros.studies import output

    if args.params:
        raise UsageError("rl-eval flies a preset (--preset), not a parameter file")
    policies = list(args.policy) + (list(evaluation.BASELINES) if args.baselines else [])
    if not policies:
        raise UsageError("give --policy MODULE:CALLABLE and/or --baselines")
    regimes = list(evaluation.WIND_REGIMES) if args.regime == ["all"] else args.regime
    bad = [r for r in regimes if r not in evaluation.WIND_REGIMES]
    if bad:
        raise UsageError(f"unknown wind regime(s) {bad}; known: {list(evaluation.WIND_REGIMES)} or all")
    if args.chunk < 1:
        raise UsageError(f"--chunk must be >= 1, got {args.chunk}")
    results = []
    for spec in policies:
        for regime in regimes:
            results.append(evaluation.evaluate(spec, args.suite, regime, args.task, executor, not args.no_progress,
                                               args.chunk, args.episode_s, args.action_mode))
    csv_path = output.write_csv(args.out / "rl_eval.csv", evaluation.SuiteScore.ROW, [r.row() for r in results])
    rows = []
    for r in results:
        header, part = evaluation.episode_rows(r)
        rows += part
    output.write_csv(args.out / "rl_eval_episodes.csv", header, rows)
    png = evaluation.twr_figure(args.out / "rl_eval.png", results,
                                f"{args.task.replace('_', ' ')}, suite {args.suite} "
                                f"({len(results[0].episodes)} episodes of {args.episode_s / 3600:g} h)")
    print(evaluation.format_table(results))
    print(f"-> {csv_path}, {png}")


def cmd_endurance(args, params, executor):
    from aerostat_ros.energy.config import energy_config_from
    from aerostat_ros.studies import output

    energy = energy_values(args.energy)
    dates = [instant(d) for d in args.date]
    for d in dates:
        energy_config_from({**energy, "start_time_utc": d})          # every value checked before a flight
    runs = endurance.sweep(params, args.latitude, args.longitude, dates, args.wind, args.hours, energy, executor,
                           not args.no_progress)
    where = f"{args.latitude:g} deg N, {args.longitude:g} deg E, {params.altitude_m / 1000:g} km"
    if len(runs) == 1:
        r = runs[0]
        csv_path = output.write_csv(args.out / "endurance.csv", endurance.CSV_COLUMNS, r.series.tolist())
        png = output.endurance_figure(args.out / "endurance.png", r, where)
    else:
        csv_path = output.write_csv(args.out / "endurance_sweep.csv", endurance.SWEEP_COLUMNS,
                                    [[run.summary()[c] for c in endurance.SWEEP_COLUMNS] for run in runs])
        png = output.endurance_sweep_figure(args.out / "endurance_sweep.png", runs, where)
    print(f"endurance at {where}, {args.hours:g} h, {len(runs)} flight(s) -> {csv_path}, {png}")
    days = args.hours / 24.0
    per = "a day" if days >= 1.0 else f"in the {args.hours:g} h"
    scale = 1.0 / days if days >= 1.0 else 1.0
    for r in runs:
        s = r.summary()
        reserve = (f"reserve reached at {s['reserve_reached_h']:.1f} h" if math.isfinite(s["reserve_reached_h"])
                   else "reserve never reached")
        print(f"  {s['date_utc'][:16]}  wind {s['wind_speed_mps']:4.1f} m/s: {'held' if s['held'] else 'LOST'} "
              f"(max {s['max_distance_m']:.0f} m), lowest charge {100 * s['min_state_of_charge']:.0f} %, {reserve}; "
              f"{per}: solar {scale * s['solar_kwh']:.1f} kWh in ({scale * s['curtailed_kwh']:.1f} curtailed), "
              f"thrusters {scale * s['thrusters_kwh']:.1f} and hotel {scale * s['hotel_kwh']:.1f} kWh out"
              + (f"; {r.fault}" if r.fault else ""))
    for date, wind in endurance.largest_wind_held(runs).items():
        print(f"  largest wind held through the flight from {date[:10]}: "
              + (f"{wind:g} m/s" if math.isfinite(wind) else "none of those flown"))


COMMANDS = {"responses": cmd_responses, "envelope": cmd_envelope, "modes": cmd_modes, "gust": cmd_gust,
            "turbulence": cmd_turbulence, "closed-loop": cmd_closed_loop, "rl-eval": cmd_rl_eval,
            "endurance": cmd_endurance}


def main(argv=None):
    try:
        args = parser().parse_args(argv)
        if args.workers is not None and args.workers < 1:
            raise UsageError(f"--workers must be >= 1, got {args.workers}")
        params = load_model_params(args)
        start = time.perf_counter()
        if args.scheduler is not None and args.executor != "dask":
            raise UsageError("--scheduler needs --executor dask")
        with make_executor(args.executor, args.workers, args.scheduler) as executor:
            COMMANDS[args.command](args, params, executor)
        print(f"({args.command}: {time.perf_counter() - start:.1f} s wall, executor {args.executor})")
    except UsageError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    except (ParameterError, ValueError, OSError, ModelFault) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
