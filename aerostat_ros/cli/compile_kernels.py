"""Compile the numba kernels into their on-disk caches: the physics (RK4 and the derivative), the allocator's, the
sensors', the navigation filter's and the Gymnasium batch's.
`make` runs it once after installing, so the first node that starts loads them instead of waiting for the compiler
(15-20 s on this project's VM, past a client's time-out)."""

from __future__ import annotations

import time


def main():
    t0 = time.monotonic()
    from aerostat_ros.model.params import AerostatParams
    from aerostat_ros.sensors.suite import SensorConfig, SensorSuite
    from aerostat_ros.sim.engine import SimEngine

    params = AerostatParams()
    engine = SimEngine(params)                   # compiles the derivative and the RK4 steps
    engine.attach_sensors(SensorSuite(SensorConfig(), params.altitude_m, params.gravity_mps2))
    engine.step(40)                              # and every sensor's sample path
    from aerostat_ros.estimation import kernels

    kernels.warm()                               # the filter's prediction, updates and output
    from aerostat_ros.gym.batch import warm

    warm()                                       # the allocation, and the batch's step and observation
    print(f"numba kernels compiled or loaded in {time.monotonic() - t0:.1f} s")


if __name__ == "__main__":
    main()
