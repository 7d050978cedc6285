"""Actuator model of the four thrusters: thrust saturation and first-order lag, tilt-rate limit."""

import math

import numpy as np

from .params import AerostatParams
from .thrusters import THRUSTER_COUNT, wrap_angle_rad, wrench_from_thrusters


class ThrusterActuators:
    """Actual thrusts and tilts following commanded ones.

    Per step of dt: the thrust target is clipped to [0, thrust_max_n] and followed with the exact
    discretisation of a first-order lag (time constant thrust_time_constant_s; 0 = immediate); the tilt moves
    towards its command at no more than tilt_rate_limit_radps, the short way round (a thruster turns freely
    about its radial axis, so -3.1 rad is 0.08 rad from +3.1 rad); tilts are kept in [-pi, pi].
    """

    def __init__(self, params: AerostatParams):
        self.thrust_max_n = params.thrust_max_n
        self.tilt_rate_limit_radps = params.tilt_rate_limit_radps
        self.time_constant_s = params.thrust_time_constant_s
        self.arm_m = params.derived.thruster_arm_m
        self.reset()

    def reset(self):
        self.thrust_n = np.zeros(THRUSTER_COUNT)
        self.tilt_rad = np.zeros(THRUSTER_COUNT)
        self.tilt_rate_radps = np.zeros(THRUSTER_COUNT)

    def step(self, thrust_cmd_n, tilt_cmd_rad, dt: float):
        target = np.clip(thrust_cmd_n, 0.0, self.thrust_max_n)
        if self.time_constant_s > 0.0:
            self.thrust_n = target + (self.thrust_n - target) * math.exp(-dt / self.time_constant_s)
        else:
            self.thrust_n = target.astype(float)
        max_move = self.tilt_rate_limit_radps * dt
        cmd = np.asarray(tilt_cmd_rad, dtype=float)
        error = wrap_angle_rad(cmd - self.tilt_rad)                   # the shortest way round
        move = np.clip(error, -max_move, max_move)
        reached = np.abs(error) <= max_move
        self.tilt_rad = np.where(reached, cmd, wrap_angle_rad(self.tilt_rad + move))
        self.tilt_rate_radps = move / dt

    def settled(self, thrust_cmd_n, tilt_cmd_rad) -> bool:
        """True when a step would change nothing: actual values equal the (clipped) commands exactly."""
        # the clip as minimum(maximum()), and == then all(): the same test at a third of np.clip/array_equal's cost
        return bool((self.tilt_rad == tilt_cmd_rad).all()
                    and (self.thrust_n == np.minimum(np.maximum(thrust_cmd_n, 0.0), self.thrust_max_n)).all())

    def wrench(self) -> np.ndarray:
        """Body wrench (FRD) of the actual thrusts at the actual tilts."""
        return wrench_from_thrusters(self.thrust_n, self.tilt_rad, self.arm_m)
