"""Gymnasium environments of the aerostat (no ROS): station keeping and path following in wind, on the compiled
model, with a native vector environment and an evaluation suite.  Importing this package registers

* ``AerostatStationKeeping-v0``: hold a station against the wind;
* ``AerostatPathFollowing-v0``: follow a target round a square circuit;

each with ``vector_entry_point`` (``gymnasium.make_vec(id, num_envs, vectorization_mode="vector_entry_point")``).
docs/gym.md is the reference: the observation, the action, the reward, the options and the scores.
"""

from __future__ import annotations

ENV_IDS = {"AerostatStationKeeping-v0": "station_keeping", "AerostatPathFollowing-v0": "path_following"}


def register_envs():
    """Register both environments with Gymnasium (again is harmless).  Without Gymnasium's passive checker: it
    breaks every later step of an env whose first reset was refused (a bad seed), and the tests run Gymnasium's
    full ``check_env`` on both instead."""
    import gymnasium

    for env_id, task in ENV_IDS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(id=env_id, entry_point="aerostat_ros.gym.envs:AerostatEnv",
                           vector_entry_point="aerostat_ros.gym.envs:AerostatVectorEnv",
                           kwargs={"task": task}, disable_env_checker=True)


register_envs()
