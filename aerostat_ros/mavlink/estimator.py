"""The navigation filter as the MAVLink vehicle sees it (no ROS): the estimator's status, checked at the edge; the
flags and test ratios of EKF_STATUS_REPORT (ArduPilot's, which MAVProxy's console and QGroundControl colour) and
ESTIMATOR_STATUS (common, PX4's); whether the position is good enough for the position modes (what the EKF failsafe
acts on); and the truth, for SIM_STATE, beside the estimate the other messages carry.

A vehicle flying on the truth (state_source truth) has a perfect estimator: every flag set, every ratio zero."""

from __future__ import annotations

import math

from . import mavlink2 as mav
from .telemetry import TelemetryRejected, float_field

STATUS_STALE_S = 3.0            # no estimator status for this long (the vehicle's clock): no estimate
BOOL_KEYS = ("aligned", "attitude_ok", "velocity_ok", "horizontal_position_ok", "vertical_position_ok",
             "position_ok", "gnss_fresh", "gnss_glitching")
SIGMA_KEYS = ("horizontal_sigma_m", "vertical_sigma_m", "velocity_sigma_mps", "attitude_sigma_rad")
RATIO_KEYS = ("velocity_test_ratio", "horizontal_position_test_ratio", "vertical_position_test_ratio",
              "heading_test_ratio")
MAX_SIGMA = 1.0e7
ESTIMATE_WINDOW_S = 1.0         # a status is checked against the estimates of this long before it came


def _bool(key, text) -> bool:
    if text not in ("true", "false"):
        raise TelemetryRejected(f"estimator status {key}: {text!r} is not true or false")
    return text == "true"


def _number(key, text, nan_ok: bool) -> float:
    try:
        v = float(text)
    except (TypeError, ValueError):
        raise TelemetryRejected(f"estimator status {key}: {text!r} is not a number") from None
    if math.isnan(v) and nan_ok:
        return v
    if not (math.isfinite(v) and 0.0 <= v <= MAX_SIGMA):
        raise TelemetryRejected(f"estimator status {key}: {v!r} outside [0, {MAX_SIGMA:g}]")
    return v


def check_status(values: dict) -> dict:
    """The estimator's /diagnostics values as numbers and flags; TelemetryRejected naming the first bad one (a
    missing key included).  A test ratio may be NaN (no update of its kind yet)."""
    try:
        out = {k: _bool(k, values[k]) for k in BOOL_KEYS}
        out.update({k: _number(k, values[k], nan_ok=False) for k in SIGMA_KEYS})
        out.update({k: _number(k, values[k], nan_ok=True) for k in RATIO_KEYS})
    except KeyError as exc:
        raise TelemetryRejected(f"estimator status without {exc.args[0]}") from None
    return out


class EstimatorTelemetry:
    """The last good estimator status and when it came; ``in_use`` False: the vehicle flies on the truth."""

    def __init__(self, clock, in_use: bool):
        self.clock, self.in_use = clock, in_use
        self.status = None
        self.arrived = -math.inf
        self.estimate_at = {True: -math.inf, False: -math.inf}   # the last estimate with a state, and without

    def take_estimate(self, has_state: bool):
        """An estimate arrived: with a state, or flagged as holding none (the estimator aligning)."""
        self.estimate_at[bool(has_state)] = self.clock()

    def take_status(self, values: dict):
        """A status, checked, and checked against the estimates: one that says aligned while, for
        ESTIMATE_WINDOW_S, every estimate held no state (or not aligned while every one held a state) is not the
        estimator's; TelemetryRejected."""
        status = check_status(values)
        now = self.clock()
        recent = {has: now - t <= ESTIMATE_WINDOW_S for has, t in self.estimate_at.items()}
        if recent[not status["aligned"]] and not recent[status["aligned"]]:
            held = "held no state" if status["aligned"] else "held a state"
            raise TelemetryRejected(f"estimator status says {'' if status['aligned'] else 'not '}aligned, but "
                                    f"every estimate of the last {ESTIMATE_WINDOW_S:g} s {held}")
        self.status = status
        self.arrived = now

    @property
    def fresh(self) -> bool:
        return self.status is not None and self.clock() - self.arrived < STATUS_STALE_S

    def _flag(self, key) -> bool:
        return not self.in_use or (self.fresh and self.status[key])

    @property
    def position_ok(self) -> bool:
        """Good enough for the position modes."""
        return self._flag("position_ok")

    @property
    def attitude_ok(self) -> bool:
        return self._flag("attitude_ok")

    def why_not(self) -> str:
        """Why the position is not good enough ('' when it is)."""
        if self.position_ok:
            return ""
        if not self.fresh:
            return "no estimator status"
        s = self.status
        if not s["aligned"]:
            return "estimator aligning"
        return (f"position estimate not good enough (horizontal sigma {s['horizontal_sigma_m']:.1f} m, vertical "
                f"{s['vertical_sigma_m']:.1f} m)")

    def flags(self, ekf: bool = True) -> int:
        """EKF_STATUS_FLAGS (ekf) or ESTIMATOR_STATUS_FLAGS: the same bits, two enums."""
        p = "EKF_" if ekf else "ESTIMATOR_"
        bit = lambda name: getattr(mav, p + name)          # noqa: E731
        if not self.in_use:
            return (bit("ATTITUDE") | bit("VELOCITY_HORIZ") | bit("VELOCITY_VERT") | bit("POS_HORIZ_REL")
                    | bit("POS_HORIZ_ABS") | bit("POS_VERT_ABS") | bit("PRED_POS_HORIZ_REL")
                    | bit("PRED_POS_HORIZ_ABS"))
        if not self.fresh or not self.status["aligned"]:
            return mav.EKF_UNINITIALIZED if ekf else 0
        s = self.status
        out = bit("ATTITUDE") if s["attitude_ok"] else 0
        if s["velocity_ok"]:
            out |= bit("VELOCITY_HORIZ") | bit("VELOCITY_VERT")
        if s["horizontal_position_ok"]:
            out |= bit("POS_HORIZ_REL") | bit("POS_HORIZ_ABS") | bit("PRED_POS_HORIZ_REL") | bit("PRED_POS_HORIZ_ABS")
        if s["vertical_position_ok"]:
            out |= bit("POS_VERT_ABS")
        if not s["gnss_fresh"]:
            out |= bit("CONST_POS_MODE")
        if s["gnss_glitching"]:
            out |= mav.EKF_GPS_GLITCHING if ekf else mav.ESTIMATOR_GPS_GLITCH
        return out

    def _ratios(self) -> tuple:
        """(velocity, horizontal position, vertical position, heading) test ratios; 0 when unknown or unused, 1
        when the status is stale (as bad as a ratio at the gate)."""
        if not self.in_use:
            return 0.0, 0.0, 0.0, 0.0
        if not self.fresh:
            return 1.0, 1.0, 1.0, 1.0
        return tuple(0.0 if math.isnan(self.status[k]) else self.status[k] for k in RATIO_KEYS)

    def ekf_status_report(self):
        vel, pos_h, pos_v, heading = (float_field(r) for r in self._ratios())
        return mav.MAVLink_ekf_status_report_message(self.flags(), vel, pos_h, pos_v, heading, 0.0, 0.0)

    def estimator_status(self, time_usec: int):
        vel, pos_h, pos_v, heading = (float_field(r) for r in self._ratios())
        h = v = 0.0
        if self.in_use and self.fresh:
            h, v = self.status["horizontal_sigma_m"], self.status["vertical_sigma_m"]
        return mav.MAVLink_estimator_status_message(time_usec, self.flags(ekf=False), vel, pos_h, pos_v, heading,
                                                    0.0, 0.0, float_field(h), float_field(v))

