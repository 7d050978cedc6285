"""The estimator of one vehicle (docs/estimation.md §4): the navigation filter (ekf.py) run on a delayed fusion
horizon, as ArduPilot's EKF3 runs, with an output predictor to the newest IMU sample.

Readings come in any order, each stamped with the instant it is for (a GNSS fix arrives its latency later).  They
wait in a queue; each IMU sample moves the horizon to its stamp less ``fusion_delay_s`` and the filter takes, in
stamp order, every reading up to there.  The estimate is the horizon's state carried forward through the IMU samples
since (strapdown alone).  So the estimate is a function of the readings, not of the order they arrived in: a
lock-stepped run stays bit-for-bit repeatable.  A reading older than the horizon is late: refused and counted.

Every refusal has its reason, counted; the status says what the estimate is good for (the flags a ground station's
EKF indicator shows and the navigator's failsafe acts on)."""

from __future__ import annotations

import heapq
import math
from collections import Counter, deque
from dataclasses import dataclass

import numpy as np

from aerostat_ros.param import defaults_from

from . import kernels
from .ekf import BG, P_, TH, V_, FilterConfig, NavFilter
from .feed import RANK, beyond_range, check_reading, feed
from .params import PARAMS


def fixes_consistent(earlier, later, config: FilterConfig) -> bool:
    """Whether two fixes, each (t_s, position NED m, velocity NED m/s, velocity sigma m/s), agree with each other:
    the step between them less their mean velocity times the time between (the trapezoid rule) within the gate on
    each axis of its spread.  Its variance: both fixes' white noise, the change of the receiver's slow error over the
    time (a Gauss-Markov process: 2 sigma^2 (1 - e^(-dt/tau))) and the velocities' noise over the time."""
    (t0, p0, v0, sv0), (t1, p1, v1, sv1) = earlier, later
    dt = t1 - t0
    if not dt > 0.0:
        return False
    step_error = (np.asarray(p1, float) - p0) - 0.5 * (np.asarray(v0, float) + v1) * dt
    slow = np.square(np.asarray(config.gnss_error_sigma_m, float)) * (1.0 - math.exp(-dt / config.gnss_error_time_s))
    variance = 2.0 * config.gnss_white_sigma_m ** 2 + 2.0 * slow + 0.25 * (sv0 ** 2 + sv1 ** 2) * dt ** 2
    return bool(np.all(np.square(step_error) <= config.gate * variance))


@dataclass(frozen=True)
@defaults_from(PARAMS)
class EstimatorConfig:
    """The estimator's own settings, beside the filter's (FilterConfig): each field that a parameter holds takes
    its default from estimation/params.py."""
    fusion_delay_s: float                    # the horizon lags the newest IMU sample: the GNSS latency and a frame
    max_future_s: float                      # a reading stamped further ahead of the clock is refused (sim time's
                                             # /clock lags the readings by up to a poll of the node's clock)
    gnss_timeout_s: float                    # no fix fused for this long: coasting (dead reckoning)
    gnss_glitch_reset_s: float               # fixes refused for this long: position and velocity reset to the fix
    gnss_consistent_reset_fixes: int         # this many refused in a row, each step consistent: the IMU is wrong
    horizontal_sigma_limit_m: float          # beyond it the position is not good enough for position modes
    vertical_sigma_limit_m: float
    velocity_sigma_limit_mps: float
    imu_accel_range_mps2: float              # the IMU's ranges: a sample beyond them is refused
    imu_gyro_range_radps: float
    attitude_sigma_limit_rad: float = math.radians(5.0)
    stuck_after: int = 3                     # a sensor's reading repeated exactly this often in a row is refused as
                                             # stuck (a live sensor's noise never repeats); 0: no check

    def __post_init__(self):
        for name, value in vars(self).items():
            if name in ("stuck_after", "gnss_consistent_reset_fixes"):
                if not (isinstance(value, int) and not isinstance(value, bool) and value >= 0):
                    raise ValueError(f"{name} must be a whole number, 0 or more, got {value!r}")
            elif not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be finite and positive, got {value!r}")


@dataclass
class Estimate:
    """The vehicle's state at the newest IMU sample (NED/FRD), with the filter's covariance at the horizon."""
    t_s: float
    position_ned_m: np.ndarray
    velocity_ned_mps: np.ndarray
    q_ned_frd: np.ndarray
    rates_frd_radps: np.ndarray
    position_cov: np.ndarray          # (3, 3) NED
    velocity_cov: np.ndarray          # (3, 3) NED
    attitude_cov: np.ndarray          # (3, 3) of the body-frame small rotation
    rates_cov: np.ndarray             # (3, 3) FRD: the gyro's bias uncertainty and white noise


@dataclass(frozen=True)
class EstimatorStatus:
    """What the estimate is good for, and why not.  Test ratios: sqrt(innovation^2 / (gate variance)), the largest
    over the group's axes, as ArduPilot reports them (1 = at the gate; NaN before the first update)."""
    aligned: bool
    attitude_ok: bool
    velocity_ok: bool
    horizontal_position_ok: bool
    vertical_position_ok: bool
    gnss_fresh: bool                  # a fix fused within gnss_timeout_s
    gnss_glitching: bool              # the last fix was refused at the gate
    horizontal_sigma_m: float
    vertical_sigma_m: float
    velocity_sigma_mps: float
    attitude_sigma_rad: float
    velocity_test_ratio: float
    horizontal_position_test_ratio: float
    vertical_position_test_ratio: float
    heading_test_ratio: float

    @property
    def position_ok(self) -> bool:
        """Good enough for the position modes: aligned, horizontal and vertical within their limits."""
        return self.aligned and self.horizontal_position_ok and self.vertical_position_ok

    @property
    def level_and_message(self) -> tuple:
        """('ok' | 'warn' | 'error', a sentence) for /diagnostics."""
        if not self.aligned:
            return "error", "aligning: waiting for the first GNSS fix"
        if not self.position_ok:
            return "error", (f"position not good enough: horizontal sigma {self.horizontal_sigma_m:.1f} m, "
                             f"vertical {self.vertical_sigma_m:.1f} m")
        if self.gnss_glitching:
            return "warn", "GNSS glitching: fixes refused at the gate"
        if not self.gnss_fresh:
            return "warn", f"coasting: no GNSS fix (horizontal sigma {self.horizontal_sigma_m:.1f} m)"
        return "ok", "aligned, GNSS fused"


def _ratio(innovation, groups) -> float:
    if innovation is None:
        return math.nan
    y, s, gate = innovation.innovation, innovation.variance, innovation.gate
    return math.sqrt(max(float(y[i]) ** 2 / (gate * float(s[i])) for i in groups))


class Estimator:
    """``add`` each reading as it comes; ``estimate()`` after an IMU sample; ``status()``; ``reset()``."""

    def __init__(self, filter_config: FilterConfig = FilterConfig(), config: EstimatorConfig = EstimatorConfig()):
        self.config = config
        self.nav = NavFilter(filter_config)
        c = filter_config
        self._gyro_white = np.eye(3) * c.gyro_noise_density ** 2 * 0.5 * c.imu_rate_hz   # a sample's white noise
        self._imu_arm = np.asarray(c.imu_frd_m, float)
        self.refused = Counter()          # reason -> count, for every reading refused here
        self.late = 0
        self.resets = 0
        self.position_resets = 0
        self.imu_disagreements = 0         # of those, the resets for an IMU the GNSS disagreed with
        self.imu_gaps = 0
        self._clear()

    def _clear(self):
        self.nav.reset()
        self.queue = []                    # heap of (t_s, rank, seq, sensor, reading) not yet fused
        self.recent_imu = deque()          # IMU samples after the horizon: (t_s, accel, gyro)
        self.seq = 0
        self.horizon_s = -math.inf
        self.newest_imu_s = None
        self.last_gnss_fused_s = None
        self.gnss_glitching = False
        self.glitch_since_s = None         # the first of the fixes refused in a row
        self.last_fix = None               # (t, position, velocity, its sigma) of the last fix the filter judged
        self.consistent_refusals = 0       # fixes refused since the last fused, each step consistent; -1: one was not
        self._last_values = {}             # sensor -> (its last reading's values, how often repeated)
        self._output = None                # (p, v, q, t_s) at the newest IMU sample
        self._R = np.empty((3, 3))

    def reset(self):
        """Start again from nothing: the next fix aligns it (the counters are kept, the resets counted)."""
        self._clear()
        self.resets += 1

    # --- in ---------------------------------------------------------------------------------------------------
    def refuse(self, reason: str) -> str:
        """Count a refusal under its reason (a fixed sentence, so the counts stay few) and return it."""
        self.refused[reason] += 1
        return reason

    def add(self, sensor: str, reading, now_s: float | None = None) -> str:
        """Take one reading ('' when taken, else why not: counted).  ``now_s``: the clock, for the future check
        (None: no clock yet)."""
        reason = check_reading(sensor, reading)
        if reason:
            return self.refuse(reason)
        t = float(reading.t_s)
        if now_s is not None and t > now_s + self.config.max_future_s:
            return self.refuse("stamp ahead of the clock")
        if sensor == "imu" and beyond_range(reading, self.config.imu_accel_range_mps2,
                                            self.config.imu_gyro_range_radps):
            return self.refuse("IMU sample beyond the IMU's range")
        if sensor == "imu" and self.newest_imu_s is not None and t <= self.newest_imu_s:
            return self.refuse("IMU stamp not after the last sample's")
        if t <= self.horizon_s:
            self.late += 1
            return self.refuse("late: stamped before the fusion horizon")
        if self._stuck(sensor, reading):
            return self.refuse(f"stuck: the same {sensor} reading again")
        heapq.heappush(self.queue, (t, RANK[sensor], self.seq, sensor, reading))
        self.seq += 1
        if sensor == "imu":
            period = 1.0 / self.nav.config.imu_rate_hz
            if self.newest_imu_s is not None and t - self.newest_imu_s > 1.5 * period:
                self.imu_gaps += 1                 # samples missing upstream (a dropout, a full queue)
            self.newest_imu_s = t
            self.recent_imu.append((t, np.asarray(reading.accel_frd_mps2, float),
                                    np.asarray(reading.gyro_frd_radps, float)))
            self._advance()
        return ""

    def _stuck(self, sensor, reading) -> bool:
        """The reading's values (its stamp aside) the same as the last ones of its sensor, stuck_after times."""
        if not self.config.stuck_after:
            return False
        values = tuple(np.asarray(v, float).tobytes() for k, v in vars(reading).items()
                       if k not in ("t_s", "ready_s") and isinstance(v, (float, int, np.ndarray, tuple)))
        last, repeats = self._last_values.get(sensor, (None, 0))
        repeats = repeats + 1 if values == last else 0
        self._last_values[sensor] = (values, repeats)
        return repeats >= self.config.stuck_after

    def _advance(self):
        """Fuse everything up to the new horizon, in stamp order; then carry the state to the newest sample."""
        self.horizon_s = self.newest_imu_s - self.config.fusion_delay_s
        nav = self.nav
        corrected = False                      # the horizon's state changed by more than a prediction
        while self.queue and self.queue[0][0] <= self.horizon_s:
            t, _, _, sensor, reading = heapq.heappop(self.queue)
            was_aligned = nav.aligned
            result = feed(nav, sensor, reading)
            if sensor == "imu":
                continue
            corrected = corrected or nav.aligned != was_aligned or bool(result is not None and result.accepted)
            if sensor == "gnss" and result is not None:
                self._gnss_outcome(t, reading, result.accepted)
            elif sensor == "gnss" and nav.aligned and not was_aligned:
                self.last_gnss_fused_s = t                 # the fix that aligned it
        while self.recent_imu and self.recent_imu[0][0] <= self.horizon_s:
            self.recent_imu.popleft()
        if not nav.aligned:
            self._output = None
        elif corrected or self._output is None:
            self._output = self._predict_output()
        else:                                  # the same chain of steps as a full pass, one step on
            p, v, q, t_prev = self._output
            _, accel, gyro = self.recent_imu[-1]
            kernels.strapdown(p, v, q, accel, gyro, nav.ba, nav.bg, min(self.newest_imu_s - t_prev, 1.0),
                              nav.config.gravity_mps2, self._R)
            self._output = (p, v, q, self.newest_imu_s)

    def _gnss_outcome(self, t, reading, accepted):
        """A fix fused or refused.  Refused for gnss_glitch_reset_s on end (a GNSS that jumped), or refused
        gnss_consistent_reset_fixes times in a row with every step since the last fused fix consistent (the GNSS
        moves as its velocities say: it is the IMU-driven estimate that went astray), the filter is reset to the
        fix."""
        previous = self.last_fix
        self.last_fix = (t, reading.position_ned_m, reading.velocity_ned_mps, reading.velocity_sigma_mps)
        self.gnss_glitching = not accepted
        if accepted:
            self.last_gnss_fused_s, self.glitch_since_s, self.consistent_refusals = t, None, 0
            return
        consistent = previous is not None and fixes_consistent(previous, self.last_fix, self.nav.config)
        self.consistent_refusals = self.consistent_refusals + 1 if consistent and self.consistent_refusals >= 0 else -1
        n = self.config.gnss_consistent_reset_fixes
        if self.glitch_since_s is None:
            self.glitch_since_s = t
        if n and self.consistent_refusals >= n:
            self.imu_disagreements += 1
        elif t - self.glitch_since_s < self.config.gnss_glitch_reset_s:
            return
        self.nav.reset_to_fix(reading.position_ned_m, reading.velocity_ned_mps)
        self.position_resets += 1
        self.last_gnss_fused_s, self.glitch_since_s, self.gnss_glitching = t, None, False
        self.consistent_refusals = 0

    def _predict_output(self):
        """The horizon's state through every IMU sample since: (p, v, q, t_s)."""
        nav = self.nav
        p, v, q = nav.p.copy(), nav.v.copy(), nav.q.copy()
        recent = [s for s in self.recent_imu if s[0] > nav.t_s]
        if recent:
            kernels.propagate(p, v, q, nav.ba, nav.bg, np.array([s[0] for s in recent]),
                              np.array([s[1] for s in recent]), np.array([s[2] for s in recent]), nav.t_s,
                              nav.config.gravity_mps2)
        return p, v, q, self.newest_imu_s

    # --- out --------------------------------------------------------------------------------------------------
    def estimate(self) -> Estimate | None:
        """The state at the newest IMU sample, or None until aligned."""
        if self._output is None:
            return None
        nav = self.nav
        p, v, q, t_s = self._output
        omega = self.recent_imu[-1][2] - nav.bg
        position, velocity = np.empty(3), np.empty(3)
        kernels.to_hull(p, v, q, omega, self._imu_arm, position, velocity)    # from the IMU (the navigation point)
        P = nav.P
        return Estimate(t_s, position, velocity, q.copy(), omega, P[P_, P_].copy(), P[V_, V_].copy(),
                        P[TH, TH].copy(), P[BG, BG] + self._gyro_white)

    def status(self) -> EstimatorStatus:
        nav, c = self.nav, self.config
        sig_p, sig_v, sig_th = nav.position_sigma_m, nav.velocity_sigma_mps, nav.attitude_sigma_rad
        h, vert = float(max(sig_p[0], sig_p[1])), float(sig_p[2])
        gnss_fresh = (self.last_gnss_fused_s is not None
                      and self.horizon_s - self.last_gnss_fused_s <= c.gnss_timeout_s)
        last = nav.last_innovations
        gnss, baro, heading = last.get("gnss"), last.get("baro"), last.get("heading")
        vertical_ratio = _ratio(baro, (0,)) if baro is not None else _ratio(gnss, (2,))
        return EstimatorStatus(
            aligned=nav.aligned, attitude_ok=nav.aligned and float(sig_th.max()) <= c.attitude_sigma_limit_rad,
            velocity_ok=nav.aligned and float(sig_v.max()) <= c.velocity_sigma_limit_mps,
            horizontal_position_ok=nav.aligned and h <= c.horizontal_sigma_limit_m,
            vertical_position_ok=nav.aligned and vert <= c.vertical_sigma_limit_m,
            gnss_fresh=gnss_fresh, gnss_glitching=self.gnss_glitching,
            horizontal_sigma_m=h, vertical_sigma_m=vert, velocity_sigma_mps=float(sig_v.max()),
            attitude_sigma_rad=float(sig_th.max()),
            velocity_test_ratio=_ratio(gnss, (3, 4, 5)), horizontal_position_test_ratio=_ratio(gnss, (0, 1)),
            vertical_position_test_ratio=vertical_ratio, heading_test_ratio=_ratio(heading, (0,)))

    def counters(self) -> dict:
        """Every count, by name: predictions, updates taken and refused by kind, readings refused and late, resets
        (asked, and to a fix after a glitch), gaps in the IMU's samples."""
        n = self.nav.counters
        out = {"predictions": n.predictions, "refused_readings": sum(self.refused.values()),
               "late_readings": self.late, "resets": self.resets, "position_resets": self.position_resets,
               "imu_disagreements": self.imu_disagreements,
               "imu_gaps": self.imu_gaps, "filter_refused_inputs": n.refused_inputs}
        for kind in ("gnss", "baro", "heading"):
            out[f"{kind}_accepted"] = n.accepted.get(kind, 0)
            out[f"{kind}_rejected"] = n.rejected.get(kind, 0)
        return out
