"""The wind the aerostat flies in (docs/model.md §19), without ROS: a mean wind over altitude, Dryden
turbulence and discrete "1 - cosine" gusts, each a replaceable piece, composed by :class:`WindField`.

Everything is in the earth frame (NED), m/s.  The kernel takes the wind as a per-step input: the mean
profile (a small table it interpolates at the hull's altitude every step) plus a time series of the
time-varying part (turbulence + gusts + an external override) at the step boundaries, linear over each step
(docs/model.md §19.5).

>>> field = WindField(mean=WindProfile.constant((0.0, -1.5, 0.0)),
...                   turbulence=DrydenTurbulence.for_severity("light", altitude_m=100.0, dt_s=0.01, seed=1))
>>> series = field.advance(100)        # (101, 3): now and the next 100 steps
"""

from __future__ import annotations

import math
import dataclasses
from dataclasses import dataclass, field
from typing import Optional, Sequence

import numpy as np
from numba import njit

from .turbulence import (MAX_WIND_MPS, REFERENCE_SPEED_FLOOR_MPS, SEVERITIES, DrydenTurbulence,
                         dryden_intensity_and_scale, turbulence_axes_to_ned)

# --- mean wind ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class WindProfile:
    """Mean wind over altitude, NED, m/s: rows (altitude_m, north, east, down), interpolated linearly and held
    constant beyond the first and last rows (§19.1).  One row is a constant wind."""

    altitude_m: tuple
    wind_ned_mps: tuple

    def __post_init__(self):
        alt = np.asarray(self.altitude_m, dtype=float).reshape(-1)
        wind = np.asarray(self.wind_ned_mps, dtype=float).reshape(-1, 3)
        if len(alt) == 0 or len(alt) != len(wind):
            raise ValueError(f"a wind profile needs as many altitudes as wind rows (>= 1), got {len(alt)} "
                             f"altitudes and {len(wind)} rows")
        if not (np.all(np.isfinite(alt)) and np.all(np.isfinite(wind))):
            raise ValueError("a wind profile must be finite")
        if np.any(np.diff(alt) <= 0):
            raise ValueError("wind profile altitudes must be strictly increasing")
        if np.any(np.abs(wind) > MAX_WIND_MPS):
            raise ValueError(f"wind profile components must be within +-{MAX_WIND_MPS:g} m/s")
        object.__setattr__(self, "altitude_m", tuple(alt.tolist()))
        object.__setattr__(self, "wind_ned_mps", tuple(map(tuple, wind.tolist())))
        table = np.column_stack([alt, wind])
        table.setflags(write=False)
        object.__setattr__(self, "_table", table)

    @classmethod
    def constant(cls, wind_ned_mps) -> "WindProfile":
        return cls((0.0,), (tuple(wind_ned_mps),))

    @classmethod
    def from_rows(cls, rows) -> "WindProfile":
        """From rows [altitude_m, north, east, down] (a YAML list of lists)."""
        rows = np.asarray(rows, dtype=float)
        if rows.ndim != 2 or rows.shape[1] != 4:
            raise ValueError(f"wind profile rows must be [altitude_m, north, east, down], got shape {rows.shape}")
        return cls(tuple(rows[:, 0]), tuple(map(tuple, rows[:, 1:])))

    @property
    def table(self) -> np.ndarray:
        """(k, 4) rows for the kernel: altitude_m, n, e, d (read-only, made once)."""
        return self._table

    def at(self, altitude_m: float) -> np.ndarray:
        return mean_wind_at(self.table, altitude_m)


def mean_wind_at(table, altitude_m):
    """The mean wind of profile rows (altitude_m, n, e, d) at an altitude, or (n, 3) at n altitudes: linear,
    held beyond the ends (the kernel's ``mean_wind`` does the same per step)."""
    out = np.stack([np.interp(altitude_m, table[:, 0], table[:, k]) for k in (1, 2, 3)], axis=-1)
    return np.asarray(out, dtype=float)



# --- the meteorological convention --------------------------------------------------------------------------


def wind_ned_from_meteorological(speed_mps, from_deg, up_mps=0.0):
    """A wind given as a speed, the compass direction it blows from (0 = from the north, 90 = from the east: the
    meteorological and ArduPilot SIM_WIND_DIR convention) and an upward component, as the air's velocity in NED."""
    a = math.radians(from_deg)
    return np.array([-speed_mps * math.cos(a), -speed_mps * math.sin(a), -up_mps])


def meteorological_from_wind_ned(wind_ned):
    """(horizontal speed m/s, direction it blows from in degrees [0, 360), upward speed m/s) of a NED wind."""
    n, e, d = (float(v) for v in wind_ned)
    return math.hypot(n, e), math.degrees(math.atan2(-e, -n)) % 360.0, -d


# --- discrete gust ---------------------------------------------------------------------------------------------


def one_minus_cosine(amplitude_mps, s):
    """(v_m / 2)(1 - cos(pi s)): the 1 - cosine gust's speed at s = x / d_m, s already clipped to the gust's span
    (MIL-F-8785C 3.7.4, §19.3).  On numpy arrays here; compiled (``one_minus_cosine_jit``) on a scalar in the
    Gymnasium batch's kernel: one formula for both."""
    return 0.5 * amplitude_mps * (1.0 - np.cos(math.pi * s))


one_minus_cosine_jit = njit(cache=True, inline="always")(one_minus_cosine)


@dataclass(frozen=True)
class OneMinusCosineGust:
    """The discrete gust of MIL-F-8785C 3.7.4 (§19.3): v(x) = (v_m / 2)(1 - cos(pi x / d_m)) over the gust
    length d_m, x = V_ref (t - start), along a direction in NED.  ``shape="full"`` rises over d_m and falls back
    over the next d_m (the full 1 - cosine); ``"ramp"`` rises and then holds v_m (the standard's step form)."""

    amplitude_mps: float
    length_m: float
    direction_ned: tuple = (1.0, 0.0, 0.0)
    start_time_s: float = 0.0
    speed_mps: float = 0.0          # the speed the gust passes at; 0: the field's reference speed (§19.3)
    shape: str = "full"

    def __post_init__(self):
        d = np.asarray(self.direction_ned, dtype=float).reshape(-1)
        if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d) < 1e-9:
            raise ValueError(f"gust direction must be a finite non-zero 3-vector (NED), got {self.direction_ned}")
        for name, value, low, high in (("amplitude_mps", self.amplitude_mps, -MAX_WIND_MPS, MAX_WIND_MPS),
                                       ("length_m", self.length_m, 1e-3, 1e5),
                                       ("start_time_s", self.start_time_s, 0.0, 1e9),
                                       ("speed_mps", self.speed_mps, 0.0, 1e3)):
            if not (math.isfinite(value) and low <= value <= high):
                raise ValueError(f"gust {name} must be in [{low:g}, {high:g}], got {value}")
        if self.shape not in ("full", "ramp"):
            raise ValueError(f"gust shape must be 'full' or 'ramp', got {self.shape!r}")
        object.__setattr__(self, "direction_ned", tuple((d / np.linalg.norm(d)).tolist()))

    @property
    def rise_time_s(self) -> float:
        return self.length_m / (self.speed_mps if self.speed_mps > 0 else REFERENCE_SPEED_FLOOR_MPS)

    def magnitude(self, t_s) -> np.ndarray:
        """The gust speed along its direction at time(s) t_s, m/s."""
        x = (np.asarray(t_s, dtype=float) - self.start_time_s) / self.rise_time_s    # x / d_m
        end = 2.0 if self.shape == "full" else 1.0
        return one_minus_cosine(self.amplitude_mps, np.clip(x, 0.0, end))

    def velocity(self, t_s) -> np.ndarray:
        """(..., 3) NED gust velocity."""
        return self.magnitude(t_s)[..., None] * np.asarray(self.direction_ned)


# --- the field -------------------------------------------------------------------------------------------------


@dataclass
class WindField:
    """Mean profile + turbulence + gusts at the vehicle (§19.4).  The time-varying part is produced step by step
    with :meth:`advance`; the mean is interpolated at the hull's altitude by the kernel from :attr:`profile`."""

    mean: WindProfile = field(default_factory=lambda: WindProfile.constant((0.0, 0.0, 0.0)))
    turbulence: Optional[DrydenTurbulence] = None
    gusts: Sequence[OneMinusCosineGust] = ()
    t_s: float = 0.0
    dt_s: float = 0.01
    reference_speed_mps: float = REFERENCE_SPEED_FLOOR_MPS   # the frozen-field speed the pieces were made for

    def __post_init__(self):
        self.gusts = list(self.gusts)
        if self.turbulence is not None and abs(self.turbulence.dt_s - self.dt_s) > 1e-12:
            raise ValueError(f"turbulence step {self.turbulence.dt_s} s differs from the field's {self.dt_s} s")
        self._axes = turbulence_axes_to_ned(self.mean.at(self.mean.altitude_m[0]))
        self._next_turbulence = None

    @classmethod
    def constant(cls, wind_ned_mps=(0.0, 0.0, 0.0), dt_s: float = 0.01) -> "WindField":
        return cls(WindProfile.constant(wind_ned_mps), dt_s=dt_s)

    @property
    def steady(self) -> bool:
        """True when only the mean acts (the series is all zeros)."""
        return self.turbulence is None and not self.gusts

    @property
    def profile(self) -> np.ndarray:
        return self.mean.table

    def set_axes_from_mean(self, mean_ned_mps):
        """Align the turbulence axes with a mean wind (the one at the vehicle's altitude)."""
        self._axes = turbulence_axes_to_ned(mean_ned_mps)

    def advance(self, n: int) -> np.ndarray:
        """(n + 1, 3) NED time-varying wind at the current time and the next n steps; time moves on n steps (the
        last row is the first of the next call)."""
        out = np.empty((n + 1, 3))
        if self.turbulence is not None:
            out[0] = self.peek_turbulence()
            self.turbulence.advance(n, self._axes, out[1:])
            self._next_turbulence = out[n].copy()
        else:
            out[:] = 0.0
        if self.gusts:
            t = self.t_s + np.arange(n + 1) * self.dt_s
            for gust in self.gusts:
                out += gust.velocity(t)
        self.t_s += n * self.dt_s
        return out

    def peek_turbulence(self) -> np.ndarray:
        """The turbulence now (NED), without advancing."""
        if self._next_turbulence is None:
            self._next_turbulence = self.turbulence.advance(1, self._axes)[0]
        return self._next_turbulence

    def peek(self) -> np.ndarray:
        """The time-varying part now, without advancing."""
        out = np.zeros(3)
        if self.turbulence is not None:
            out += self.peek_turbulence()
        for gust in self.gusts:
            out += gust.velocity(self.t_s)
        return out

    def reset(self, t_s: float = 0.0):
        self.t_s = t_s
        self._next_turbulence = None
        if self.turbulence is not None:
            self.turbulence.reset()


# --- configuration ------------------------------------------------------------------------------------------

TURBULENCE_LEVELS = ("none",) + SEVERITIES + ("custom",)
TURBULENCE_BY_LEVEL = ("none",) + SEVERITIES        # the sim's wind_turbulence_level 0..3


@dataclass(frozen=True)
class WindConfig:
    """What a user sets (a YAML ``wind:`` section, node parameters, a study's options); :func:`build_wind_field`
    makes the field (§19.4).

    mean_ned_mps            constant mean wind, NED, m/s (used when no profile is given)
    profile_rows            rows (altitude_m, n, e, d) of a mean-wind profile, or () for the constant mean
    turbulence              none | light | moderate | severe (MIL-F-8785C at the vehicle's altitude) | custom
    sigma_mps, scale_m      (u, v, w) intensities and scale lengths for ``custom``
    seed                    turbulence seed
    reference_speed_floor_mps   the frozen-field reference speed is max(|horizontal mean wind|, this)
    averaging_length_m      turbulence averaged over this length (None: the hull diameter; 0: a point)
    gusts                   OneMinusCosineGust pieces (their speed_mps is replaced by the reference speed
                            when 0)
    """

    mean_ned_mps: tuple = (0.0, 0.0, 0.0)
    profile_rows: tuple = ()
    turbulence: str = "none"
    sigma_mps: tuple = (0.0, 0.0, 0.0)
    scale_m: tuple = (100.0, 100.0, 100.0)
    seed: int = 0
    reference_speed_floor_mps: float = REFERENCE_SPEED_FLOOR_MPS
    averaging_length_m: Optional[float] = None
    gusts: tuple = ()

    def __post_init__(self):
        mean = np.asarray(self.mean_ned_mps, dtype=float).reshape(-1)
        if mean.shape != (3,) or not np.all(np.isfinite(mean)) or np.any(np.abs(mean) > MAX_WIND_MPS):
            raise ValueError(f"mean wind must be 3 finite values within +-{MAX_WIND_MPS:g} m/s (NED), got "
                             f"{self.mean_ned_mps}")
        object.__setattr__(self, "mean_ned_mps", tuple(mean.tolist()))
        if self.profile_rows:
            WindProfile.from_rows(self.profile_rows)          # raises on a bad table
        if self.turbulence not in TURBULENCE_LEVELS:
            raise ValueError(f"turbulence must be one of {TURBULENCE_LEVELS}, got {self.turbulence!r}")
        if not (math.isfinite(self.reference_speed_floor_mps) and 0.01 <= self.reference_speed_floor_mps <= 100):
            raise ValueError(f"reference_speed_floor_mps must be in [0.01, 100] m/s, got "
                             f"{self.reference_speed_floor_mps}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or not (
                0 <= int(self.seed) < 2 ** 63):
            raise ValueError(f"seed must be an integer in [0, 2^63), got {self.seed!r}")
        if self.turbulence == "custom":
            DrydenTurbulence(self.sigma_mps, self.scale_m, 1.0, 0.01)           # raises on bad values
        if self.averaging_length_m is not None and not (
                isinstance(self.averaging_length_m, (int, float)) and math.isfinite(self.averaging_length_m)
                and 0 <= self.averaging_length_m <= 1e4):
            raise ValueError(f"averaging_length_m must be null or in [0, 1e4] m, got {self.averaging_length_m!r}")
        if not all(isinstance(g, OneMinusCosineGust) for g in self.gusts):
            raise ValueError("gusts must be OneMinusCosineGust pieces")

    @property
    def mean(self) -> WindProfile:
        if self.profile_rows:
            return WindProfile.from_rows(self.profile_rows)
        return WindProfile.constant(self.mean_ned_mps)

    @classmethod
    def from_dict(cls, d: dict) -> "WindConfig":
        """From a YAML ``wind:`` mapping; unknown keys are an error that names them."""
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise ValueError(f"unknown wind key(s) {unknown}; known: {sorted(known)}")
        try:
            d = dict(d)
            if "gusts" in d:
                d["gusts"] = tuple(g if isinstance(g, OneMinusCosineGust) else OneMinusCosineGust(**g)
                                   for g in d["gusts"])
            if "profile_rows" in d:
                d["profile_rows"] = tuple(tuple(float(v) for v in row) for row in d["profile_rows"])
            for key in ("mean_ned_mps", "sigma_mps", "scale_m"):
                if key in d:
                    d[key] = tuple(d[key])
            return cls(**d)
        except TypeError as exc:          # a wrong shape or type in the YAML: a ValueError naming it
            raise ValueError(f"wind: {exc}") from None

    @classmethod
    def from_parameters(cls, values: dict, base_mean_ned_mps, altitude_m: float, seed_offset: int = 0) -> "WindConfig":
        """The wind the sim's wind parameters describe (values: name -> value, parameters/sim.py), for a vehicle
        whose model has the constant wind ``base_mean_ned_mps`` and flies at ``altitude_m``; vehicle k of a fleet
        takes the seed + k.  A ``wind_file`` gives the profile, gusts and custom turbulence; the speed, direction
        and up parameters add to the mean.  ValueError naming what is wrong."""
        base = {}
        if values["wind_file"]:
            import yaml

            from .params import load_yaml

            try:
                with open(values["wind_file"]) as f:
                    doc = load_yaml(f.read()) or {}
            except (OSError, yaml.YAMLError) as exc:
                raise ValueError(f"wind_file {values['wind_file']!r} cannot be read: {exc}") from None
            if not isinstance(doc, dict) or not isinstance(doc.get("wind"), dict):
                raise ValueError(f"wind_file {values['wind_file']!r} needs a 'wind:' mapping")
            loaded = cls.from_dict(doc["wind"])
            base = {f: getattr(loaded, f) for f in ("profile_rows", "gusts", "sigma_mps", "scale_m", "turbulence",
                                                    "mean_ned_mps")}
        mean = (np.asarray(base_mean_ned_mps, dtype=float) + np.asarray(base.get("mean_ned_mps", (0.0, 0.0, 0.0)))
                + wind_ned_from_meteorological(values["wind_speed_mps"], values["wind_from_deg"],
                                               values["wind_up_mps"]))
        level = TURBULENCE_BY_LEVEL[values["wind_turbulence_level"]]
        turbulence = base.get("turbulence", "none")
        sigma, scale = base.get("sigma_mps", (0.0,) * 3), base.get("scale_m", (100.0,) * 3)
        if level != "none":
            turbulence = level
            if values["wind_turbulence_intensity_mps"] > 0:
                _, scale_by_level = dryden_intensity_and_scale(max(altitude_m, 0.0), level)
                turbulence, sigma, scale = "custom", (values["wind_turbulence_intensity_mps"],) * 3, \
                    tuple(scale_by_level)
        return cls(mean_ned_mps=tuple(mean), profile_rows=base.get("profile_rows", ()), turbulence=turbulence,
                   sigma_mps=tuple(sigma), scale_m=tuple(scale), seed=int(values["wind_seed"]) + seed_offset,
                   reference_speed_floor_mps=values["wind_reference_speed_floor_mps"], gusts=base.get("gusts", ()))


def reference_speed(mean_ned_mps, floor_mps: float) -> float:
    """V_ref = max(|horizontal mean wind|, floor) (§19.2)."""
    return max(math.hypot(float(mean_ned_mps[0]), float(mean_ned_mps[1])), floor_mps)


def build_wind_field(config: WindConfig, altitude_m: float, dt_s: float, hull_diameter_m: float,
                     t_s: float = 0.0) -> WindField:
    """The field a vehicle at ``altitude_m`` (above ground) flies in, stepped every dt_s from time t_s."""
    mean = config.mean
    mean_here = mean.at(altitude_m)
    v_ref = reference_speed(mean_here, config.reference_speed_floor_mps)
    length = hull_diameter_m if config.averaging_length_m is None else config.averaging_length_m
    turbulence = None
    if config.turbulence in SEVERITIES:
        turbulence = DrydenTurbulence.for_severity(config.turbulence, altitude_m, dt_s, int(config.seed), v_ref,
                                                   length)
    elif config.turbulence == "custom":
        turbulence = DrydenTurbulence(config.sigma_mps, config.scale_m, v_ref, dt_s, int(config.seed), length)
    gusts = [g if g.speed_mps > 0 else dataclasses.replace(g, speed_mps=v_ref) for g in config.gusts]
    field_ = WindField(mean, turbulence, gusts, t_s=t_s, dt_s=dt_s, reference_speed_mps=v_ref)
    field_.set_axes_from_mean(mean_here)
    return field_
