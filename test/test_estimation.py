"""The navigation filter (aerostat_ros.estimation) on the simulated sensors: it aligns, its errors stay within the
covariance it reports, it refuses a GNSS jump and counts it, it coasts through an outage with a growing covariance
and converges when the fix returns; each check with a case that must fail (the update disabled, the gate open)."""

import math
from dataclasses import replace

import numpy as np
import pytest

from aerostat_ros import frames
from aerostat_ros.estimation.ekf import FilterConfig, NavFilter
from aerostat_ros.estimation.feed import feed
from aerostat_ros.model.params import AerostatParams
from aerostat_ros.model.state import POSITION, PSI
from aerostat_ros.sensors.faults import SensorFault
from aerostat_ros.sensors.suite import SensorConfig, SensorSuite
from aerostat_ros.sim.engine import SimEngine


def fly(seconds, nav=None, faults=(), skip=None, heading_rad=0.7, seed=0):
    """The still vehicle's sensors into a filter for ``seconds``: faults as (t_s, SensorFault); skip: sensor -> the
    time from which it is not fed (its update disabled).  Returns the filter and, per frame, (t, position error,
    position sigma, heading error)."""
    skip = skip or {}
    e = SimEngine(AerostatParams())
    e.x[PSI] = heading_rad
    e.initial_state = e.x.copy()
    e.attach_sensors(SensorSuite(SensorConfig(seed=seed), e.params.altitude_m, e.params.gravity_mps2))
    nav = nav or NavFilter(FilterConfig())
    pending = sorted(faults, key=lambda f: f[0])
    history = []
    for _ in range(int(seconds * 50)):
        while pending and pending[0][0] <= e.t_s:
            e.sensors.inject(replace(pending.pop(0)[1], start_s=e.t_s))
        e.step(4)
        for name, reading in e.sensors.take_ready(e.t_s):
            if reading.t_s < skip.get(name, math.inf):
                feed(nav, name, reading)
        if nav.aligned:
            history.append((e.t_s, nav.hull_position_ned_m - e.x[POSITION], nav.position_sigma_m.copy(),
                            (frames.euler_zyx_from_quat(nav.q)[2] - e.x[PSI] + math.pi) % (2 * math.pi) - math.pi))
    return nav, history


def honest(history, after_s=20.0):
    """Each axis's error within 3 sigma of the filter's own covariance at least 95 % of the time."""
    rows = [(err, sig) for t, err, sig, _ in history if t >= after_s]
    inside = np.mean([np.abs(err) <= 3.0 * sig for err, sig in rows], axis=0)
    return bool((inside >= 0.95).all())


@pytest.fixture(scope="module")
def still():
    return fly(90.0)


def test_it_aligns_and_its_errors_stay_within_the_covariance_it_reports(still):
    nav, history = still
    assert nav.aligned and history
    assert honest(history)
    errors = np.array([err for t, err, _, _ in history if t >= 20.0])
    assert np.sqrt(np.mean(errors[:, 2] ** 2)) < 1.0                  # the barometer holds the height
    assert np.sqrt(np.mean(np.square([h for t, _, _, h in history if t >= 20.0]))) < math.radians(3.0)
    assert nav.counters.rejected == {} and nav.counters.accepted["gnss"] > 400


def test_without_the_gnss_update_the_same_checks_fail():
    nav, history = fly(90.0, skip={"gnss": 1.0})             # aligned on the first fix, then none
    errors = np.array([err for t, err, _, _ in history if t >= 20.0])
    assert np.abs(errors[:, :2]).max() > 5.0 or not honest(history)


def test_a_gnss_jump_is_refused_and_counted_and_the_estimate_stays():
    jump = SensorFault.make("gnss", "jump", 0.0, 5.0, (60.0, 0.0, 0.0))
    nav, history = fly(60.0, faults=[(40.0, jump)])
    assert nav.counters.rejected.get("gnss", 0) >= 20                 # 5 s of fixes at 5 Hz
    assert max(abs(err[0]) for t, err, _, _ in history if 40.0 <= t <= 46.0) < 5.0
    assert nav.last_innovations["gnss"].accepted                      # taken again after the jump


def test_with_the_gate_open_the_jump_drags_the_estimate():
    jump = SensorFault.make("gnss", "jump", 0.0, 5.0, (60.0, 0.0, 0.0))
    nav, history = fly(60.0, nav=NavFilter(FilterConfig(gate=math.inf)), faults=[(40.0, jump)])
    assert nav.counters.rejected.get("gnss", 0) == 0
    assert max(abs(err[0]) for t, err, _, _ in history if 40.0 <= t <= 46.0) > 5.0      # the check above fails


def sigma_at(history, t_s):
    return next(sig for t, _, sig, _ in history if t >= t_s)


def test_an_outage_grows_the_covariance_and_the_fix_brings_it_back():
    outage = SensorFault.make("gnss", "dropout", 0.0, 30.0)
    nav, history = fly(100.0, faults=[(40.0, outage)])
    before, during, after = sigma_at(history, 39.0)[0], sigma_at(history, 69.0)[0], sigma_at(history, 99.0)[0]
    assert during > 1.5 * before and after < 0.8 * during
    assert honest(history)


def test_with_the_update_disabled_after_the_outage_it_does_not_come_back():
    outage = SensorFault.make("gnss", "dropout", 0.0, 30.0)
    nav, history = fly(100.0, faults=[(40.0, outage)], skip={"gnss": 70.0})
    during, after = sigma_at(history, 69.0)[0], sigma_at(history, 99.0)[0]
    assert not after < 0.8 * during


def test_a_biased_barometer_shows_in_its_innovations_and_is_counted():
    bias = SensorFault.make("baro", "bias", 0.0, 0.0, (300.0,))
    nav, _ = fly(50.0, faults=[(30.0, bias)])
    assert nav.counters.rejected.get("baro", 0) > 0
    assert nav.last_innovations["baro"].test_ratio > 1.0


def test_bad_samples_are_refused_counted_and_leave_the_estimate_finite(still):
    nav = NavFilter(FilterConfig())
    nav.predict(0.0, [0.0, 0.0, -9.8], [0.0, 0.0, 0.0])
    nav.update_gnss([0.0, 0.0, -3.0], [0.0, 0.0, 0.0], (1.6, 1.6, 3.0), 0.05)
    for accel, gyro, t in (([math.nan, 0, 0], [0, 0, 0], 0.02), ([0, 0, -9.8], [math.inf, 0, 0], 0.04),
                           ([0, 0, -9.8], [0, 0, 0], -1.0), ([0, 0, -9.8], [0, 0, 0], math.nan)):
        assert not nav.predict(t, accel, gyro)
    assert nav.update_gnss([math.nan, 0.0, 0.0], [0.0] * 3, (1.6, 1.6, 3.0), 0.05) is None
    assert nav.update_gnss([0.0] * 3, [0.0] * 3, (0.0, 1.6, 3.0), 0.05) is None       # a zero sigma
    assert nav.update_pressure(-5.0) is None and nav.update_heading([0.0, 0.0, 0.0]) is None
    assert nav.counters.refused_inputs == 8
    assert np.isfinite(nav.p).all() and np.isfinite(nav.P).all() and nav.aligned
