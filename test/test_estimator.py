"""The estimator (aerostat_ros.estimation.estimator): the filter on a delayed fusion horizon.  Its estimate does not
depend on the order readings arrive in (within the delay), a reading older than the horizon is refused as late, bad
readings are refused by reason, and its status says when the position is no longer good enough and when it is again;
each with a case that must fail."""

import math
import random
from dataclasses import replace

import numpy as np
import pytest

from aerostat_ros.estimation.ekf import FilterConfig, NavFilter
from aerostat_ros.estimation.estimator import Estimator, EstimatorConfig
from aerostat_ros.estimation.feed import FieldSample, GnssFix, ImuSample, PressureSample, feed
from aerostat_ros.model.params import AerostatParams
from aerostat_ros.model.state import POSITION, PSI
from aerostat_ros.sensors.faults import SensorFault
from aerostat_ros.sensors.suite import SensorConfig, SensorSuite
from aerostat_ros.sim.engine import SimEngine


def readings(seconds, faults=(), seed=0, wind=None):
    """The still vehicle's sensor readings (drifting in ``wind``), per 20 ms frame: [(truth position, [(sensor,
    reading), ...]), ...]."""
    e = SimEngine(AerostatParams(), wind=wind)
    e.x[PSI] = 0.7
    e.initial_state = e.x.copy()
    e.attach_sensors(SensorSuite(SensorConfig(seed=seed), e.params.altitude_m, e.params.gravity_mps2))
    pending = sorted(faults, key=lambda f: f[0])
    out = []
    for _ in range(int(seconds * 50)):
        while pending and pending[0][0] <= e.t_s:
            e.sensors.inject(replace(pending.pop(0)[1], start_s=e.t_s))
        e.step(4)
        out.append((e.x[POSITION].copy(), e.sensors.take_ready(e.t_s)))
    return out


@pytest.fixture(scope="module")
def still():
    return readings(40.0)


def interleave(frame, rng):
    """The frame's readings as an executor may take them: each sensor's in order (one topic, one writer), the
    sensors interleaved at random."""
    streams = {}
    for sensor, r in frame:
        streams.setdefault(sensor, []).append((sensor, r))
    out = []
    while streams:
        sensor = rng.choice(sorted(streams))
        out.append(streams[sensor].pop(0))
        if not streams[sensor]:
            del streams[sensor]
    return out


def run(frames, est=None, shuffle=None):
    """Feed the frames; ``shuffle``: a Random that interleaves each frame's topics (an executor's arrival order).
    Returns the estimator and the estimates' (t, p, v, q) after each IMU sample."""
    est = est or Estimator()
    out = []
    for _, frame in frames:
        if shuffle is not None:
            frame = interleave(frame, shuffle)
        for sensor, r in frame:
            est.add(sensor, r)
            x = est.estimate() if sensor == "imu" else None
            if x is not None:
                out.append((x.t_s, *x.position_ned_m, *x.velocity_ned_mps, *x.q_ned_frd))
    return est, sorted(out)


def test_the_estimate_does_not_depend_on_the_order_readings_arrive_in(still):
    _, ordered = run(still)
    _, shuffled = run(still, shuffle=random.Random(1))
    assert len(ordered) > 1500
    assert shuffled == ordered                                       # bit for bit


def test_fused_as_they_arrive_the_same_readings_in_another_order_give_another_estimate(still):
    def on_arrival(shuffle):
        nav, out = NavFilter(FilterConfig()), []
        for _, frame in still:
            for sensor, r in (interleave(frame, shuffle) if shuffle else frame):
                feed(nav, sensor, r)
                if sensor == "imu" and nav.aligned:
                    out.append((r.t_s, *nav.p, *nav.v, *nav.q))
        return out

    ordered, shuffled = on_arrival(None), on_arrival(random.Random(1))
    assert len(ordered) > 1500 and shuffled != ordered              # what the horizon above is for


def test_it_tracks_the_truth_and_says_it_is_aligned(still):
    est, out = run(still)
    s = est.status()
    assert s.aligned and s.position_ok and s.gnss_fresh and not s.gnss_glitching
    assert s.level_and_message[0] == "ok"
    truth = still[-1][0]
    assert np.linalg.norm(est.estimate().position_ned_m - truth) < 3 * math.hypot(s.horizontal_sigma_m,
                                                                                  s.vertical_sigma_m)
    assert all(math.isfinite(r) for r in (s.velocity_test_ratio, s.horizontal_position_test_ratio,
                                          s.vertical_position_test_ratio, s.heading_test_ratio))
    assert est.counters()["late_readings"] == 0 and est.counters()["refused_readings"] == 0


def test_an_outage_takes_the_position_away_and_the_fix_gives_it_back():
    outage = SensorFault.make("gnss", "dropout", 0.0, 60.0)
    frames = readings(110.0, faults=[(30.0, outage)])
    est = Estimator()
    seen = []
    for k, (_, frame) in enumerate(frames):
        for sensor, r in frame:
            est.add(sensor, r)
        if k % 25 == 0:
            s = est.status()
            seen.append((k / 50.0, s.gnss_fresh, s.position_ok, s.horizontal_sigma_m))
    before = [row for row in seen if 20.0 <= row[0] < 30.0]
    coasting = [row for row in seen if 32.0 <= row[0] < 90.0]
    after = [row for row in seen if row[0] >= 100.0]
    assert all(fresh and ok for _, fresh, ok, _ in before)
    assert not any(fresh for _, fresh, _, _ in coasting)             # coasting from a second after the last fix
    assert not coasting[-1][2]                                       # and, its sigma grown, no position at the end
    lost_at = next(t for t, _, ok, _ in coasting if not ok)
    assert 35.0 < lost_at < 90.0
    assert all(fresh and ok for _, fresh, ok, _ in after)           # back once the fix is


def test_with_the_limit_out_of_reach_the_same_outage_keeps_a_position():
    outage = SensorFault.make("gnss", "dropout", 0.0, 60.0)
    frames = readings(90.0, faults=[(30.0, outage)])
    est = Estimator(config=EstimatorConfig(horizontal_sigma_limit_m=1e6))
    run(frames, est)
    assert est.status().position_ok                                  # the check above must fail with it


def noise(t):
    """A little of a live sensor's noise (readings that repeat exactly are refused as stuck)."""
    return 1e-6 * math.sin(1000.0 * t)


def imu(t, accel=None, gyro=(0.0, 0.0, 0.0)):
    return ImuSample(t, accel if accel is not None else (noise(t), 0.0, -9.8), gyro)


def fix(t, pos=None):
    return GnssFix(t, pos if pos is not None else (noise(t), 0.0, -3.0), (0.0, 0.0, 0.0), 1.6, 3.0, 0.05)


@pytest.mark.parametrize("sensor, reading, reason", [
    ("imu", imu(math.nan), "stamp not finite"),
    ("imu", imu(-1.0), "negative"),
    ("imu", imu(1.0, accel=(math.nan, 0.0, 0.0)), "IMU sample"),
    ("imu", imu(1.0, gyro=(math.inf, 0.0, 0.0)), "IMU sample"),
    ("imu", imu(1.0, accel=(1e30, 0.0, 0.0)), "beyond range"),
    ("imu", imu(1.0, accel=(1999.0, 0.0, 9.8)), "beyond the IMU's range"),        # in the old bound, not the part's
    ("imu", imu(1.0, gyro=(0.0, 40.0, 0.0)), "beyond the IMU's range"),          # 2000 deg/s is 34.9 rad/s
    ("imu", imu(1.0, accel=(0.0, 0.0)), "not 3 axes"),
    ("imu", imu(1.0, accel="abc"), "IMU sample"),
    ("gnss", GnssFix(1.0, (1e12, 0.0, 0.0), (0.0, 0.0, 0.0), 1.6, 3.0, 0.05), "GNSS fix"),
    ("gnss", GnssFix(1.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), -1.0, 3.0, 0.05), "accuracy"),
    ("gnss", GnssFix(1.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1.6, math.nan, 0.05), "accuracy"),
    ("baro", PressureSample(1.0, -5.0), "pressure"),
    ("baro", PressureSample(1.0, math.inf), "pressure"),
    ("mag", FieldSample(1.0, (0.0, 0.0, 0.0)), "zero"),
    ("mag", FieldSample(1.0, (1.0, 0.0, 0.0)), "beyond range"),
    ("lidar", PressureSample(1.0, 5000.0), "unknown sensor"),
    ("baro", object(), "no stamp"),
    ("mag", PressureSample(1.0, 5000.0), "not a mag reading"),
])
def test_bad_readings_are_refused_by_reason_and_counted(sensor, reading, reason):
    est = Estimator()
    assert reason in est.add(sensor, reading)
    assert est.counters()["refused_readings"] == 1 and not est.queue


def test_a_sample_at_the_parts_range_is_taken():
    from aerostat_ros.estimation.params import PARAMS
    from aerostat_ros.param import by_name

    limit = by_name(PARAMS)["imu_accel_range_mps2"].default                  # 16 g, the sim's IMU's
    est = Estimator()
    assert est.add("imu", imu(1.0, accel=(limit, 0.0, 9.8))) == ""          # saturated: clipped at its range
    assert "range" in est.add("imu", imu(1.02, accel=(1.001 * limit, 0.0, 9.8)))    # the failing case


def test_stamps_out_of_order_late_or_ahead_of_the_clock_are_refused():
    est = Estimator()
    assert est.add("imu", imu(1.0)) == ""
    assert "not after" in est.add("imu", imu(1.0))
    assert "not after" in est.add("imu", imu(0.5))
    assert "late" in est.add("baro", PressureSample(0.5, 5000.0))      # before the horizon (1.0 - 0.15 s)
    assert "ahead of the clock" in est.add("imu", imu(15.0), now_s=1.0)
    assert est.add("imu", imu(1.02), now_s=1.0) == ""
    assert est.counters()["refused_readings"] == 4 and est.late == 1


def test_it_aligns_on_the_first_fix_and_a_reset_starts_it_again():
    est = Estimator()
    t = 0.0
    for k in range(30):
        t = 0.02 * k
        est.add("imu", imu(t))
        if k % 5 == 0:
            est.add("gnss", fix(t))
    x = est.estimate()
    assert x is not None and abs(x.position_ned_m[2]) < 0.5          # the antenna is 3 m above the origin
    assert est.status().aligned
    est.reset()
    assert est.estimate() is None and not est.status().aligned and est.resets == 1
    assert est.add("imu", imu(0.0)) == ""                             # time may start again after a reset


@pytest.mark.parametrize("field", ["fusion_delay_s", "gnss_timeout_s", "horizontal_sigma_limit_m"])
@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf])
def test_a_bad_setting_is_refused(field, value):
    with pytest.raises(ValueError, match=field):
        EstimatorConfig(**{field: value})


def glitch_run(reset_s):
    """A GNSS that jumps 60 m north at 20 s and stays there (the vehicle reset elsewhere, a new datum)."""
    jump = SensorFault.make("gnss", "jump", 0.0, 0.0, (60.0, 0.0, 0.0))
    frames = readings(45.0, faults=[(20.0, jump)])
    est = Estimator(config=EstimatorConfig(gnss_glitch_reset_s=reset_s))
    run(frames, est)
    return est, est.estimate().position_ned_m[0] - frames[-1][0][0]


def test_fixes_refused_for_the_glitch_time_reset_the_position_to_them():
    est, north_error = glitch_run(10.0)
    assert est.position_resets == 1 and est.nav.counters.rejected["gnss"] >= 45
    assert abs(north_error - 60.0) < 5.0                              # it follows the fixes again
    assert est.status().gnss_fresh and not est.status().gnss_glitching


def test_without_the_glitch_reset_it_refuses_them_for_ever():
    est, north_error = glitch_run(1e6)
    assert est.position_resets == 0 and abs(north_error) < 5.0 and est.status().gnss_glitching


def stuck_gnss(config=EstimatorConfig()):
    """A vehicle drifting in a 1.5 m/s wind whose receiver sticks at 30 s: the estimator and its last error."""
    from aerostat_ros.model.wind import WindConfig

    stuck = SensorFault.make("gnss", "stuck", 0.0, 0.0)
    frames = readings(60.0, faults=[(30.0, stuck)], wind=WindConfig(mean_ned_mps=(0.0, -1.5, 0.0)))
    est = Estimator(config=config)
    run(frames, est)
    return est, float(np.linalg.norm(est.estimate().position_ned_m - frames[-1][0]))


def test_a_stuck_receiver_is_seen_refused_and_counted_and_the_estimate_coasts_on():
    est, error_m = stuck_gnss()
    assert est.refused["stuck: the same gnss reading again"] >= 100          # 30 s of it at 5 Hz
    assert not est.status().gnss_fresh                                       # coasting, as in an outage
    assert error_m < 3.0                                                     # the IMU carries it on


def test_without_the_stuck_check_the_frozen_fix_holds_the_estimate_back():
    est, error_m = stuck_gnss(EstimatorConfig(stuck_after=0))
    assert est.refused["stuck: the same gnss reading again"] == 0
    assert error_m > 5.0                                                     # the check above fails: it lags


def forged_imu_run(consistent_reset_fixes):
    """One forged IMU sample within the part's range (150 m/s^2 forward, 10 ms after a real one, as issue 38 item 3
    sent) at 10 s: the estimate's velocity jumps while the GNSS goes on as before.  The estimator, and the largest
    position error from 12 s on."""
    from aerostat_ros.sensors.imu import ImuReading

    frames = readings(30.0)
    est = Estimator(config=EstimatorConfig(gnss_consistent_reset_fixes=consistent_reset_fixes))
    errors = []
    for truth, frame in frames:
        for sensor, r in frame:
            est.add(sensor, r)
            if sensor == "imu" and abs(r.t_s - 10.0) < 1e-9:
                est.add("imu", ImuReading(r.t_s + 0.01, np.array([150.0, 0.0, 0.0]), r.gyro_frd_radps))
        x = est.estimate()
        if x is not None and frames and x.t_s >= 12.0:
            errors.append(float(np.linalg.norm(x.position_ned_m - truth)))
    return est, max(errors)


def test_an_imu_the_gnss_disagrees_with_is_overruled_within_a_second():
    est, worst_m = forged_imu_run(3)
    assert est.imu_disagreements >= 1 and est.position_resets == est.imu_disagreements
    assert worst_m < 3.0, worst_m
    assert not est.status().gnss_glitching and est.status().position_ok


def test_without_the_consistency_reset_the_forged_sample_runs_the_estimate_away():
    est, worst_m = forged_imu_run(0)
    assert est.imu_disagreements == 0 and worst_m > 8.0, worst_m       # until the glitch reset, 10 s on


def test_fixes_agree_when_their_step_is_their_velocity_and_not_after_a_jump():
    from aerostat_ros.estimation.estimator import fixes_consistent

    c = FilterConfig()
    a = (10.0, np.zeros(3), np.array([1.0, 0.0, 0.0]), 0.05)
    moved = (10.2, np.array([0.2, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]), 0.05)
    jumped = (10.2, np.array([5.2, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]), 0.05)
    assert fixes_consistent(a, moved, c) and not fixes_consistent(a, jumped, c)
    assert not fixes_consistent(moved, a, c)                       # time going back is no step
