"""The aerostat_controller node's parameters: the controller's own (aerostat_ros.control.params), then the node's."""

from aerostat_ros.control.params import PARAMS as CONTROLLER
from aerostat_ros.param import Param

from .common import FRAME, MODEL, STATE_SOURCES

PARAMS = CONTROLLER + (
    Param("max_forward_force_n", 200.0, "largest forward force of the thrusters: the gain schedule spans the trims "
          "up to it", unit="N", low=1.0, high=100000.0, read_only=True),
    Param("schedule_points", 9, "airspeeds of the gain schedule", low=2, high=100, read_only=True),
    Param("state_source", "estimate", "what it flies on: estimate (the estimator's odom/estimate, as a real vehicle) "
          "or truth (the sim's odom)", read_only=True, choices=STATE_SOURCES),
    Param("stale_check_rate_hz", 10.0, "how often the odometry's age is checked (node clock)",
          unit="Hz", low=0.1, high=1000.0, read_only=True),
) + FRAME + MODEL
