"""Policies for test_gym's evaluation checks, found by MODULE:CALLABLE as a user's would be."""

import numpy as np

from aerostat_ros.gym.baselines import LqrPolicy
from aerostat_ros.gym.kernels import OBS_TARGET


class MirroredLqr(LqrPolicy):
    """The LQR baseline told that the target lies the other way round: it flies away (a policy that must score
    badly)."""

    def __call__(self, obs):
        obs = np.array(obs, dtype=float)
        obs[:, OBS_TARGET:OBS_TARGET + 3] *= -1.0
        return super().__call__(obs)


def too_big(obs):
    """Actions outside the space: the environment refuses them."""
    return np.full((len(obs), 4), 2.0)
