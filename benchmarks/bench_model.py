"""Benchmark of the physics core (a benchmark, not a test): prints figures, ends with one JSON line.

  rk4_steps_per_s             one trajectory, dt = 0.01 s, C3 input (50 N), steps inside the kernel
  rk4_turbulent_steps_per_s   the same with moderate Dryden turbulence on (the series generated in the timing),
                              and its ratio to the calm figure (target >= 0.8)
  rk4_python_steps_per_s      the same, one Model.step_in_place call per step (how a node drives it)
  batch_scenario_steps_per_s  1000 scenarios stepped together (numba prange over the cores)
  max_rel_err_vs_adaptive     RK4 at dt = 0.01 s against DOP853 (rtol 1e-12) on C3 over 200 s: max over the
                              state channels of max_t |x_rk4 - x_ref| / max_t |x_ref| (each channel by its own peak)
"""

import json
import os
import time

import numpy as np

from aerostat_ros.model import kernel
from aerostat_ros.model.dynamics import Model
from aerostat_ros.model.integrate import simulate
from aerostat_ros.model.turbulence import DrydenTurbulence
from aerostat_ros.model.wind import WindField, WindProfile
from aerostat_ros.model.state import STATE_NAMES, STATE_SIZE, TAU_X, U, WRENCH_SIZE, zero_state


def best_of(fn, repeats=5):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main():
    model = Model()
    tau = np.array([50.0, 0, 0, 0, 0, 0])
    dt = 0.01

    # warm-up (compilation, cached on disk after the first run)
    x = zero_state()
    model.step_in_place(x, tau, dt, 10)

    n = 200_000
    x = zero_state()
    t_kernel = best_of(lambda: model.step_in_place(x, tau, dt, n))
    rk4_steps_per_s = n / t_kernel

    field = WindField(WindProfile.constant((0.0, -1.5, 0.0)), dt_s=dt,
                      turbulence=DrydenTurbulence.for_severity("moderate", 100.0, dt, seed=1, speed_mps=1.5,
                                                                 averaging_length_m=15.0))
    x = zero_state()

    def turbulent():
        model.step_in_place(x, tau, dt, n, wind_series=field.advance(n), profile=field.profile)
    turbulent()
    t_turb = best_of(turbulent)
    rk4_turbulent_steps_per_s = n / t_turb

    n_py = 20_000
    x = zero_state()

    def python_loop():
        for _ in range(n_py):
            model.step_in_place(x, tau, dt, 1)
    rk4_python_steps_per_s = n_py / best_of(python_loop, 3)

    scenarios, batch_steps = 1000, 2000
    rng = np.random.default_rng(0)
    states = np.zeros((scenarios, STATE_SIZE))
    states[:, U] = rng.uniform(0.0, 4.0, scenarios)
    taus = np.zeros((scenarios, WRENCH_SIZE))
    taus[:, TAU_X] = rng.uniform(0.0, 100.0, scenarios)
    prms = np.tile(model.packed, (scenarios, 1))
    status = np.zeros(scenarios, dtype=np.int64)
    done = np.zeros(scenarios, dtype=np.int64)
    kernel.rk4_batch(states.copy(), taus, prms, model.spline, dt, 1, status, done)   # warm-up

    def batch():
        kernel.rk4_batch(states.copy(), taus, prms, model.spline, dt, batch_steps, status, done)
    t_batch = best_of(batch, 3)
    assert np.all(status == kernel.OK)
    batch_rate = scenarios * batch_steps / t_batch

    rk = simulate(model, None, tau, duration_s=200.0, dt=dt)
    ref = simulate(model, None, tau, duration_s=200.0, dt=dt, method="adaptive", rtol=1e-12, atol=1e-14,
                   max_step=0.05)
    peak = np.max(np.abs(ref.states), axis=0)
    err = np.max(np.abs(rk.states - ref.states), axis=0)
    rel = {STATE_NAMES[i]: float(err[i] / peak[i]) for i in range(STATE_SIZE) if peak[i] > 0}
    worst = max(rel, key=rel.get)

    import numba
    print(f"cores: {os.cpu_count()}, numba threads: {numba.get_num_threads()}")
    print(f"RK4, one trajectory, kernel loop:      {rk4_steps_per_s:12,.0f} steps/s   (target >= 50,000)")
    print(f"RK4, the same in moderate turbulence:  {rk4_turbulent_steps_per_s:12,.0f} steps/s   "
          f"({rk4_turbulent_steps_per_s / rk4_steps_per_s:.2f} of calm, target >= 0.80)")
    print(f"RK4, one trajectory, a call per step:  {rk4_python_steps_per_s:12,.0f} steps/s")
    print(f"RK4, {scenarios} scenarios in a batch:     {batch_rate:12,.0f} scenario-steps/s (target >= 2,000,000)")
    print("RK4 dt = 0.01 s vs DOP853 on C3 over 200 s, error / channel peak:")
    for name, value in rel.items():
        print(f"  {name:7s} {value:.2e}")
    print(f"  worst: {worst} {rel[worst]:.2e} (target <= 1e-6)")
    print(json.dumps({
        "rk4_steps_per_s": round(rk4_steps_per_s),
        "rk4_turbulent_steps_per_s": round(rk4_turbulent_steps_per_s),
        "turbulent_over_calm": round(rk4_turbulent_steps_per_s / rk4_steps_per_s, 3),
        "rk4_python_steps_per_s": round(rk4_python_steps_per_s),
        "batch_scenario_steps_per_s": round(batch_rate),
        "max_rel_err_vs_adaptive": rel[worst],
        "max_rel_err_channel": worst,
        "max_rel_err_u": rel["u"],
    }))


if __name__ == "__main__":
    main()
