"""Benchmark of the reference controller (a benchmark, not a test): closed-loop flights of demo_15m in sim time,
as fast as possible and deterministic (engine + allocator + controller in one process, aerostat_ros.control.
closed_loop), 600 s each.  Prints figures, ends with one JSON line.

  station keeping  calm; a 1.5 m/s steady wind; that wind plus light and plus moderate Dryden turbulence
                   (MIL-F-8785C at the preset's altitude, seed 1): horizontal error RMS and p95, the fraction of time
                   within 2, 5 and 10 m of the target (after the first 60 s), mean total thrust
                   (goals: >= 99 % within 5 m in the steady wind, >= 95 % with turbulence)
  path             a 4-waypoint square of 200 m sides at 1.5 m/s: cross-track p95 (goal <= 3 m), every waypoint
                   reached, time
  cost             controller update time per call (goal <= 100 us)
"""

import json
import math
import os
import sys
import time

import numpy as np

from aerostat_ros.sim.closed_loop import fly
from aerostat_ros.control.controller import Mode, PathSetpoint, PositionSetpoint, StationKeepingController
from aerostat_ros.control.design import design, max_forward_speed
from aerostat_ros.control.scores import cross_track_m
from aerostat_ros.model.dynamics import Model
from aerostat_ros.model.params import preset
from aerostat_ros.model.state import STATE_SIZE, X_N, Y_E
from aerostat_ros.model.wind import WindConfig

DURATION_S = 600.0
SETTLE_S = 60.0
WIND = (0.0, -1.5, 0.0)               # 1.5 m/s from the east
SQUARE = ((200.0, 0.0, 0.0), (200.0, 200.0, 0.0), (0.0, 200.0, 0.0), (0.0, 0.0, 0.0))


def station_keeping(params, schedule, wind):
    c = StationKeepingController(schedule)
    c.set_position(PositionSetpoint((0.0, 0.0, 0.0), 0.0))
    f = fly(params, c, DURATION_S, wind=wind)
    late = f.t >= SETTLE_S
    d = np.hypot(f.states[late, X_N], f.states[late, Y_E])
    return {"rms_m": float(np.sqrt(np.mean(d ** 2))), "p95_m": float(np.percentile(d, 95)),
            "within_2m": float(np.mean(d < 2)), "within_5m": float(np.mean(d < 5)),
            "within_10m": float(np.mean(d < 10)),
            "mean_thrust_n": float(f.thrust_n[late].sum(axis=1).mean()),
            "saturated": float(np.mean([o.saturated for o in f.outputs])),
            "update_us": f.update_s * 1e6}


def path(params, schedule):
    c = StationKeepingController(schedule)
    c.set_path(PathSetpoint(SQUARE, 1.5), np.zeros(STATE_SIZE))
    done = {}

    def on_sample(t, x, out):
        if out.mode == Mode.POSITION_HOLD and "t" not in done:
            done["t"] = t
    f = fly(params, c, 800.0, on_sample=on_sample)
    reached = sorted({o.path_index for o in f.outputs if o.path_index >= 0})
    xt = cross_track_m(f.states[:, [X_N, Y_E]][f.t <= done.get("t", f.t[-1])],
                       [(0.0, 0.0)] + [s[:2] for s in SQUARE])
    return {"cross_track_p95_m": float(np.percentile(xt, 95)), "cross_track_max_m": float(xt.max()),
            "waypoints_reached": len(reached) if "t" not in done else len(SQUARE), "time_s": done.get("t", math.nan)}


def main():
    params = preset("demo_15m")
    model = Model(params)
    t0 = time.perf_counter()
    schedule = design(model, np.linspace(0.0, max_forward_speed(model, 200.0), 9))
    design_s = time.perf_counter() - t0
    cases = {"calm": None, "steady 1.5 m/s": WindConfig(mean_ned_mps=WIND),
             "steady + light": WindConfig(mean_ned_mps=WIND, turbulence="light", seed=1),
             "steady + moderate": WindConfig(mean_ned_mps=WIND, turbulence="moderate", seed=1)}
    results, updates = {}, []
    print(f"demo_15m at {params.altitude_m:g} m, {DURATION_S:g} s each (the first {SETTLE_S:g} s left out); "
          f"gain schedule designed in {design_s:.2f} s")
    for name, wind in cases.items():
        r = station_keeping(params, schedule, wind)
        updates.append(r.pop("update_us"))
        results[name] = r
        print(f"  {name:18s} RMS {r['rms_m']:7.2f} m  p95 {r['p95_m']:7.2f} m  within 2/5/10 m "
              f"{100 * r['within_2m']:5.1f} / {100 * r['within_5m']:5.1f} / {100 * r['within_10m']:5.1f} %  "
              f"thrust {r['mean_thrust_n']:6.1f} N  saturated {100 * r['saturated']:4.1f} %")
    pr = path(params, schedule)
    print(f"  path, 200 m square at 1.5 m/s: cross-track p95 {pr['cross_track_p95_m']:.2f} m (goal <= 3), max "
          f"{pr['cross_track_max_m']:.2f} m, {pr['waypoints_reached']} of 4 waypoints, {pr['time_s']:.0f} s")
    up = np.concatenate(updates)
    print(f"  controller update: median {np.median(up):.0f} us, p95 {np.percentile(up, 95):.0f} us (goal <= 100)")
    print(json.dumps({"station_keeping": results, "path": pr, "update_us_median": float(np.median(up)),
                      "update_us_p95": float(np.percentile(up, 95)), "cores": os.cpu_count()}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
