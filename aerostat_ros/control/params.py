"""The controller's parameters in one table, in the manner of ArduPilot's parameter tables: name, default, unit,
range and what it does (``aerostat_ros.param.Param``).  ``ControllerParams`` is the typed set; ``from_dict``
checks a mapping against the table and names what is wrong."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from aerostat_ros.param import Param, by_name

PARAMS = (
    Param("position_gain_per_s", 0.1, "position error -> velocity target (P)", unit="1/s", low=0.0, high=5.0),
    Param("max_speed_mps", 2.0, "largest horizontal velocity target", unit="m/s", low=0.05, high=20.0),
    Param("max_climb_mps", 0.5, "largest vertical velocity target", unit="m/s", low=0.01, high=10.0),
    Param("leash_m", 15.0, "a position or path target never runs ahead of the vehicle by more",
          unit="m", low=0.5, high=1000.0),
    Param("heading_gain_per_s", 0.3, "heading error -> yaw-rate target (P)", unit="1/s", low=0.0, high=5.0),
    Param("max_yaw_rate_radps", 0.1, "largest yaw-rate target", unit="rad/s", low=0.001, high=2.0),
    Param("acceptance_radius_m", 5.0, "a path waypoint is reached within this distance",
          unit="m", low=0.1, high=1000.0),
    Param("path_speed_mps", 1.5, "speed along a path unless its waypoints say otherwise",
          unit="m/s", low=0.05, high=20.0),
    Param("path_accel_mps2", 0.05, "a path's speed falls towards each waypoint as sqrt(2 a d), so the vehicle can "
          "turn there", unit="m/s^2", low=0.001, high=10.0),
    Param("integrator_limit_n", 150.0, "largest force the velocity integrators may hold",
          unit="N", low=0.0, high=1000.0),
    Param("max_force_n", 200.0, "largest force request on any axis (the thrusters' reach)",
          unit="N", low=1.0, high=100000.0),
    Param("max_moment_nm", 1500.0, "largest moment request on any axis", unit="N m", low=1.0, high=1000000.0),
    Param("odometry_timeout_s", 0.5, "older odometry than this: zero request and an error",
          unit="s", low=0.01, high=60.0),
    Param("saturation_tolerance_n", 1.0, "a residual beyond this on an axis stops its integrator winding further "
          "(anti-windup)", unit="N", low=0.0, high=1000.0),
)
TABLE = by_name(PARAMS)


@dataclass(frozen=True)
class ControllerParams:
    """The controller's parameters, typed and checked against their table (``PARAMS``)."""
    position_gain_per_s: float = TABLE["position_gain_per_s"].default
    max_speed_mps: float = TABLE["max_speed_mps"].default
    max_climb_mps: float = TABLE["max_climb_mps"].default
    leash_m: float = TABLE["leash_m"].default
    heading_gain_per_s: float = TABLE["heading_gain_per_s"].default
    max_yaw_rate_radps: float = TABLE["max_yaw_rate_radps"].default
    acceptance_radius_m: float = TABLE["acceptance_radius_m"].default
    path_speed_mps: float = TABLE["path_speed_mps"].default
    path_accel_mps2: float = TABLE["path_accel_mps2"].default
    integrator_limit_n: float = TABLE["integrator_limit_n"].default
    max_force_n: float = TABLE["max_force_n"].default
    max_moment_nm: float = TABLE["max_moment_nm"].default
    odometry_timeout_s: float = TABLE["odometry_timeout_s"].default
    saturation_tolerance_n: float = TABLE["saturation_tolerance_n"].default

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            p = TABLE[f.name]
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or not p.low <= value <= p.high:
                raise ValueError(f"controller parameter {f.name}: {p.low:g}..{p.high:g} {p.unit}, got {value!r}")
            object.__setattr__(self, f.name, float(value))

    @classmethod
    def from_dict(cls, d: dict) -> "ControllerParams":
        unknown = sorted(set(d) - set(TABLE))
        if unknown:
            raise ValueError(f"unknown controller parameter(s) {unknown}; known: {sorted(TABLE)}")
        return cls(**d)
