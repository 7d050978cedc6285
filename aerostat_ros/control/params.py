"""The controller's parameters in one table, in the manner of ArduPilot's parameter tables: name, default, unit,
range and what it does.  ``ControllerParams`` is the typed set; ``from_dict`` checks a mapping against the
table and names what is wrong."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

# name: (default, unit, low, high, description)
TABLE = {
    "position_gain_per_s": (0.1, "1/s", 0.0, 5.0, "position error -> velocity target (P)"),
    "max_speed_mps": (2.0, "m/s", 0.05, 20.0, "largest horizontal velocity target"),
    "max_climb_mps": (0.5, "m/s", 0.01, 10.0, "largest vertical velocity target"),
    "leash_m": (15.0, "m", 0.5, 1000.0, "a position or path target never runs ahead of the vehicle by more"),
    "heading_gain_per_s": (0.3, "1/s", 0.0, 5.0, "heading error -> yaw-rate target (P)"),
    "max_yaw_rate_radps": (0.1, "rad/s", 0.001, 2.0, "largest yaw-rate target"),
    "acceptance_radius_m": (5.0, "m", 0.1, 1000.0, "a path waypoint is reached within this distance"),
    "path_speed_mps": (1.5, "m/s", 0.05, 20.0, "speed along a path unless its waypoints say otherwise"),
    "path_accel_mps2": (0.05, "m/s^2", 0.001, 10.0, "a path's speed falls towards each waypoint as sqrt(2 a d), so "
                                                   "the vehicle can turn there"),
    "integrator_limit_n": (150.0, "N", 0.0, 1000.0, "largest force the velocity integrators may hold"),
    "max_force_n": (200.0, "N", 1.0, 1.0e5, "largest force request on any axis (the thrusters' reach)"),
    "max_moment_nm": (1500.0, "N m", 1.0, 1.0e6, "largest moment request on any axis"),
    "odometry_timeout_s": (0.5, "s", 0.01, 60.0, "older odometry than this: zero request and an error"),
    "saturation_tolerance_n": (1.0, "N", 0.0, 1000.0, "a residual beyond this on an axis stops its integrator "
                                                      "winding further (anti-windup)"),
}


@dataclass(frozen=True)
class ControllerParams:
    position_gain_per_s: float = TABLE["position_gain_per_s"][0]
    max_speed_mps: float = TABLE["max_speed_mps"][0]
    max_climb_mps: float = TABLE["max_climb_mps"][0]
    leash_m: float = TABLE["leash_m"][0]
    heading_gain_per_s: float = TABLE["heading_gain_per_s"][0]
    max_yaw_rate_radps: float = TABLE["max_yaw_rate_radps"][0]
    acceptance_radius_m: float = TABLE["acceptance_radius_m"][0]
    path_speed_mps: float = TABLE["path_speed_mps"][0]
    path_accel_mps2: float = TABLE["path_accel_mps2"][0]
    integrator_limit_n: float = TABLE["integrator_limit_n"][0]
    max_force_n: float = TABLE["max_force_n"][0]
    max_moment_nm: float = TABLE["max_moment_nm"][0]
    odometry_timeout_s: float = TABLE["odometry_timeout_s"][0]
    saturation_tolerance_n: float = TABLE["saturation_tolerance_n"][0]

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            _, unit, low, high, _ = TABLE[f.name]
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or not low <= value <= high:
                raise ValueError(f"controller parameter {f.name}: {low:g}..{high:g} {unit}, got {value!r}")
            object.__setattr__(self, f.name, float(value))

    @classmethod
    def from_dict(cls, d: dict) -> "ControllerParams":
        unknown = sorted(set(d) - set(TABLE))
        if unknown:
            raise ValueError(f"unknown controller parameter(s) {unknown}; known: {sorted(TABLE)}")
        return cls(**d)


def markdown_table() -> str:
    """The table for README."""
    rows = ["| parameter | default | unit | range | meaning |", "|---|---|---|---|---|"]
    for name, (default, unit, low, high, doc) in TABLE.items():
        rows.append(f"| `{name}` | {default:g} | {unit} | {low:g}..{high:g} | {doc} |")
    return "\n".join(rows) + "\n"
