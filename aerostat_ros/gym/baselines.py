"""Baseline policies for the evaluation suite (no ROS): the project's LQR station-keeping controller flown on the
observation, zero thrust, and uniform random actions.

A policy is a callable from a batch of observations (n, obs_dim) to a batch of actions (n, n_act).  A class is made
with ``(config, num_envs)``; a policy with a ``reset(mask)`` method hears which sub-environments start an episode.
"""

from __future__ import annotations

import math

import numpy as np

from aerostat_ros.control.controller import PositionSetpoint, StationKeepingController, VelocitySetpoint
from aerostat_ros.control.design import design, max_forward_speed
from aerostat_ros.control.params import ControllerParams
from aerostat_ros.model.dynamics import Model, rotation_body_to_earth
from aerostat_ros.model.params import preset
from aerostat_ros.model.state import (LX, LX_DOT, LY, LY_DOT, P, PHI, PSI, Q, R, STATE_SIZE, THETA, U, V, W,
                                      WRENCH_SIZE)

from . import kernels as K
from .batch import action_names, observation_names, wrench_reach
from .task import TaskConfig

SCHEDULE_POINTS = 5


def state_from_observation(obs, sling_length_m: float) -> tuple:
    """(x, target_ned_m): the model state (16, NED/FRD) an observation describes, with the vehicle at the origin
    (the controller does not depend on where it is), and the target's position from there."""
    o = np.asarray(obs, dtype=float)
    x = np.zeros(STATE_SIZE)
    a = K.OBS_ATTITUDE
    x[PHI], x[THETA], x[PSI] = (math.atan2(o[a], o[a + 1]), math.atan2(o[a + 2], o[a + 3]),
                                math.atan2(o[a + 4], o[a + 5]))
    x[U], x[V], x[W] = o[K.OBS_VELOCITY:K.OBS_VELOCITY + 3] * K.VELOCITY_SCALE_MPS
    x[P], x[Q], x[R] = o[K.OBS_RATES:K.OBS_RATES + 3] * K.RATE_SCALE_RADPS
    s = K.OBS_SWING
    x[LX], x[LY] = o[s] * sling_length_m, o[s + 1] * sling_length_m
    x[LX_DOT], x[LY_DOT] = o[s + 2] * K.SWING_RATE_SCALE_MPS, o[s + 3] * K.SWING_RATE_SCALE_MPS
    target = rotation_body_to_earth(x[PHI], x[THETA], x[PSI]) @ (
        o[K.OBS_TARGET:K.OBS_TARGET + 3] * K.POSITION_SCALE_M)
    return x, target


class LqrPolicy:
    """The station-keeping controller (control/controller.py: the cascade with the LQR inner loop), one per
    sub-environment, its whole wrench request as the action (action_mode "wrench6": its roll and pitch moments damp
    the nacelle's swing, and without them a tilted hull lifts in the wind).  A still target is held (POSITION_HOLD);
    a moving one is chased in VELOCITY mode with its velocity fed forward: v = v_target + K_p e, e on the leash."""

    action_mode = "wrench6"

    def __init__(self, config: TaskConfig, num_envs: int):
        if config.action_mode != self.action_mode:
            raise ValueError(f"the LQR baseline flies the six-axis wrench action (action_mode='wrench6'), not "
                             f"{config.action_mode!r}")
        params = preset(config.preset)
        model = Model(params)
        schedule = design(model, np.linspace(0.0, max_forward_speed(model, 200.0), SCHEDULE_POINTS))
        self.controllers = [StationKeepingController(schedule, ControllerParams()) for _ in range(num_envs)]
        self.sling_m = params.sling_length_m
        self.reach = wrench_reach(params)
        self.dt_s = 1.0 / config.control_rate_hz
        self.t_s = np.zeros(num_envs)
        self.n_obs = len(observation_names(config))

    def reset(self, mask):
        for j in np.flatnonzero(mask):
            self.controllers[j].reset()
            self.controllers[j].idle()
            self.t_s[j] = 0.0

    def __call__(self, obs) -> np.ndarray:
        obs = np.asarray(obs, dtype=float).reshape(len(self.controllers), self.n_obs)
        actions = np.zeros((len(obs), WRENCH_SIZE))
        for j, (o, ctrl) in enumerate(zip(obs, self.controllers)):
            x, target = state_from_observation(o, self.sling_m)
            rot = rotation_body_to_earth(x[PHI], x[THETA], x[PSI])
            v_target = rot @ (o[K.OBS_TARGET_VELOCITY:K.OBS_TARGET_VELOCITY + 3] * K.VELOCITY_SCALE_MPS)
            if not np.any(v_target):
                ctrl.set_position(PositionSetpoint(tuple(target.tolist()), None), x)
            else:
                p = ctrl.params
                err = target.copy()
                horizontal = math.hypot(err[0], err[1])
                if horizontal > p.leash_m:
                    err[:2] *= p.leash_m / horizontal
                ctrl.set_velocity(VelocitySetpoint(tuple((v_target + p.position_gain_per_s * err).tolist()), 0.0))
            wrench = ctrl.update(self.t_s[j], x).wrench_frd
            self.t_s[j] += self.dt_s
            actions[j] = np.clip(wrench / self.reach, -1.0, 1.0)
        return actions


class ZeroPolicy:
    """No thrust asked, so the aerostat drifts with the wind: the wrench 0, or the thrusters at zero thrust (-1)
    and zero tilt."""

    def __init__(self, config: TaskConfig, num_envs: int):
        n = len(action_names(config))
        self.action = np.r_[-np.ones(4), np.zeros(4)] if config.action_mode == "thrusters" else np.zeros(n)
        self.num_envs = num_envs

    def __call__(self, obs) -> np.ndarray:
        return np.tile(self.action, (self.num_envs, 1))


class RandomPolicy:
    """Actions drawn uniformly from [-1, 1] (seeded: the same suite gives the same scores)."""

    def __init__(self, config: TaskConfig, num_envs: int, seed: int = 0):
        self.n_act = len(action_names(config))
        self.num_envs = num_envs
        self.rng = np.random.default_rng(seed)

    def __call__(self, obs) -> np.ndarray:
        return self.rng.uniform(-1.0, 1.0, (self.num_envs, self.n_act))


BASELINES = {"lqr": LqrPolicy, "zero": ZeroPolicy, "random": RandomPolicy}
