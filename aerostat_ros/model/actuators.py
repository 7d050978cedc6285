"""Actuator model of the four thrusters: thrust saturation and first-order lag, tilt-rate limit."""

import math

import numpy as np
from numba import njit

from .geometry import wrap_pi_compiled
from .kernel import OK, rk4_step, set_wind
from .params import AerostatParams
from .state import STATE_SIZE, WRENCH_SIZE
from .thrusters import THRUSTER_COUNT, thruster_wrench, wrench_from_thrusters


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

    def _decay(self, dt: float) -> float:
        return math.exp(-dt / self.time_constant_s) if self.time_constant_s > 0.0 else 0.0

    def step_with_model(self, model, x, thrust_cmd_n, tilt_cmd_rad, dt: float, n_steps: int, t_s: float,
                        wind_series, profile) -> tuple:
        """n_steps of the actuators and the model together, compiled (``actuated_rk4_steps``), the commands held:
        each step's actuators first, their wrench held over its RK4 step, as ``step`` then the model's
        ``step_in_place`` one step at a time.  Returns (steps done, the last wrench); on a fault, raises as
        ``step_in_place`` does, x and the actuators at the last good step."""
        tau = np.zeros(WRENCH_SIZE)
        st, done = actuated_rk4_steps(x, self.thrust_n, self.tilt_rad, self.tilt_rate_radps,
                                      np.asarray(thrust_cmd_n, dtype=float), np.asarray(tilt_cmd_rad, dtype=float),
                                      self.thrust_max_n, self._decay(dt), self.tilt_rate_limit_radps * dt, dt,
                                      self.arm_m, model.packed, model.spline, n_steps, model._aux, wind_series,
                                      profile, tau)
        if st != OK:
            model.raise_fault(st, t_s + done * dt, x, tau, model._aux)
        return done, tau

    def step(self, thrust_cmd_n, tilt_cmd_rad, dt: float):
        decay = self._decay(dt)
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


@njit(cache=True)
def actuated_rk4_steps(x, thrust_n, tilt_rad, rate_radps, thrust_cmd_n, tilt_cmd_rad, thrust_max_n, decay,
                       max_move_rad, dt, arm_m, prm, spl, n_steps, aux, wind_series, profile, tau):
    """n_steps of the actuators and the model, the commands held: per step the actuators move (``actuator_step``),
    their wrench (``thruster_wrench``) is held over one RK4 step (``kernel.rk4_step``) in the wind of
    ``wind_series`` row k on ``profile`` (as ``kernel.rk4_steps``).  x, thrust_n, tilt_rad, rate_radps and tau
    (the last step's wrench) in place; returns (status, steps done), x the last good state on a fault."""
    work = np.empty((5, STATE_SIZE))
    f_new, d_new, rate = np.empty(THRUSTER_COUNT), np.empty(THRUSTER_COUNT), np.empty(THRUSTER_COUNT)
    for k in range(n_steps):
        actuator_step(thrust_n, tilt_rad, thrust_cmd_n, tilt_cmd_rad, thrust_max_n, decay, max_move_rad, dt,
                      f_new, d_new, rate)
        for i in range(THRUSTER_COUNT):
            thrust_n[i], tilt_rad[i], rate_radps[i] = f_new[i], d_new[i], rate[i]
        thruster_wrench(thrust_n, tilt_rad, arm_m, tau)
        set_wind(prm, x, wind_series, k, profile, dt)
        st = rk4_step(x, tau, prm, spl, dt, x, aux, work)
        if st != OK:
            return st, k
    set_wind(prm, x, wind_series, n_steps, profile, dt)
    return OK, n_steps
