"""Actuator model of the four thrusters: thrust saturation and first-order lag, tilt-rate limit."""

import math

import numpy as np
from numba import njit

from .geometry import wrap_pi_compiled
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
        decay = math.exp(-dt / self.time_constant_s) if self.time_constant_s > 0.0 else 0.0
        thrust, tilt, rate = np.empty(THRUSTER_COUNT), np.empty(THRUSTER_COUNT), np.empty(THRUSTER_COUNT)
        actuator_step(self.thrust_n, self.tilt_rad, np.asarray(thrust_cmd_n, dtype=float),
                      np.asarray(tilt_cmd_rad, dtype=float), self.thrust_max_n, decay,
                      self.tilt_rate_limit_radps * dt, dt, thrust, tilt, rate)
        self.thrust_n, self.tilt_rad, self.tilt_rate_radps = thrust, tilt, rate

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


@njit(cache=True)
def actuator_step(thrust_n, tilt_rad, thrust_cmd_n, tilt_cmd_rad, thrust_max_n, decay, max_move_rad, dt,
                  thrust_out, tilt_out, rate_out):
    """One step of dt of the four actuators (ThrusterActuators; the Gymnasium batch calls it per physics step):
    f <- f_c + (f - f_c) e^(-dt/T) with f_c the command clipped to [0, f_max] (decay = e^(-dt/T), 0 for T = 0);
    delta moves toward its command by at most max_move_rad, the short way round, and lands on it when within."""
    for i in range(THRUSTER_COUNT):
        target = min(max(thrust_cmd_n[i], 0.0), thrust_max_n)
        thrust_out[i] = target + (thrust_n[i] - target) * decay
        error = wrap_pi_compiled(tilt_cmd_rad[i] - tilt_rad[i])
        move = min(max(error, -max_move_rad), max_move_rad)
        tilt_out[i] = tilt_cmd_rad[i] if abs(error) <= max_move_rad else wrap_pi_compiled(tilt_rad[i] + move)
        rate_out[i] = move / dt
