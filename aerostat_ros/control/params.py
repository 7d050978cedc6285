"""The controller's parameters, and the navigator's, each in one table, in the manner of ArduPilot's parameter tables:
name, default, unit, range and what it does (``aerostat_ros.param.Param``).  ``ControllerParams`` is the typed set;
``from_dict`` checks a mapping against the table and names what is wrong.  ``NavConfig`` (control/navigator.py)
takes its defaults from ``NAV_PARAMS``."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from aerostat_ros.param import Param, by_name, defaults_from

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

# the navigator's (NavConfig's, control/navigator.py): the bridge shows them as NAV_*, FENCE_* and FS_* parameters;
# a field takes the parameter of its name, or nav_ and its name
NAV_PARAMS = (
    Param("nav_cruise_speed_mps", 1.5, "speed of RTL, go-to and missions unless they say otherwise",
          unit="m/s", low=0.05, high=20.0, mavlink_id="NAV_CRUISE_SPD"),
    Param("nav_wp_radius_m", 5.0, "a mission waypoint is reached within this horizontal distance unless it says "
          "otherwise", unit="m", low=0.1, high=1000.0, mavlink_id="NAV_WP_RADIUS"),
    Param("nav_velocity_max_mps", 1.0, "VELOCITY: the speed of a full stick forward or sideways",
          unit="m/s", low=0.01, high=20.0, mavlink_id="NAV_VEL_MAX"),
    Param("nav_climb_max_mps", 0.3, "VELOCITY: the climb rate of a full throttle stick",
          unit="m/s", low=0.0, high=10.0, mavlink_id="NAV_CLIMB_MAX"),
    Param("nav_yaw_rate_max_radps", 0.1, "VELOCITY: the yaw rate of a full yaw stick",
          unit="rad/s", low=0.0, high=2.0, mavlink_id="NAV_YAWRATE_MAX"),
    Param("nav_loiter_speed_mps", 0.5, "LOITER: a full stick moves the target this fast",
          unit="m/s", low=0.0, high=20.0, mavlink_id="NAV_LOIT_SPD"),
    Param("fence_enable", False, "check the fence (uploaded polygons and circles, fence_radius_m)",
          mavlink_id="FENCE_ENABLE"),
    Param("fence_action", 1, "on a fence breach: 0 report only, 1 RTL, 2 LAND",
          low=0, high=2, mavlink_id="FENCE_ACTION"),
    Param("fence_radius_m", 0.0, "largest distance from home (0 = none)",
          unit="m", low=0.0, high=1000000.0, mavlink_id="FENCE_RADIUS"),
    Param("fs_gcs_enable", 0, "ground station lost in VELOCITY, LOITER, AUTO or HOLD while armed: 0 nothing, 1 "
          "RTL, 2 LOITER", low=0, high=2, mavlink_id="FS_GCS_ENABLE"),
    Param("fs_gcs_timeout_s", 5.0, "ground-station heartbeat silence that triggers the GCS failsafe",
          unit="s", low=0.5, high=120.0, mavlink_id="FS_GCS_TIMEOUT"),
    Param("fs_ekf_action", 1, "the position estimate no longer good enough in VELOCITY, LOITER, RTL, AUTO or HOLD "
          "while armed (the EKF failsafe): 0 report only, 1 LAND, 2 MANUAL", low=0, high=2,
          mavlink_id="FS_EKF_ACTION"),
)
NAV_PREFIX = "nav_"
NAV_TABLE = by_name(NAV_PARAMS)


@dataclass(frozen=True)
@defaults_from(PARAMS)
class ControllerParams:
    """The controller's parameters, typed and checked against their table (``PARAMS``)."""
    position_gain_per_s: float
    max_speed_mps: float
    max_climb_mps: float
    leash_m: float
    heading_gain_per_s: float
    max_yaw_rate_radps: float
    acceptance_radius_m: float
    path_speed_mps: float
    path_accel_mps2: float
    integrator_limit_n: float
    max_force_n: float
    max_moment_nm: float
    odometry_timeout_s: float
    saturation_tolerance_n: float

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
