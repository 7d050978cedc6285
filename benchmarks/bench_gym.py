"""Benchmark of the Gymnasium environments (a benchmark, not a test): prints figures, ends with one JSON line.

  single_env_steps_per_s          AerostatEnv, one env-step = 0.1 s of flight (20 RK4 steps at 200 Hz), random wrench
                                  actions through the constrained allocator
  vector_env_steps_per_s_N        AerostatVectorEnv of N = 1, 64, 1024 flights, the same actions, autoreset on
  vector_small_steps_per_s        N = 1024 with wrench actions within +-0.25 (most of them within the thrusters' reach,
                                  as a station-keeping policy's are)
  vector_thrusters_steps_per_s    N = 1024 with raw thruster actions (no allocation)
  vector_energy_steps_per_s       N = 1024 small wrench actions with energy=True and energy_observation=True: each
                                  flight's sun, array and battery stepped every env-step (docs/energy.md)
  energy_cost                     1 - vector_energy over vector_small: the share of the batch's rate the energy
                                  models take (goal <= 0.05)
  raw_kernel_steps_per_s          model.kernel.rk4_batch: 1024 flights, 20 RK4 steps a call (no actuators, wind,
                                  allocation or observation): the physics alone
  kernel_fraction                 the vector env's physics steps per second (env-steps x 20) over the raw kernel's,
                                  at 1024 (goal >= 0.5); the env's target is >= 50 k env-steps/s at 1024

Random actions are the allocator's worst case: almost none of them can be met, so each takes its projected-gradient
iterations.  The figures are the best of a few repeats, after a warm-up (numba's caches and the first reset).
"""

import json
import time

import numpy as np

from aerostat_ros.gym.envs import AerostatEnv, AerostatVectorEnv
from aerostat_ros.model import kernel
from aerostat_ros.model.state import TAU_Z, WRENCH_SIZE

REPEATS = 3
GOAL_STEPS_PER_S = 50_000
GOAL_FRACTION = 0.5
GOAL_ENERGY_COST = 0.05


def best_rate(step, n_calls, per_call):
    """Best of REPEATS of n_calls calls of step(): (items per second)."""
    best = 0.0
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        for _ in range(n_calls):
            step()
        best = max(best, n_calls * per_call / (time.perf_counter() - t0))
    return best


def single_rate(rng) -> float:
    env = AerostatEnv()
    env.reset(seed=0)
    actions = rng.uniform(-1, 1, (4000, 4))
    it = iter(range(10 ** 9))

    def step():
        _, _, terminated, truncated, _ = env.step(actions[next(it) % len(actions)])
        if terminated or truncated:
            env.reset()

    step()
    return best_rate(step, 2000, 1)


def vector_rate(n, rng, action_mode="wrench", bound=1.0, **options) -> float:
    env = AerostatVectorEnv(num_envs=n, action_mode=action_mode, **options)
    env.reset(seed=0)
    n_act = env.batch.n_act
    actions = rng.uniform(-bound, bound, (8, n, n_act))
    it = iter(range(10 ** 9))

    def step():
        env.step(actions[next(it) % len(actions)])

    step()
    return best_rate(step, max(20, 40_000 // n), n)


def raw_kernel_rate(n=1024, steps=20) -> float:
    env = AerostatVectorEnv(num_envs=n)
    env.reset(seed=0)
    b = env.batch
    states, prms = b.x.copy(), b.prm.copy()
    taus = np.zeros((n, WRENCH_SIZE))
    taus[:, TAU_Z] = -1.0
    status, done = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)

    def call():
        kernel.rk4_batch(states, taus, prms, b.spline, b.dt, steps, status, done)

    call()
    return best_rate(call, 40, n * steps)


def main():
    rng = np.random.default_rng(0)
    figures = {"single_env_steps_per_s": single_rate(rng)}
    for n in (1, 64, 1024):
        figures[f"vector_env_steps_per_s_{n}"] = vector_rate(n, rng)
    figures["vector_small_steps_per_s"] = vector_rate(1024, rng, bound=0.25)
    figures["vector_thrusters_steps_per_s"] = vector_rate(1024, rng, "thrusters")
    figures["vector_energy_steps_per_s"] = vector_rate(1024, rng, bound=0.25, energy=True, energy_observation=True)
    figures["energy_cost"] = 1.0 - figures["vector_energy_steps_per_s"] / figures["vector_small_steps_per_s"]
    figures["raw_kernel_steps_per_s"] = raw_kernel_rate()
    figures["kernel_fraction"] = figures["vector_env_steps_per_s_1024"] * 20 / figures["raw_kernel_steps_per_s"]
    print(f"single environment:          {figures['single_env_steps_per_s']:10.0f} env-steps/s")
    for n in (1, 64, 1024):
        print(f"vector environment, N = {n:4d}: {figures[f'vector_env_steps_per_s_{n}']:10.0f} env-steps/s")
    print(f"  N = 1024, wrench within 0.25: {figures['vector_small_steps_per_s']:8.0f} env-steps/s")
    print(f"  N = 1024, thruster actions: {figures['vector_thrusters_steps_per_s']:10.0f} env-steps/s")
    cost = figures["energy_cost"]
    print(f"  N = 1024, within 0.25, energy: {figures['vector_energy_steps_per_s']:7.0f} env-steps/s: the energy "
          f"models take {100 * cost:.1f} % (goal <= {100 * GOAL_ENERGY_COST:.0f} %: "
          f"{'met' if cost <= GOAL_ENERGY_COST else 'NOT met'})")
    print(f"raw batch kernel (N = 1024):  {figures['raw_kernel_steps_per_s'] / 1e6:10.2f} M RK4 steps/s")
    v = figures["vector_env_steps_per_s_1024"]
    print(f"vector env at 1024: {v * 20 / 1e6:.2f} M physics steps/s = {figures['kernel_fraction']:.2f} of the raw "
          f"kernel (goal >= {GOAL_FRACTION}: {'met' if figures['kernel_fraction'] >= GOAL_FRACTION else 'NOT met'});"
          f" {v / 1e3:.1f} k env-steps/s (goal >= {GOAL_STEPS_PER_S / 1e3:.0f} k: "
          f"{'met' if v >= GOAL_STEPS_PER_S else 'NOT met'})")
    print(json.dumps({k: round(v, 3) for k, v in figures.items()}))


if __name__ == "__main__":
    main()
