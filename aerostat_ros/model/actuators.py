"""Actuator model of the four thrusters: thrust saturation and first-order lag, tilt-rate limit."""

import math

import numpy as np

from .geometry import wrap_pi
from .params import AerostatParams
from .thrusters import THRUSTER_COUNT, wrench_from_thrusters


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
        # element by element in floats: for four thrusters a quarter of the cost of the numpy array operations
        # (the sim steps this every physics step while a command changes), with the same arithmetic
        target = self._thrust_target(thrust_cmd_n)
        if self.time_constant_s > 0.0:
            decay = math.exp(-dt / self.time_constant_s)
            self.thrust_n = np.array([t + (f - t) * decay for t, f in zip(target, self.thrust_n.tolist())])
        else:
            self.thrust_n = np.array(target)
        max_move = self.tilt_rate_limit_radps * dt
        tilt, rate = [], []
        for cmd, now in zip([float(c) for c in tilt_cmd_rad], self.tilt_rad.tolist()):
            error = wrap_pi(cmd - now)                                   # the shortest way round
            move = min(max(error, -max_move), max_move)
            tilt.append(cmd if abs(error) <= max_move else wrap_pi(now + move))
            rate.append(move / dt)
        self.tilt_rad = np.array(tilt)
        self.tilt_rate_radps = np.array(rate)

    def settled(self, thrust_cmd_n, tilt_cmd_rad) -> bool:
        """True when a step would change nothing: actual values equal the (clipped) commands exactly."""
        # in floats, as step: a fraction of np.clip and np.array_equal's cost for four values
        if self.tilt_rad.tolist() != [float(c) for c in tilt_cmd_rad]:
            return False
        return self.thrust_n.tolist() == self._thrust_target(thrust_cmd_n)

    def _thrust_target(self, thrust_cmd_n) -> list:
        """The commanded thrusts clipped to [0, thrust_max_n], as floats."""
        f_max = self.thrust_max_n
        return [min(max(float(c), 0.0), f_max) for c in thrust_cmd_n]

    def wrench(self) -> np.ndarray:
        """Body wrench (FRD) of the actual thrusts at the actual tilts."""
        return wrench_from_thrusters(self.thrust_n, self.tilt_rad, self.arm_m)
