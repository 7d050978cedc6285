"""Benchmark of the sensors' cost in the aerostat_sim node (not a test): prints figures, ends with one JSON line.

  the sim process's CPU share in real time (200 Hz physics) with every sensor on at its default rate against every
  sensor off (goal: at most 10 % more), and the as-fast-as-possible real-time factor on against off (goal: at
  least 0.8 of it), in alternating runs so both see the same machine;
  the sensor models alone: microseconds per sample of each, in process.
"""

import json
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_sim_node import DIAG, ODOM, NodeProcess, Probe, stamp  # noqa: E402
from bench_sim_node import cpu_share as sim_cpu_share  # noqa: E402

import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402

OFF = {f"{s}_enabled": False for s in ("imu", "gnss", "baro", "mag")}


def start(sensors_on: bool, **params):
    params = {"start_armed": True, **params, **({} if sensors_on else OFF)}
    args = []
    for k, v in params.items():
        args += ["-p", f"{k}:={str(v).lower() if isinstance(v, bool) else v}"]
    return NodeProcess("aerostat_ros.nodes.sim_node", args)


def cpu_share(probe, sensors_on, seconds=8.0):
    return sim_cpu_share(probe, seconds, **({} if sensors_on else OFF))


def fastest_factor(probe, sensors_on, seconds=6.0):
    sim = start(sensors_on, real_time_factor=0.0)
    try:
        probe.messages[ODOM] = []
        assert probe.wait_for(lambda: len(probe.messages[ODOM]) >= 50, 30)
        probe.spin_for(1.0)
        w0, m0 = probe.messages[ODOM][-1]
        probe.spin_for(seconds)
        w1, m1 = probe.messages[ODOM][-1]
        return (stamp(m1) - stamp(m0)) / (w1 - w0)
    finally:
        sim.stop()


def model_costs(samples=2000):
    """Microseconds per sample of each sensor model (the engine's hook: state in, reading queued)."""
    import numpy as np

    from aerostat_ros.model.state import STATE_SIZE, make_state
    from aerostat_ros.sensors.suite import SENSORS, SensorConfig, SensorSuite

    out = {}
    for name in SENSORS:
        suite = SensorSuite(SensorConfig(enabled=(name,)), 0.0, 9.80665)
        x = make_state(u=1.0, r=0.01)
        for k in range(200):                  # warm: numba's cached kernels load on the first call
            suite.sample(suite.next_due_s, x, lambda: np.zeros(STATE_SIZE))
        t0 = time.perf_counter()
        for k in range(samples):
            suite.sample(suite.next_due_s, x, lambda: np.zeros(STATE_SIZE))
        out[name] = 1e6 * (time.perf_counter() - t0) / samples
    return out


def main():
    rounds = int(os.environ.get("BENCH_ROUNDS", "2"))
    rclpy.init()
    probe = Probe("bench_sensors_probe")
    probe.listen(Odometry, ODOM)
    probe.listen(DiagnosticArray, DIAG)
    cpu = {True: [], False: []}
    rtf = {True: [], False: []}
    try:
        for _ in range(rounds):
            for on in (False, True):
                cpu[on].append(cpu_share(probe, on))
                rtf[on].append(fastest_factor(probe, on))
    finally:
        probe.destroy()
        rclpy.shutdown()
    cpu_off, cpu_on = statistics.median(cpu[False]), statistics.median(cpu[True])
    rtf_off, rtf_on = statistics.median(rtf[False]), statistics.median(rtf[True])
    costs = model_costs()
    print(f"real time, 200 Hz physics: CPU {100 * cpu_off:.1f} % of a core with the sensors off, "
          f"{100 * cpu_on:.1f} % on: +{100 * (cpu_on / cpu_off - 1):.0f} % (goal <= +10 %)")
    print(f"as fast as possible: real-time factor {rtf_off:.1f} off, {rtf_on:.1f} on: "
          f"{rtf_on / rtf_off:.2f} of it (goal >= 0.8)")
    print("sensor models, us per sample: " + ", ".join(f"{k} {v:.1f}" for k, v in costs.items()))
    print(json.dumps({"cpu_share_sensors_off": round(cpu_off, 3), "cpu_share_sensors_on": round(cpu_on, 3),
                      "cpu_increase": round(cpu_on / cpu_off - 1, 3), "rtf_sensors_off": round(rtf_off, 1),
                      "rtf_sensors_on": round(rtf_on, 1), "rtf_ratio": round(rtf_on / rtf_off, 3),
                      "model_us_per_sample": {k: round(v, 1) for k, v in costs.items()}}))


if __name__ == "__main__":
    main()
