"""A closed loop without ROS, for studies, benchmarks and tests: the simulation engine (model, actuators,
wind), the constrained allocator and the controller, stepped together on sim time.  The same pieces the nodes
run, in one process and deterministic."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aerostat_ros.model.allocation import ConstrainedAllocator
from aerostat_ros.model.params import AerostatParams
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


def fly(params: AerostatParams, controller: StationKeepingController, duration_s: float, *,
        wind: WindConfig | None = None, physics_rate_hz: float = 100.0, control_rate_hz: float = 10.0,
        initial_state=None, on_sample=None) -> Flight:
    """Fly for duration_s of sim time; ``on_sample(t, x, out)`` may change the setpoints as it goes."""
    import time

    engine = SimEngine(params, physics_rate_hz, command_timeout_s=1e9, initial_state=initial_state,
                       start_armed=True, wind=wind)
    allocator = ConstrainedAllocator(params)
    steps = int(round(physics_rate_hz / control_rate_hz))
    dt_control = steps / physics_rate_hz
    n = int(round(duration_s * control_rate_hz))
    t, states, req, ach, thrust, outs, upd = [], [], [], [], [], [], []
    achieved = None
    for _ in range(n):
        x = engine.x.copy()
        w0 = time.perf_counter()
        out: ControlOutput = controller.update(engine.t_s, x, achieved)
        upd.append(time.perf_counter() - w0)
        alloc = allocator.allocate(out.wrench_frd, dt_control)
        achieved = alloc.achieved
        engine.command(engine.joint_names, alloc.tilt_rad.tolist(), alloc.thrust_n.tolist())
        t.append(engine.t_s)
        states.append(x)
        req.append(out.wrench_frd)
        ach.append(alloc.achieved)
        thrust.append(engine.actuators.thrust_n.copy())
        outs.append(out)
        if on_sample is not None:
            on_sample(engine.t_s, x, out)
        engine.step(steps)
        if engine.fault is not None:
            break
    return Flight(np.array(t), np.array(states), np.array(req), np.array(ach), np.array(thrust), outs,
                  np.array(upd))
