"""The Gymnasium environments: ``AerostatEnv`` (one flight) and ``AerostatVectorEnv`` (N flights in one call of the
compiled batch, autoreset on the next step as Gymnasium 1.x defines it).  Both are thin adapters over
``batch.FlightBatch``: the spaces, the checks of what comes in, the seeding, the info and the picture
(docs/gym.md)."""

from __future__ import annotations

import math
from dataclasses import replace
from numbers import Integral

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv

from aerostat_ros.model.state import LX, LY

from . import kernels as K
from .batch import FlightBatch, action_names, observation_names
from .task import Randomization, TaskConfig

RESET_OPTIONS = ("randomization",)      # reset(options=...): the ranges of this and the following episodes


def check_seed(seed):
    """None or a non-negative integer (not a bool); else a TypeError or ValueError that says so."""
    if seed is None:
        return None
    if isinstance(seed, bool) or not isinstance(seed, Integral):
        raise TypeError(f"seed must be a non-negative integer or None, got {type(seed).__name__} {seed!r}")
    if seed < 0:
        raise ValueError(f"seed must be a non-negative integer or None, got {seed}")
    return int(seed)


def check_options(config: TaskConfig, options) -> TaskConfig:
    """The config with reset's options applied: only ``randomization`` (a dict of Randomization's ranges, or a
    Randomization) is known; anything else is a ValueError naming it."""
    if options is None:
        return config
    if not isinstance(options, dict):
        raise TypeError(f"options must be a dict, got {type(options).__name__}")
    unknown = sorted(set(options) - set(RESET_OPTIONS))
    if unknown:
        raise ValueError(f"unknown reset option(s) {unknown}; known: {list(RESET_OPTIONS)}")
    r = options.get("randomization")
    if r is None:
        return config
    if isinstance(r, dict):
        r = config.randomization.replace(**r)
    if not isinstance(r, Randomization):
        raise TypeError(f"options['randomization'] must be a dict of ranges or a Randomization, got "
                        f"{type(r).__name__}")
    return replace(config, randomization=r)


def check_actions(actions, n: int, n_act: int) -> np.ndarray:
    """(n, n_act) float64 actions, each finite and within [-1, 1]; else a ValueError that names the first bad one.
    Nothing reaches the physics unless all pass."""
    try:
        raw = np.asarray(actions)
    except (TypeError, ValueError):
        raise ValueError(f"an action must be numbers, got {type(actions).__name__}") from None
    if raw.dtype.kind not in "fiu":           # not bool, complex, strings or objects, which a cast would take
        raise ValueError(f"an action must be real numbers, got {raw.dtype} ({type(actions).__name__})")
    a = raw.astype(np.float64)
    if a.shape not in ((n, n_act),) + (((n_act,),) if n == 1 else ()):
        raise ValueError(f"an action has shape {(n_act,) if n == 1 else (n, n_act)}, got {a.shape}")
    a = a.reshape(n, n_act)
    bad = ~np.isfinite(a)
    if bad.any():
        j, k = np.argwhere(bad)[0]
        raise ValueError(f"non-finite action component {k} ({a[j, k]}){f' of environment {j}' if n > 1 else ''}")
    out = np.abs(a) > 1.0
    if out.any():
        j, k = np.argwhere(out)[0]
        raise ValueError(f"action component {k} = {float(a[j, k])!r} is outside [-1, 1]"
                         f"{f' (environment {j})' if n > 1 else ''}")
    return a


def _spaces(config: TaskConfig):
    n_act = len(action_names(config))
    action = spaces.Box(-1.0, 1.0, shape=(n_act,), dtype=np.float32)
    observation = spaces.Box(-K.OBS_LIMIT, K.OBS_LIMIT, shape=(len(observation_names(config)),), dtype=np.float32)
    return observation, action


class AerostatEnv(gymnasium.Env):
    """One aerostat flight as a Gymnasium environment; the keyword arguments are TaskConfig's (docs/gym.md)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, render_mode: str | None = None, **kwargs):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.config = TaskConfig.from_kwargs(**kwargs)
        self.render_mode = render_mode
        self.observation_space, self.action_space = _spaces(self.config)
        self.metadata = dict(self.metadata, render_fps=self.config.control_rate_hz)
        self.batch = FlightBatch(self.config, 1)
        self._active = np.ones(1, dtype=np.bool_)
        self._started = False

    def reset(self, *, seed=None, options=None):
        seed = check_seed(seed)
        config = check_options(self.config, options)
        super().reset(seed=seed)
        if config is not self.config:
            self.config = config
            self.batch.config = config
        self.batch.reset(0, self.np_random)
        self._started = True
        return self.batch.obs[0].astype(np.float32), self._info()

    def step(self, action):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        if self.batch.terminated[0] or self.batch.truncated[0]:
            raise RuntimeError("the episode has ended: call reset()")
        a = check_actions(action, 1, self.batch.n_act)
        self.batch.step(a, self._active)
        b = self.batch
        return (b.obs[0].astype(np.float32), float(b.reward[0]), bool(b.terminated[0]), bool(b.truncated[0]),
                self._info())

    def _info(self) -> dict:
        b = self.batch
        info = {"distance_m": float(b.distance_m[0]), "power_w": float(b.power_w[0]),
                "t_s": float(b.t_s[0] - b.t_start_s[0]), "fault": str(b.fault_names()[0]),
                "conditions": dict(b.drawn[0])}
        if b.config.energy:
            info.update(state_of_charge=float(b.state_of_charge[0]), solar_w=float(b.solar_w[0]))
        return info

    def render(self):
        if self.render_mode is None:
            gymnasium.logger.warn("render() without render_mode='rgb_array' draws nothing")
            return None
        return render_flight(self.batch, 0)


def render_flight(batch: FlightBatch, j: int) -> np.ndarray:
    """An RGB picture (H, W, 3, uint8) of flight j: the vehicle's shapes as the live view draws them (view/scene.py),
    with its thrusts and the nacelle's swing."""
    from aerostat_ros import frames
    from aerostat_ros.view.render import render_rgb
    from aerostat_ros.view.scene import vehicle_shapes

    p = batch.base
    x = batch.x[j]
    lz = math.sqrt(max(p.sling_length_m ** 2 - x[LX] ** 2 - x[LY] ** 2, 0.0))
    nacelle_frd = np.array(p.derived.suspension_point_m) + np.array([x[LX], x[LY], lz])
    shapes = vehicle_shapes(p, batch.thrust[j], batch.tilt[j], frames.frd_to_flu(nacelle_frd))
    t = batch.t_s[j] - batch.t_start_s[j]
    return render_rgb(shapes, f"t = {t:.1f} s   d = {batch.distance_m[j]:.1f} m")


class AerostatVectorEnv(VectorEnv):
    """N aerostat flights stepped together in the compiled batch (gymnasium.make_vec(...,
    vectorization_mode="vector_entry_point")); the same trajectories as N AerostatEnv seeded alike.  Autoreset as
    Gymnasium 1.x defines it: NEXT_STEP (the default: a sub-environment that ended is reset by the following step(),
    which ignores its action there and returns its first observation, reward 0) or SAME_STEP (it is reset at once:
    the step returns the new episode's first observation, the last one in info["final_obs"])."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, render_mode: str | None = None,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP, **kwargs):
        if isinstance(num_envs, bool) or not isinstance(num_envs, Integral) or not 1 <= num_envs <= 1_000_000:
            raise ValueError(f"num_envs must be an integer in [1, 1000000], got {num_envs!r}")
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError(f"autoreset_mode must be NEXT_STEP or SAME_STEP, got {autoreset_mode!r}") from None
        if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise ValueError(f"autoreset_mode must be NEXT_STEP or SAME_STEP, got {mode}")
        self.metadata = dict(self.metadata, autoreset_mode=mode)
        if render_mode is not None:
            raise ValueError("the vector environment does not render; use AerostatEnv with render_mode='rgb_array'")
        self.config = TaskConfig.from_kwargs(**kwargs)
        self.num_envs = int(num_envs)
        self.render_mode = None
        self.single_observation_space, self.single_action_space = _spaces(self.config)
        self.observation_space = gymnasium.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = gymnasium.vector.utils.batch_space(self.single_action_space, self.num_envs)
        self.batch = FlightBatch(self.config, self.num_envs)
        self._rngs = [None] * self.num_envs
        self._autoreset = np.zeros(self.num_envs, dtype=np.bool_)
        self._started = False

    def reset(self, *, seed=None, options=None):
        """All sub-environments anew; seed: an int (sub-environment i gets seed + i, as Gymnasium's do), a list of
        num_envs ints or Nones, or None."""
        if isinstance(seed, (list, tuple)):
            if len(seed) != self.num_envs:
                raise ValueError(f"seed needs {self.num_envs} entries, got {len(seed)}")
            seeds = [check_seed(s) for s in seed]
        else:
            first = check_seed(seed)
            seeds = [None if first is None else first + i for i in range(self.num_envs)]
        config = check_options(self.config, options)
        self.config = self.batch.config = config
        for j, s in enumerate(seeds):
            if s is not None or self._rngs[j] is None:
                self._rngs[j], _ = seeding.np_random(s)
            self.batch.reset(j, self._rngs[j])
        self._autoreset[:] = False
        self._started = True
        return self.batch.obs.astype(np.float32), self._infos()

    def step(self, actions):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        b = self.batch
        a = check_actions(actions, self.num_envs, b.n_act)
        resetting = self._autoreset.copy()
        stepping = ~resetting
        b.step(a, stepping)
        for j in np.flatnonzero(resetting):
            b.reset(j, self._rngs[j])
            b.reward[j] = 0.0
        ended = b.terminated | b.truncated
        reward, terminated, truncated = b.reward.copy(), b.terminated.copy(), b.truncated.copy()
        infos = self._infos()
        if self.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP and ended.any():
            final = np.full(self.num_envs, None, dtype=object)
            for j in np.flatnonzero(ended):
                final[j] = b.obs[j].astype(np.float32)
                b.reset(j, self._rngs[j])
            infos["final_obs"], infos["_final_obs"] = final, ended
        else:
            self._autoreset = ended
        return b.obs.astype(np.float32), reward, terminated, truncated, infos

    def _infos(self) -> dict:
        b = self.batch
        every = np.ones(self.num_envs, dtype=np.bool_)
        faults = b.fault_names()
        infos = {"distance_m": b.distance_m.copy(), "_distance_m": every,
                 "power_w": b.power_w.copy(), "_power_w": every,
                 "t_s": b.t_s - b.t_start_s, "_t_s": every,
                 "fault": faults, "_fault": every}
        if b.config.energy:
            infos.update(state_of_charge=b.state_of_charge.copy(), _state_of_charge=every, solar_w=b.solar_w.copy(),
                         _solar_w=every)
        return infos
