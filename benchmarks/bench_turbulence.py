"""Benchmark of the turbulence study (a benchmark, not a test): 200 seeds x 600 s of moderate Dryden turbulence,
demo_15m drifting in a 1.5 m/s wind, run serially, on the process pool and on a 2-worker Dask LocalCluster, in
the same run.  The target: each parallel sweep >= 1.6x the serial one on 2 cores, and every result equal to the
serial one.  Prints figures, ends with one JSON line.  Each figure is given twice: the whole (pool or cluster
start-up included) and the sweep on a started, warmed pool (its workers have loaded the compiled kernel)."""

import json
import os
import sys
import time

from aerostat_ros.model.params import preset
from aerostat_ros.model.wind import WindConfig
from aerostat_ros.studies import turbulence
from aerostat_ros.studies.parallel import make_executor

SEEDS = int(os.environ.get("BENCH_SEEDS", 200))
DURATION_S = 600.0


def timed(kind, params, run, seeds):
    """(whole s, sweep s, results)."""
    t0 = time.perf_counter()
    with make_executor(kind, 2) as executor:
        short = turbulence.TurbulenceRun(run.config, 1.0)
        turbulence.sweep(params, short, range(4), executor)         # start and warm every worker
        t1 = time.perf_counter()
        results = turbulence.sweep(params, run, seeds, executor)
        t2 = time.perf_counter()
    return time.perf_counter() - t0, t2 - t1, results


def main():
    params = preset("demo_15m")
    run = turbulence.TurbulenceRun(WindConfig(mean_ned_mps=(0.0, -1.5, 0.0), turbulence="moderate"), DURATION_S)
    seeds = range(SEEDS)
    turbulence.sweep(params, run, [0])                 # warm the numba cache
    _, serial_s, serial = timed("serial", params, run, seeds)
    process_whole, process_s, on_pool = timed("process", params, run, seeds)
    dask_whole, dask_s, on_dask = timed("dask", params, run, seeds)
    equal = on_pool == serial and on_dask == serial
    print(f"cores: {os.cpu_count()}; {SEEDS} seeds x {DURATION_S:g} s, moderate turbulence")
    print(f"  serial          sweep {serial_s:7.2f} s")
    print(f"  process pool    sweep {process_s:7.2f} s   x{serial_s / process_s:.2f} (target >= 1.6); "
          f"with start-up {process_whole:.2f} s")
    print(f"  Dask, 2 procs   sweep {dask_s:7.2f} s   x{serial_s / dask_s:.2f} (target >= 1.6); "
          f"with start-up {dask_whole:.2f} s")
    print(f"  results equal to the serial run: {equal}")
    print(json.dumps({"seeds": SEEDS, "serial_s": round(serial_s, 3), "process_s": round(process_s, 3),
                      "dask_s": round(dask_s, 3), "process_with_startup_s": round(process_whole, 3),
                      "dask_with_startup_s": round(dask_whole, 3), "process_speedup": round(serial_s / process_s, 3),
                      "dask_speedup": round(serial_s / dask_s, 3), "equal": equal, "cores": os.cpu_count()}))
    return 0 if equal else 1


if __name__ == "__main__":
    sys.exit(main())
