"""The evaluation suite (no ROS), in the manner of the Balloon Learning Environment's: seeded episodes of an hour's
flight in a wind regime, each scored by the time within 5, 10 and 50 m of its target (TWR5/10/50), its mean
propulsive power and whether it ended in a fault or beyond the fence.  ``evaluate`` runs a policy over a suite,
in chunks of episodes on any concurrent.futures executor (the process pool, Dask); docs/gym.md explains it."""

from __future__ import annotations

import importlib
import inspect
from dataclasses import asdict, dataclass

import numpy as np

from aerostat_ros.studies.parallel import SerialExecutor, run_all

from .baselines import BASELINES
from .task import TaskConfig

EPISODE_S = 3600.0
# the suites: how many episodes, and the seed of the first (episode k has seed first + k)
SUITES = {"small": (16, 0), "big": (1000, 100_000)}
# the wind regimes: the mean wind's speed, the Dryden intensity and a gust's amplitude, each drawn per episode.  They
# sweep up to what the demo aerostat can hold: 200 N of forward thrust trims at 4.5 m/s of airspeed.
WIND_REGIMES = {
    "calm": dict(wind_speed_mps=(0.0, 1.0), turbulence_sigma_mps=(0.0, 0.1), gust_amplitude_mps=(0.0, 0.0)),
    "light": dict(wind_speed_mps=(1.0, 2.0), turbulence_sigma_mps=(0.1, 0.2), gust_amplitude_mps=(0.0, 0.5)),
    "moderate": dict(wind_speed_mps=(2.0, 3.0), turbulence_sigma_mps=(0.2, 0.4), gust_amplitude_mps=(0.0, 1.0)),
    "strong": dict(wind_speed_mps=(3.0, 4.0), turbulence_sigma_mps=(0.4, 0.6), gust_amplitude_mps=(0.0, 1.5)),
}
RADII_M = (5.0, 10.0, 50.0)
CHUNK = 8                      # episodes per task (one vector environment each)


@dataclass(frozen=True)
class EpisodeScore:
    """One episode's scores: TWRs are fractions of the whole episode (time after an early end counts as outside)."""
    seed: int
    twr5: float
    twr10: float
    twr50: float
    mean_power_w: float        # over the time flown
    fault: bool                # ended in a model fault
    fence: bool                # ended beyond the fence
    episode_return: float
    flown_s: float


@dataclass(frozen=True)
class SuiteScore:
    """A policy's scores over a suite in one regime: the means over its episodes, and the episodes."""
    policy: str
    suite: str
    regime: str
    task: str
    twr5: float
    twr10: float
    twr50: float
    mean_power_w: float
    faults: int
    fences: int
    mean_return: float
    episodes: tuple

    ROW = ("policy", "suite", "regime", "task", "twr5", "twr10", "twr50", "mean_power_w", "faults", "fences",
           "mean_return", "episodes")

    def row(self) -> list:
        return [self.policy, self.suite, self.regime, self.task, self.twr5, self.twr10, self.twr50,
                self.mean_power_w, self.faults, self.fences, self.mean_return, len(self.episodes)]


def find_policy(spec: str):
    """What a policy spec names: a baseline's class (lqr, zero, random) or MODULE:NAME's callable; ValueError naming
    what could not be found."""
    if spec in BASELINES:
        return BASELINES[spec]
    module_name, sep, name = spec.partition(":")
    if not sep or not module_name or not name:
        raise ValueError(f"a policy is one of {sorted(BASELINES)} or MODULE:CALLABLE, got {spec!r}")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ValueError(f"policy module {module_name!r} cannot be imported: {exc}") from None
    target = getattr(module, name, None)
    if target is None or not callable(target):
        raise ValueError(f"{module_name} has no callable {name!r}")
    return target


def load_policy(spec: str, config: TaskConfig, num_envs: int):
    """The policy a spec names, ready to fly: a class is made with (config, num_envs); any other callable is the
    policy."""
    target = find_policy(spec)
    return target(config, num_envs) if inspect.isclass(target) else target


def policy_action_mode(spec: str, default: str = "wrench") -> str:
    """The action mode a policy declares (a class attribute ``action_mode``), else ``default``."""
    return getattr(find_policy(spec), "action_mode", default)


def suite_seeds(suite: str) -> list:
    if suite not in SUITES:
        raise ValueError(f"suite must be one of {sorted(SUITES)}, got {suite!r}")
    count, first = SUITES[suite]
    return list(range(first, first + count))


def suite_config(regime: str, task: str = "station_keeping", action_mode: str = "wrench", episode_s=EPISODE_S,
                 **options) -> TaskConfig:
    """The task of a suite's episodes: an hour (episode_s) in the regime's wind, the other options as given."""
    if regime not in WIND_REGIMES:
        raise ValueError(f"wind regime must be one of {sorted(WIND_REGIMES)}, got {regime!r}")
    from .task import Randomization

    return TaskConfig(task=task, action_mode=action_mode, episode_s=episode_s,
                      randomization=Randomization(**WIND_REGIMES[regime]), **options)


def run_episodes(job) -> list:
    """The episodes of the given seeds flown together in one vector environment (a picklable task):
    job = (policy spec, TaskConfig, seeds)."""
    from dataclasses import fields

    from .envs import AerostatVectorEnv

    spec, config, seeds = job
    n = len(seeds)
    kwargs = {f.name: getattr(config, f.name) for f in fields(config)}
    env = AerostatVectorEnv(num_envs=n, **kwargs)
    policy = load_policy(spec, config, n)
    obs, _ = env.reset(seed=list(seeds))
    if hasattr(policy, "reset"):
        policy.reset(np.ones(n, dtype=bool))
    alive = np.ones(n, dtype=bool)
    within = np.zeros((len(RADII_M), n))
    power = np.zeros(n)
    ret = np.zeros(n)
    flown = np.zeros(n)
    fault = np.zeros(n, dtype=bool)
    fence = np.zeros(n, dtype=bool)
    steps = config.max_steps
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        d = info["distance_m"]
        for k, radius in enumerate(RADII_M):
            within[k] += alive & (d <= radius)
        power += np.where(alive, info["power_w"], 0.0)
        ret += np.where(alive, reward, 0.0)
        flown += alive
        ended = alive & (terminated | truncated)
        faulted = np.array([bool(f) for f in info["fault"]])
        fault |= ended & terminated & faulted
        fence |= ended & terminated & ~faulted
        alive &= ~ended
        if not alive.any():
            break
    dt = 1.0 / config.control_rate_hz
    return [EpisodeScore(int(s), within[0, j] / steps, within[1, j] / steps, within[2, j] / steps,
                         power[j] / max(flown[j], 1.0), bool(fault[j]), bool(fence[j]), float(ret[j]),
                         float(flown[j] * dt)) for j, s in enumerate(seeds)]


def evaluate(spec: str, suite: str = "small", regime: str = "light", task: str = "station_keeping",
             executor=None, progress: bool = False, chunk: int = CHUNK, episode_s: float = EPISODE_S,
             action_mode: str | None = None, label: str | None = None) -> SuiteScore:
    """A policy's scores over a suite in one wind regime; the episodes in chunks of ``chunk`` on ``executor``."""
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise ValueError(f"chunk must be a whole number >= 1, got {chunk!r}")
    seeds = suite_seeds(suite)
    config = suite_config(regime, task, action_mode or policy_action_mode(spec), episode_s)
    load_policy(spec, config, 1)                  # a bad spec fails here, before any work is sent out
    jobs = [(spec, config, seeds[i:i + chunk]) for i in range(0, len(seeds), chunk)]
    scores = [s for part in run_all(executor or SerialExecutor(), run_episodes, jobs, progress,
                                    f"{label or spec} {regime}") for s in part]
    mean = lambda field: float(np.mean([getattr(s, field) for s in scores]))    # noqa: E731
    return SuiteScore(label or spec, suite, regime, task, mean("twr5"), mean("twr10"), mean("twr50"),
                      mean("mean_power_w"), sum(s.fault for s in scores), sum(s.fence for s in scores),
                      mean("episode_return"), tuple(scores))


def episode_rows(result: SuiteScore):
    header = ("policy", "regime") + tuple(EpisodeScore.__dataclass_fields__)
    return header, [[result.policy, result.regime] + list(asdict(s).values()) for s in result.episodes]


def format_table(results) -> str:
    """The scores as a text table, one line per policy and regime."""
    lines = [f"{'policy':24s} {'regime':9s} {'TWR5':>6s} {'TWR10':>6s} {'TWR50':>6s} {'power W':>8s} "
             f"{'faults':>6s} {'fence':>6s} {'return':>9s}"]
    for r in results:
        lines.append(f"{r.policy:24s} {r.regime:9s} {r.twr5:6.3f} {r.twr10:6.3f} {r.twr50:6.3f} "
                     f"{r.mean_power_w:8.1f} {r.faults:6d} {r.fences:6d} {r.mean_return:9.1f}")
    return "\n".join(lines)


def twr_figure(path, results, title: str = ""):
    """TWR10 (and TWR50, dashed) against the wind regime, one line per policy."""
    from aerostat_ros.studies.output import DPI, finish, plt

    regimes = [r for r in WIND_REGIMES if any(x.regime == r for x in results)]
    fig, ax = plt.subplots(figsize=(6.5, 3.4), dpi=DPI)
    for k, policy in enumerate(dict.fromkeys(r.policy for r in results)):
        by = {r.regime: r for r in results if r.policy == policy}
        xs = [i for i, g in enumerate(regimes) if g in by]
        line, = ax.plot(xs, [by[regimes[i]].twr10 for i in xs], "o-", label=f"{policy} TWR10")
        ax.plot(xs, [by[regimes[i]].twr50 for i in xs], "s--", color=line.get_color(), alpha=0.6,
                label=f"{policy} TWR50")
    ax.set_xticks(range(len(regimes)))
    ax.set_xticklabels([f"{g}\n{WIND_REGIMES[g]['wind_speed_mps'][0]:g}-{WIND_REGIMES[g]['wind_speed_mps'][1]:g} m/s"
                        for g in regimes])
    ax.set_ylim(-0.03, 1.03)
    ax.set_ylabel("time within radius")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2, loc="center left")
    n = len(results[0].episodes) if results else 0
    return finish(fig, path, title or f"station keeping, {n} episodes of {EPISODE_S / 3600:g} h per point")

