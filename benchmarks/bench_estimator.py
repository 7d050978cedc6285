"""Benchmark of the navigation filter (not a test): prints figures, ends with one JSON line.

  accuracy        600 s of station keeping flown on the estimate (demo_15m, default sensor noise, a 1.5 m/s wind
                  from the east with light Dryden turbulence, seed 1), the estimate against the truth after the first
                  60 s: RMS and p95 of the horizontal and vertical position, the velocity and the attitude errors
                  (goals: position RMS <= 1.5 m horizontally and <= 1 m vertically; attitude RMS <= 0.5 deg)
  station keeping 600 s in a steady 1.5 m/s wind on the estimate and on the truth, side by side: the fraction of time
                  within 5 m of the station by the truth (goal on the estimate: >= 99 %), RMS
  cost            the estimator's time per IMU sample, in process (goal: median <= 50 us), alone and with the Estimate
                  built (what the node publishes), and per reading of the other sensors
  stack CPU       sim, allocator and controller at real time, the controller on the truth, against the same with the
                  estimator and the controller on the estimate: the processes' CPU share (alternating runs)

  python benchmarks/bench_estimator.py [--quick]      (--quick: 120 s flights, no stack runs)
"""

import json
import math
from dataclasses import replace
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from aerostat_ros import frames
from aerostat_ros.control.controller import PositionSetpoint, StationKeepingController
from aerostat_ros.control.design import design, max_forward_speed
from aerostat_ros.estimation.ekf import FilterConfig
from aerostat_ros.estimation.estimator import Estimator
from aerostat_ros.model.dynamics import Model
from aerostat_ros.model.params import preset
from aerostat_ros.model.state import EULER, POSITION, VELOCITY, X_N, Y_E
from aerostat_ros.model.wind import WindConfig
from aerostat_ros.sensors.suite import SensorConfig, SensorSuite
from aerostat_ros.sim.closed_loop import fly

SETTLE_S = 60.0
WIND = (0.0, -1.5, 0.0)               # 1.5 m/s from the east


class RecordingEstimator(Estimator):
    """An Estimator that keeps the GNSS fixes it is given (for the receiver's own error)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.fixes = []

    def add(self, sensor, reading, now_s=None):
        if sensor == "gnss":
            self.fixes.append(reading)
        return super().add(sensor, reading, now_s)


def flight(params, schedule, wind, duration_s, on_estimate=True, physics_rate_hz=200.0, gnss_sigma_m=None):
    """A station-keeping flight; ``gnss_sigma_m`` (horizontal, vertical): another receiver, the filter told."""
    c = StationKeepingController(schedule)
    c.set_position(PositionSetpoint((0.0, 0.0, 0.0), 0.0))
    if not on_estimate:
        return fly(params, c, duration_s, wind=wind, physics_rate_hz=physics_rate_hz), None
    config, filter_config = SensorConfig(), FilterConfig()
    if gnss_sigma_m is not None:
        h, v = gnss_sigma_m
        config = replace(config, gnss=replace(config.gnss, horizontal_sigma_m=h, vertical_sigma_m=v))
        filter_config = replace(filter_config, gnss_error_sigma_m=(h, h, v))
    est = RecordingEstimator(filter_config)
    suite = SensorSuite(config, params.altitude_m, params.gravity_mps2)
    return fly(params, c, duration_s, wind=wind, physics_rate_hz=physics_rate_hz, sensors=suite,
               estimator=est), est


def receiver_error(f, est):
    """The fixes' own horizontal error against the truth (the antenna's true position at each fix's stamp), RMS
    after the settling time: what no filter without another absolute reference can remove."""
    index = {round(t, 6): k for k, t in enumerate(f.t)}
    errs = []
    for r in est.fixes:
        k = index.get(round(r.t_s, 6))
        if k is None or r.t_s < SETTLE_S:
            continue
        x = f.states[k]
        antenna = x[POSITION] + frames.quat_to_matrix(frames.quat_from_euler_zyx(*x[EULER])) @ np.array(
            est.nav.config.gnss_antenna_frd_m)
        errs.append(math.hypot(*(np.asarray(r.position_ned_m) - antenna)[:2]))
    return float(np.sqrt(np.mean(np.square(errs)))) if errs else math.nan


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def errors(f):
    """Estimate less truth after the settling time: horizontal and vertical position, speed error, attitude."""
    late = f.t >= SETTLE_S
    est, true = f.estimates[late], f.states[late]
    dp = est[:, POSITION] - true[:, POSITION]
    dv = np.linalg.norm(est[:, VELOCITY] - true[:, VELOCITY], axis=1)     # body-frame velocity, m/s
    datt = np.degrees(np.abs(wrap(est[:, EULER] - true[:, EULER])))
    out = {}
    for name, e in (("horizontal_m", np.hypot(dp[:, 0], dp[:, 1])), ("vertical_m", np.abs(dp[:, 2])),
                    ("velocity_mps", dv), ("roll_deg", datt[:, 0]), ("pitch_deg", datt[:, 1]),
                    ("yaw_deg", datt[:, 2]), ("attitude_deg", np.linalg.norm(datt, axis=1))):
        out[name] = {"rms": float(np.sqrt(np.mean(e ** 2))), "p95": float(np.percentile(e, 95))}
    return out


def keeping(f):
    late = f.t >= SETTLE_S
    d = np.hypot(f.states[late, X_N], f.states[late, Y_E])
    return {"within_5m": float(np.mean(d < 5.0)), "rms_m": float(np.sqrt(np.mean(d ** 2))),
            "p95_m": float(np.percentile(d, 95))}


def cost_per_sample(params, seconds=60.0):
    """Time of each Estimator.add in process, by sensor, over the still vehicle's readings."""
    from aerostat_ros.sim.engine import SimEngine

    e = SimEngine(params, 200.0)
    e.attach_sensors(SensorSuite(SensorConfig(), params.altitude_m, params.gravity_mps2))
    frames_ = []
    for _ in range(int(seconds * 50)):
        e.step(4)
        frames_.append(e.sensors.take_ready(e.t_s))
    est = Estimator()
    times = {}
    for frame in frames_:
        for sensor, r in frame:
            t0 = time.perf_counter()
            est.add(sensor, r)
            t1 = time.perf_counter()
            times.setdefault(sensor, []).append(t1 - t0)
            if sensor == "imu":
                est.estimate()
                times.setdefault("imu + estimate()", []).append(time.perf_counter() - t0)
    return {k: {"median_us": statistics.median(v) * 1e6, "p95_us": float(np.percentile(v, 95)) * 1e6}
            for k, v in times.items()}


def stack_cpu(seconds=10.0, rounds=2):
    """CPU share (sum over the processes) of sim + allocator + controller at real time, on the truth, against the
    same with the estimator and the controller on the estimate; alternating runs."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from ros_bench_env import cpu_seconds  # noqa: E402
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "test"))
    from ros_helpers import NodeProcess  # noqa: E402

    def run(with_estimator):
        t = ["-p", "use_sim_time:=true"]
        procs = [NodeProcess("aerostat_ros.nodes.sim_node", ["-p", "start_armed:=true"]),
                 NodeProcess("aerostat_ros.nodes.allocator_node", t),
                 NodeProcess("aerostat_ros.nodes.controller_node",
                             t + ["-p", f"state_source:={'estimate' if with_estimator else 'truth'}"])]
        if with_estimator:
            procs.append(NodeProcess("aerostat_ros.nodes.estimator_node", t))
        try:
            time.sleep(8.0)                                   # started, compiled caches loaded, settled
            c0 = [cpu_seconds(p.proc.pid) for p in procs]
            w0 = time.monotonic()
            time.sleep(seconds)
            dt = time.monotonic() - w0
            return [(cpu_seconds(p.proc.pid) - c) / dt for p, c in zip(procs, c0)]
        finally:
            for p in reversed(procs):
                p.stop()

    without, with_ = [], []
    for _ in range(rounds):
        without.append(run(False))
        with_.append(run(True))
    return {"without": [float(np.mean(col)) for col in zip(*without)],
            "with": [float(np.mean(col)) for col in zip(*with_)]}


def main():
    quick = "--quick" in sys.argv
    duration = 120.0 if quick else 600.0
    params = preset("demo_15m")
    model = Model(params)
    schedule = design(model, np.linspace(0.0, max_forward_speed(model, 200.0), 9))
    out = {}
    print(f"demo_15m at {params.altitude_m:g} m, {duration:g} s flights (the first {SETTLE_S:g} s left out)")

    turbulent = WindConfig(mean_ned_mps=WIND, turbulence="light", seed=1)
    for label, sigma in (("NEO-M9N (2.0 m CEP, the default)", None), ("a 1.0 m CEP receiver", (0.85, 1.5))):
        f, est = flight(params, schedule, turbulent, duration, gnss_sigma_m=sigma)
        a = errors(f)
        a["receiver_horizontal_rms_m"] = receiver_error(f, est)
        out["accuracy" if sigma is None else "accuracy_1m_cep"] = a
        print(f"accuracy, on the estimate, 1.5 m/s wind + light turbulence, {label}:")
        for k, v in a.items():
            if isinstance(v, dict):
                print(f"  {k:14s} RMS {v['rms']:7.3f}  p95 {v['p95']:7.3f}")
        print(f"  the fixes' own horizontal error: RMS {a['receiver_horizontal_rms_m']:.3f} m (the floor)")
        print(f"  goals: horizontal RMS <= 1.5 m ({'met' if a['horizontal_m']['rms'] <= 1.5 else 'MISSED'}), "
              f"vertical RMS <= 1 m ({'met' if a['vertical_m']['rms'] <= 1.0 else 'MISSED'}), attitude RMS <= 0.5 "
              f"deg ({'met' if a['attitude_deg']['rms'] <= 0.5 else 'MISSED'})")
        print(f"  estimator counters: {est.counters()}")

    steady = WindConfig(mean_ned_mps=WIND)
    on_est, _ = flight(params, schedule, steady, duration)
    on_truth, _ = flight(params, schedule, steady, duration, on_estimate=False)
    out["station_keeping"] = {"estimate": keeping(on_est), "truth": keeping(on_truth)}
    s = out["station_keeping"]
    print("station keeping, steady 1.5 m/s wind, by the truth:")
    for k in ("estimate", "truth"):
        print(f"  on the {k:8s}: within 5 m {100 * s[k]['within_5m']:6.2f} %, RMS {s[k]['rms_m']:.2f} m, "
              f"p95 {s[k]['p95_m']:.2f} m")
    print(f"  goal on the estimate >= 99 % ({'met' if s['estimate']['within_5m'] >= 0.99 else 'MISSED'})")

    out["cost"] = cost_per_sample(params)
    c = out["cost"]
    print("cost per reading (Estimator.add: the fusion up to the horizon and the output step; then with the Estimate "
          "built, as the node does):")
    for k, v in c.items():
        print(f"  {k:16s} median {v['median_us']:7.1f} us  p95 {v['p95_us']:7.1f} us")
    print(f"  goal IMU median <= 50 us ({'met' if c['imu']['median_us'] <= 50.0 else 'MISSED'})")

    if not quick:
        cpu = stack_cpu()
        out["stack_cpu"] = cpu
        names = ["sim", "allocator", "controller", "estimator"]
        print("stack CPU at real time (share of one core):")
        print("  without: " + ", ".join(f"{n} {100 * v:.1f} %" for n, v in zip(names, cpu["without"]))
              + f"; total {100 * sum(cpu['without']):.1f} %")
        print("  with:    " + ", ".join(f"{n} {100 * v:.1f} %" for n, v in zip(names, cpu["with"]))
              + f"; total {100 * sum(cpu['with']):.1f} %")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
