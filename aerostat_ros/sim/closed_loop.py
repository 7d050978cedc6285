"""A closed loop without ROS, for studies, benchmarks and tests: the simulation engine (model, actuators,
wind), the constrained allocator and the controller, stepped together on sim time; optionally the sensors and the
estimator, the controller then flying on the estimate.  The same pieces the nodes run, in one process and
deterministic."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aerostat_ros import frames
from aerostat_ros.model.allocation import ConstrainedAllocator
from aerostat_ros.model.params import AerostatParams
from aerostat_ros.model.state import EULER, POSITION, RATES, VELOCITY
from aerostat_ros.model.wind import WindConfig
from aerostat_ros.sim.engine import SimEngine

from aerostat_ros.control.controller import ControlOutput, StationKeepingController


@dataclass
class Flight:
    """Time histories of a closed-loop flight, at the control rate."""
    t: np.ndarray
    states: np.ndarray            # (n, 16), NED/FRD
    requests: np.ndarray          # (n, 6) the controller's wrench requests
    achieved: np.ndarray          # (n, 6) what the allocator made of them
    thrust_n: np.ndarray          # (n, 4) actual thrusts
    outputs: list                 # ControlOutput per sample
    update_s: np.ndarray          # wall time of each controller update
    estimates: np.ndarray | None = None   # (n, 16) the state the controller flew on, when on an estimate (from
                                          # the estimator's alignment: the samples before it are not flown)
    power: list | None = None             # the power system's report at each sample, when one is attached


def state_of_estimate(estimate, truth) -> np.ndarray:
    """The controller's state (16, NED/FRD) from an estimate (estimation.estimator.Estimate); the nacelle's swing,
    which the vehicle measures at its sling, from the truth."""
    x = truth.copy()
    R = frames.quat_to_matrix(estimate.q_ned_frd)
    x[POSITION] = estimate.position_ned_m
    x[EULER] = frames.euler_zyx_from_quat(estimate.q_ned_frd)
    x[VELOCITY] = R.T @ estimate.velocity_ned_mps
    x[RATES] = estimate.rates_frd_radps
    return x


def fly(params: AerostatParams, controller: StationKeepingController, duration_s: float, *,
        wind: WindConfig | None = None, physics_rate_hz: float = 100.0, control_rate_hz: float = 10.0,
        initial_state=None, on_sample=None, sensors=None, estimator=None, power=None,
        record_every: int = 1) -> Flight:
    """Fly for duration_s of sim time; ``on_sample(t, x, out)`` may change the setpoints as it goes.  ``sensors``
    (a SensorSuite) and ``estimator`` (an Estimator): the readings go to the estimator and the controller flies on
    its estimate (nothing commanded until it is aligned).  ``power`` (an energy.system.PowerSystem): the engine
    steps it, the energy left limits the thrust, the allocator shares a request out within its thrust cap, and its
    reports are kept.  ``record_every``: keep one control
    sample in so many (a flight of days), and the last."""
    import time

    engine = SimEngine(params, physics_rate_hz, command_timeout_s=1e9, initial_state=initial_state,
                       start_armed=True, wind=wind)
    if estimator is not None:
        engine.attach_sensors(sensors)
    if power is not None:
        engine.attach_power(power)
    estimates, reports = [], []
    allocator = ConstrainedAllocator(params)
    steps = int(round(physics_rate_hz / control_rate_hz))
    dt_control = steps / physics_rate_hz
    n = int(round(duration_s * control_rate_hz))
    t, states, req, ach, thrust, outs, upd = [], [], [], [], [], [], []
    achieved = None
    for k in range(n):
        x = engine.x.copy()
        flown = x
        if estimator is not None:
            for sensor, reading in engine.sensors.take_ready(engine.t_s):
                estimator.add(sensor, reading)
            estimate = estimator.estimate()
            if estimate is None:                  # not aligned yet: nothing commanded
                engine.step(steps)
                continue
            flown = state_of_estimate(estimate, x)
            if k % record_every == 0 or k == n - 1:
                estimates.append(flown)
        w0 = time.perf_counter()
        out: ControlOutput = controller.update(engine.t_s, flown, achieved)
        keep = k % record_every == 0 or k == n - 1
        if keep:
            upd.append(time.perf_counter() - w0)
        if power is not None:                     # the budget's thrust cap, as the allocator node takes power/flow's
            allocator.set_thrust_cap(power.report.thrust_cap_n)
        alloc = allocator.allocate(out.wrench_frd, dt_control)
        achieved = alloc.achieved
        engine.command(engine.joint_names, alloc.tilt_rad.tolist(), alloc.thrust_n.tolist())
        if keep:
            t.append(engine.t_s)
            states.append(x)
            req.append(out.wrench_frd)
            ach.append(alloc.achieved)
            thrust.append(engine.actuators.thrust_n.copy())
            outs.append(out)
            if power is not None:
                reports.append(power.report)
        if on_sample is not None:
            on_sample(engine.t_s, x, out)
        engine.step(steps)
        if engine.fault is not None:
            break
    return Flight(np.array(t), np.array(states), np.array(req), np.array(ach), np.array(thrust), outs,
                  np.array(upd), np.array(estimates) if estimator is not None else None,
                  reports if power is not None else None)
