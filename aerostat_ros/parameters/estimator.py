"""The aerostat_estimator node's parameters: home (parameters/common.py), the estimator's own table
(aerostat_ros/estimation/params.py), the frame it publishes and its status rate, then the frame prefix and the
model."""

from aerostat_ros.estimation.params import PARAMS as ESTIMATION, RUNTIME
from aerostat_ros.param import Param

from .common import FRAME, HOME, MODEL

PARAMS = HOME + ESTIMATION + (
    Param("child_frame_id", "base_link_estimate", "the frame the estimate is published as, under odom (/tf and "
          "odom/estimate); base_link on a vehicle with no ground truth publishing it", read_only=True),
    Param("publish_tf", True, "publish odom -> child_frame_id on /tf", read_only=True),
    Param("diagnostics_rate_hz", 2.0, "how often the status goes to /diagnostics (wall clock)", unit="Hz",
          low=0.1, high=100.0, read_only=True),
) + FRAME + MODEL

__all__ = ["PARAMS", "RUNTIME"]
