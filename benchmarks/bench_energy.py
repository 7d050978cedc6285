"""Benchmark of the energy models' cost (not a test): prints figures, ends with one JSON line.

  the aerostat_sim node's CPU at real time (200 Hz physics, every sensor on) with the energy models stepping and
  publishing at 2 Hz (the default) against 0.1 Hz (all but off), in alternating runs so both see the same machine
  (goal: at most 5 % more);
  the bare engine in process (no ROS: the strictest reference, its own cost only), the thrusters working against
  a wind, with its power system attached against without;
  one power step alone (the sun, the array, the loads, the battery, the thrust limit), in microseconds;
  a day's budget (docs/energy.md §7), in seconds.
"""

import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from aerostat_ros.energy.budget import budget_table
from aerostat_ros.energy.config import EnergyConfig
from aerostat_ros.energy.system import PowerSystem
from aerostat_ros.model.params import preset
from aerostat_ros.model.wind import WindConfig
from aerostat_ros.sensors.suite import SensorConfig, SensorSuite
from aerostat_ros.sim.engine import SimEngine

SIM_S = 60.0
RUNS = 4
DEFAULT_HZ = EnergyConfig().power_rate_hz




def engine(with_power: bool) -> SimEngine:
    p = preset("stratospheric")
    e = SimEngine(p, 200.0, command_timeout_s=1e9, start_armed=True, wind=WindConfig(mean_ned_mps=(0.0, -3.0, 0.0)))
    e.attach_sensors(SensorSuite(SensorConfig(), p.altitude_m, p.gravity_mps2))
    if with_power:
        e.attach_power(PowerSystem(EnergyConfig(), p.hull_semi_axis_a_m, p.hull_semi_axis_c_m, p.derived.density_kgpm3,
                                   (31.0, 121.4, p.altitude_m)))
    return e


def wall_per_sim_second(with_power: bool) -> float:
    e = engine(with_power)
    steps = int(SIM_S * 200)
    t0 = time.perf_counter()
    for k in range(0, steps, 20):                      # a new command every 0.1 s, as a controller sends them
        thrust = 40.0 + 10.0 * np.sin(0.01 * k + np.arange(4))
        e.command(e.joint_names, [0.3, -0.3, 0.3, -0.3], thrust.tolist())
        e.step(20)
        e.sensors.take_ready(e.t_s)
    return (time.perf_counter() - t0) / SIM_S


def node_shares(rounds: int) -> tuple:
    """The sim node's CPU share at real time, its energy models at the default rate and at 0.1 Hz (medians)."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_sim_node import DIAG, Probe, cpu_share

    rclpy.init()
    probe = Probe("bench_energy_probe")
    probe.listen(DiagnosticArray, DIAG)
    share = {DEFAULT_HZ: [], 0.1: []}
    try:
        for k in range(rounds):
            for rate in (DEFAULT_HZ, 0.1) if k % 2 == 0 else (0.1, DEFAULT_HZ):     # each first in half the rounds
                share[rate].append(cpu_share(probe, power_rate_hz=rate))
    finally:
        probe.destroy()
        rclpy.shutdown()
    return statistics.median(share[DEFAULT_HZ]), statistics.median(share[0.1])


def main():
    on_share, off_share = node_shares(int(os.environ.get("BENCH_ROUNDS", "3")))
    print(f"aerostat_sim at real time: CPU {100 * on_share:.1f} % of a core with the energy models at "
          f"{DEFAULT_HZ:g} Hz, {100 * off_share:.1f} % at 0.1 Hz: {100 * (on_share / off_share - 1):+.1f} % "
          "(goal: at most +5 %)")
    wall_per_sim_second(True), wall_per_sim_second(False)          # compile and warm
    on, off = [], []
    for _ in range(RUNS):
        on.append(wall_per_sim_second(True))
        off.append(wall_per_sim_second(False))
    ratio = statistics.median(on) / statistics.median(off)
    print(f"the bare engine in process, wall time a sim second: with power {1e3 * statistics.median(on):.2f} ms, "
          f"without {1e3 * statistics.median(off):.2f} ms: {100.0 * (ratio - 1.0):+.1f} %")
    p = preset("stratospheric")
    ps = PowerSystem(EnergyConfig(), p.hull_semi_axis_a_m, p.hull_semi_axis_c_m, p.derived.density_kgpm3,
                     (31.0, 121.4, p.altitude_m))
    zero, thrust = np.zeros(3), np.full(4, 50.0)
    ps.step(0.0, zero, zero, zero, zero, thrust, np.zeros(4), thrust)
    n = 5000
    t0 = time.perf_counter()
    for k in range(n):
        ps.step(0.1 * k, zero, zero, zero, zero, thrust, np.zeros(4), thrust)
    step_us = 1e6 * (time.perf_counter() - t0) / n
    print(f"one power step: {step_us:.1f} us ({DEFAULT_HZ * step_us / 1e3:.2f} ms a sim second at {DEFAULT_HZ:g} Hz)")
    t0 = time.perf_counter()
    budget_table()
    budget_s = time.perf_counter() - t0
    print(f"two days' budgets (docs/energy.md §7): {budget_s:.2f} s")
    print(json.dumps({"node_cpu_share_power_default": on_share, "node_cpu_share_power_0_1hz": off_share,
                      "node_cpu_increase": on_share / off_share - 1.0,
                      "engine_with_power_ms_per_sim_s": 1e3 * statistics.median(on),
                      "engine_without_power_ms_per_sim_s": 1e3 * statistics.median(off),
                      "power_cost_ratio": ratio, "power_step_us": step_us, "budget_s": budget_s}))


if __name__ == "__main__":
    main()
