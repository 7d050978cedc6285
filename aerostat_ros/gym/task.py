"""What a Gymnasium episode is, as data (no ROS, no Gymnasium): the task's settings (``TaskConfig``), the ranges an
episode's conditions are drawn from (``Randomization``), and the checks that name a bad value.  docs/gym.md is the
reference."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from aerostat_ros.energy.config import EnergyConfig, energy_config_from
from aerostat_ros.energy.params import NAMES as ENERGY_NAMES
from aerostat_ros.model.params import PRESETS
from aerostat_ros.model.turbulence import MAX_WIND_MPS
from aerostat_ros.parameters.common import HOME_LAT, HOME_LON

ACTION_MODES = ("wrench", "wrench6", "thrusters")
OBSERVATION_SOURCES = ("truth", "estimate")
TASKS = ("station_keeping", "path_following")


def _range(name: str, value, low: float, high: float) -> tuple:
    """(lo, hi) with low <= lo <= hi <= high, else ValueError naming the option."""
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a (low, high) pair of numbers, got {value!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and low <= lo <= hi <= high):
        raise ValueError(f"{name} must satisfy {low:g} <= low <= high <= {high:g}, got ({lo:g}, {hi:g})")
    return lo, hi


@dataclass(frozen=True)
class Randomization:
    """The ranges each episode's conditions are drawn from, uniformly (a (x, x) pair fixes one); docs/gym.md.

    mass_ratio             nacelle to main-body mass, total mass kept (None: the preset's)
    wind_speed_mps         the mean wind's horizontal speed; its direction is drawn over the full circle
    turbulence_sigma_mps   the Dryden intensity on each axis (0: none)
    turbulence_scale_m     its scale length on each axis
    gust_amplitude_mps     one 1 - cosine gust per episode, horizontal, at a drawn time (0: none)
    gust_length_m          its length (it rises over length / reference speed)
    start_offset_m         the start's distance from the station or the path's start, in a drawn direction
    start_heading          True: the start heading drawn over the full circle; False: north
    sensor_noise_scale     every sensor noise figure times this (observe="estimate" only)
    start_delay_h          the episode's start, hours after energy_params' start_time_utc (energy=True only)
    """
    mass_ratio: tuple | None = None
    wind_speed_mps: tuple = (0.0, 3.0)
    turbulence_sigma_mps: tuple = (0.0, 0.5)
    turbulence_scale_m: tuple = (100.0, 100.0)
    gust_amplitude_mps: tuple = (0.0, 0.0)
    gust_length_m: tuple = (50.0, 50.0)
    start_offset_m: tuple = (0.0, 20.0)
    start_heading: bool = True
    sensor_noise_scale: tuple = (1.0, 1.0)
    start_delay_h: tuple = (0.0, 24.0)

    def __post_init__(self):
        checked = dict(wind_speed_mps=(0.0, 0.5 * MAX_WIND_MPS), turbulence_sigma_mps=(0.0, 10.0),
                       turbulence_scale_m=(1.0, 1e5), gust_amplitude_mps=(0.0, 0.5 * MAX_WIND_MPS),
                       gust_length_m=(1.0, 1e4), start_offset_m=(0.0, 1e4), sensor_noise_scale=(0.0, 100.0),
                       start_delay_h=(0.0, 24.0 * 366.0))
        for name, (low, high) in checked.items():
            object.__setattr__(self, name, _range(name, getattr(self, name), low, high))
        if self.mass_ratio is not None:
            lo, hi = _range("mass_ratio", self.mass_ratio, 0.0, 100.0)
            if lo <= 0.0:
                raise ValueError(f"mass_ratio must be positive, got ({lo:g}, {hi:g})")
            object.__setattr__(self, "mass_ratio", (lo, hi))
        if not isinstance(self.start_heading, bool):
            raise ValueError(f"start_heading must be True or False, got {self.start_heading!r}")

    def replace(self, **changes) -> "Randomization":
        """A copy with some ranges changed; an unknown name is a ValueError that lists the known ones."""
        known = {f.name for f in dataclasses.fields(self)}
        unknown = sorted(set(changes) - known)
        if unknown:
            raise ValueError(f"unknown randomization option(s) {unknown}; known: {sorted(known)}")
        return dataclasses.replace(self, **changes)


def _energy_config(values) -> EnergyConfig:
    """An EnergyConfig from a dict of energy parameters (energy/params.py's names) or one as it is; a ValueError
    names an unknown parameter or a refused value."""
    if isinstance(values, EnergyConfig):
        return values
    if not isinstance(values, dict):
        raise ValueError(f"energy_params must be a dict of energy parameters or an EnergyConfig, got "
                         f"{type(values).__name__}")
    unknown = sorted(set(values) - set(ENERGY_NAMES))
    if unknown:
        raise ValueError(f"unknown energy parameter(s) {unknown}; known: {sorted(ENERGY_NAMES)}")
    try:
        return energy_config_from(values)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"energy_params: {exc}") from None


@dataclass(frozen=True)
class TaskConfig:
    """One task's settings (the keyword arguments of ``gymnasium.make``); docs/gym.md lists them with their units.

    The reward of a step: 1 within ``radius_m`` of the target, else ``cliff * 2^(-(d - radius_m) / half_life_m)``
    (the shape of the Balloon Learning Environment's), less ``power_weight`` times the thrusters' mean electrical
    power over the step (energy/propulsion.py, with ``energy_params``' propellers) as a fraction of all four's at
    full thrust in still air.  An episode ends (terminated) on a model fault, beyond ``fence_m`` or (``energy``) on
    an empty battery, with ``termination_penalty`` taken off that step's reward, and is cut (truncated) at
    ``episode_s``.  ``energy``: the sun, the array, the battery and the thrust they allow, as the sim's
    (docs/energy.md), at ``home_lat_deg``, ``home_lon_deg`` and the preset's altitude; ``energy_observation`` adds
    the state of charge, the local time of day and the sun's direction to the observation."""
    task: str = "station_keeping"
    preset: str = "demo_15m"
    physics_rate_hz: float = 200.0
    control_rate_hz: float = 10.0
    episode_s: float = 600.0
    action_mode: str = "wrench"
    observe: str = "truth"
    wind_observation: bool = False
    radius_m: float = 10.0
    cliff: float = 0.4
    half_life_m: float = 25.0
    power_weight: float = 0.1
    fence_m: float = 500.0
    termination_penalty: float = 100.0
    energy: bool = False
    energy_observation: bool = False
    energy_params: dict = field(default_factory=dict)
    home_lat_deg: float = HOME_LAT.default
    home_lon_deg: float = HOME_LON.default
    path_side_m: float = 200.0
    path_speed_mps: float = 1.0
    randomization: Randomization = field(default_factory=Randomization)

    def __post_init__(self):
        for name, choices in (("task", TASKS), ("action_mode", ACTION_MODES), ("observe", OBSERVATION_SOURCES),
                              ("preset", tuple(PRESETS))):
            if getattr(self, name) not in choices:
                raise ValueError(f"{name} must be one of {choices}, got {getattr(self, name)!r}")
        bounds = dict(physics_rate_hz=(1.0, 2000.0), control_rate_hz=(0.1, 200.0), episode_s=(0.1, 1e6),
                      radius_m=(0.01, 1e4), cliff=(0.0, 1.0), half_life_m=(0.01, 1e5), power_weight=(0.0, 100.0),
                      fence_m=(0.1, 1e6), termination_penalty=(0.0, 1e6), path_side_m=(1.0, 1e5),
                      path_speed_mps=(0.0, 20.0), home_lat_deg=(HOME_LAT.low, HOME_LAT.high),
                      home_lon_deg=(HOME_LON.low, HOME_LON.high))
        for name, (low, high) in bounds.items():
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    math.isfinite(value) and low <= value <= high):
                raise ValueError(f"{name} must be a number in [{low:g}, {high:g}], got {value!r}")
            object.__setattr__(self, name, float(value))
        ratio = self.physics_rate_hz / self.control_rate_hz
        if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
            raise ValueError(f"physics_rate_hz ({self.physics_rate_hz:g}) must be a whole multiple of "
                             f"control_rate_hz ({self.control_rate_hz:g})")
        if self.fence_m <= self.radius_m:
            raise ValueError(f"fence_m ({self.fence_m:g}) must be beyond radius_m ({self.radius_m:g})")
        for name in ("wind_observation", "energy", "energy_observation"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be True or False, got {getattr(self, name)!r}")
        if self.energy_observation and not self.energy:
            raise ValueError("energy_observation observes the energy models: it goes with energy=True")
        object.__setattr__(self, "energy_params", _energy_config(self.energy_params))
        if self.wind_observation and self.observe == "estimate":
            raise ValueError("wind_observation is the true wind: it goes with observe='truth' (the estimator "
                             "has no wind state)")
        if isinstance(self.randomization, dict):
            object.__setattr__(self, "randomization", Randomization().replace(**self.randomization))
        if not isinstance(self.randomization, Randomization):
            raise ValueError(f"randomization must be a Randomization or a dict of its ranges, got "
                             f"{type(self.randomization).__name__}")

    @property
    def steps_per_action(self) -> int:
        return int(round(self.physics_rate_hz / self.control_rate_hz))

    @property
    def max_steps(self) -> int:
        """Control steps in an episode (the time limit)."""
        return int(math.ceil(self.episode_s * self.control_rate_hz - 1e-9))

    @classmethod
    def from_kwargs(cls, **kwargs) -> "TaskConfig":
        """From ``gymnasium.make``'s keyword arguments; an unknown name is a ValueError listing the known ones."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(kwargs) - known)
        if unknown:
            raise ValueError(f"unknown option(s) {unknown}; known: {sorted(known)}")
        return cls(**kwargs)
