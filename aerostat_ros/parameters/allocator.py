"""The aerostat_allocator node's parameters."""

from aerostat_ros.param import Param

from .common import FRAME, MODEL

MODES = ("constrained", "pseudo_inverse")

PARAMS = (
    Param("mode", "constrained", "constrained (limits, failures, rate limit) or pseudo_inverse (docs/model.md "
          "§9.2, no limits)", read_only=True, choices=MODES),
    Param("force_weight", 1.0, "weight of the residual force", unit="1/N^2", low=1e-09, high=1000000000.0),
    Param("moment_weight", 0.0, "weight of the residual moment; 0 = 1/arm^2", unit="1/(N m)^2",
          low=0.0, high=1000000000.0),
    Param("thruster_failed", [False, False, False, False], "per thruster T1..T4: true = out, held at zero"),
    Param("use_tilt_rate_limit", True, "limit each tilt change to tilt_rate_limit_radps times the time between "
          "requests"),
    Param("max_rate_limit_interval_s", 1.0, "a longer gap between requests lifts the rate limit for the next one",
          unit="s", low=0.001, high=3600.0),
) + FRAME + MODEL
