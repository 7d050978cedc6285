"""Train a station-keeping policy with PPO (stable-baselines3) on the native vector environment, then score it
on the evaluation suite beside the baselines.

    pip install torch==2.13.0        # on the project's VM: the CPU build on its disk; elsewhere see pytorch.org
    pip install .[rl]                # stable-baselines3
    python examples/train_ppo.py --steps 300000 --out ppo_station      # trains, saves ppo_station/model.zip
    PYTHONPATH=examples AEROSTAT_PPO_MODEL=ppo_station/model.zip \\
        aerostat-study rl-eval --policy train_ppo:TrainedPolicy --baselines --regime calm light

stable-baselines3 steps its own VecEnv interface; ``Sb3VecEnv`` adapts the Gymnasium vector environment to it
(same-step autoreset, the last observation as ``terminal_observation``, the time limit's cut kept apart from a real
end as ``TimeLimit.truncated``).  Not in CI: torch is large.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from aerostat_ros.gym.envs import AerostatVectorEnv
from aerostat_ros.gym.task import TaskConfig

TRAIN_OPTIONS = dict(episode_s=300.0)        # shorter episodes than the suite's hour: more starts per update


def make_sb3_vec_env(num_envs: int, seed: int, **options):
    """The aerostat's vector environment behind stable-baselines3's VecEnv interface."""
    from stable_baselines3.common.vec_env import VecEnv

    class Sb3VecEnv(VecEnv):
        def __init__(self):
            self.env = AerostatVectorEnv(num_envs=num_envs, autoreset_mode="SameStep", **options)
            super().__init__(num_envs, self.env.single_observation_space, self.env.single_action_space)
            self._seed = seed
            self._actions = None

        def reset(self):
            obs, _ = self.env.reset(seed=self._seed)
            self._seed = None                       # later resets continue each flight's own stream
            return obs

        def step_async(self, actions):
            self._actions = np.clip(actions, -1.0, 1.0)

        def step_wait(self):
            obs, reward, terminated, truncated, info = self.env.step(self._actions)
            done = terminated | truncated
            infos = [{} for _ in range(self.num_envs)]
            for j in np.flatnonzero(done):
                infos[j]["terminal_observation"] = info["final_obs"][j]
                infos[j]["TimeLimit.truncated"] = bool(truncated[j] and not terminated[j])
            return obs, reward.astype(np.float32), done, infos

        def close(self):
            self.env.close()

        def get_attr(self, attr_name, indices=None):
            return [getattr(self.env, attr_name)] * len(self._indices(indices))

        def set_attr(self, attr_name, value, indices=None):
            setattr(self.env, attr_name, value)

        def env_method(self, method_name, *args, indices=None, **kwargs):
            return [getattr(self.env, method_name)(*args, **kwargs)] * len(self._indices(indices))

        def env_is_wrapped(self, wrapper_class, indices=None):
            return [False] * len(self._indices(indices))

        def _indices(self, indices):
            if indices is None:
                return range(self.num_envs)
            return [indices] if isinstance(indices, int) else indices

    return Sb3VecEnv()


class TrainedPolicy:
    """A saved PPO model as an evaluation-suite policy (aerostat-study rl-eval --policy train_ppo:TrainedPolicy):
    its deterministic actions; the model file from $AEROSTAT_PPO_MODEL."""

    def __init__(self, config: TaskConfig, num_envs: int):
        from stable_baselines3 import PPO

        path = os.environ.get("AEROSTAT_PPO_MODEL", "ppo_station/model.zip")
        self.model = PPO.load(path, device="cpu")

    def __call__(self, obs):
        actions, _ = self.model.predict(np.asarray(obs, dtype=np.float32), deterministic=True)
        return np.clip(actions, -1.0, 1.0)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=300_000, help="environment steps to train (default 300000)")
    ap.add_argument("--envs", type=int, default=32, help="flights stepped together (default 32)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("ppo_station"))
    args = ap.parse_args(argv)

    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)                       # the physics has the cores; the network is small
    env = make_sb3_vec_env(args.envs, args.seed, **TRAIN_OPTIONS)
    model = PPO("MlpPolicy", env, n_steps=256, batch_size=1024, n_epochs=5, gamma=0.99, gae_lambda=0.95,
                learning_rate=3e-4, ent_coef=0.0, seed=args.seed, device="cpu", verbose=0,
                policy_kwargs=dict(net_arch=[64, 64]))
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.steps)
    wall = time.perf_counter() - t0
    args.out.mkdir(parents=True, exist_ok=True)
    model.save(args.out / "model.zip")
    print(f"trained {args.steps} steps ({args.steps / 10 / 3600:.1f} h of flight) in {wall:.0f} s "
          f"({args.steps / wall:.0f} steps/s) -> {args.out / 'model.zip'}")


if __name__ == "__main__":
    main()
