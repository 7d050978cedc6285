"""The vehicle flying on an estimate (aerostat_ros.mavlink.estimator, no ROS): the estimator's status becomes
EKF_STATUS_REPORT's and ESTIMATOR_STATUS's flags and ratios and SYS_STATUS's AHRS health; the position modes wait
for a good position; armed in one, a position no longer good enough is the EKF failsafe (LAND by default), and a
good one clears it; a bad status is refused and counted.  The truth goes out as SIM_STATE."""

import math

import pytest

from aerostat_ros.control.navigator import NavConfig, NavMode
from aerostat_ros.mavlink import mavlink2 as mav
from aerostat_ros.mavlink.estimator import STATUS_STALE_S
from aerostat_ros.mavlink.modes import NUMBER_OF_NAV
from aerostat_ros.mavlink.telemetry import TelemetryRejected
from aerostat_ros.mavlink.vehicle import Vehicle, VehicleConfig
from test_mavlink_vehicle import Clock, Recorder, command

GOOD = {"aligned": "true", "attitude_ok": "true", "velocity_ok": "true", "horizontal_position_ok": "true",
        "vertical_position_ok": "true", "position_ok": "true", "gnss_fresh": "true", "gnss_glitching": "false",
        "horizontal_sigma_m": "1.3", "vertical_sigma_m": "0.4", "velocity_sigma_mps": "0.05",
        "attitude_sigma_rad": "0.01", "velocity_test_ratio": "0.2", "horizontal_position_test_ratio": "0.3",
        "vertical_position_test_ratio": "0.1", "heading_test_ratio": "nan"}
COASTING = {**GOOD, "gnss_fresh": "false", "horizontal_position_ok": "false", "position_ok": "false",
            "horizontal_sigma_m": "6.2"}


def flying(fs_ekf_action=1):
    """A vehicle on the estimate, armed, its pose and a good status in."""
    clock = Clock()
    v = Vehicle(VehicleConfig(state_source="estimate", nav=NavConfig(fs_ekf_action=fs_ekf_action)), Recorder(),
                clock=clock)
    v.intake.take_pose(1.0, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0] * 3, [0.0] * 3, [0.0] * 3)
    v.intake.take_estimator_status(GOOD)
    v.telemetry.armed = True
    v.due()
    return v, clock


def built(v, name):
    return v.build(getattr(mav, f"MAVLINK_MSG_ID_{name}"))


def texts(messages):
    """The STATUSTEXTs, each long one's chunks joined (they share an id)."""
    out, chunks = [], {}
    for m in messages:
        if m.get_type() != "STATUSTEXT":
            continue
        if m.id == 0:
            out.append(m.text)
        else:
            chunks[m.id] = chunks.get(m.id, "") + m.text
    return out + list(chunks.values())


def test_a_good_estimate_sets_the_flags_and_ratios_the_ground_stations_read():
    v, _ = flying()
    ekf = built(v, "EKF_STATUS_REPORT")
    for flag in ("ATTITUDE", "VELOCITY_HORIZ", "POS_HORIZ_ABS", "POS_VERT_ABS", "PRED_POS_HORIZ_ABS"):
        assert ekf.flags & getattr(mav, f"EKF_{flag}")
    assert not ekf.flags & (mav.EKF_CONST_POS_MODE | mav.EKF_UNINITIALIZED | mav.EKF_GPS_GLITCHING)
    assert (ekf.velocity_variance, ekf.pos_horiz_variance, ekf.compass_variance) == pytest.approx((0.2, 0.3, 0.0))
    est = built(v, "ESTIMATOR_STATUS")
    assert est.flags & mav.ESTIMATOR_POS_HORIZ_ABS and est.pos_horiz_accuracy == pytest.approx(1.3)
    assert built(v, "SYS_STATUS").onboard_control_sensors_health & mav.MAV_SYS_STATUS_AHRS
    assert command(v, mav.MAV_CMD_DO_SET_MODE, 1, NUMBER_OF_NAV[NavMode.LOITER])[0].result == mav.MAV_RESULT_ACCEPTED


def test_coasting_or_no_status_takes_the_position_flags_away():
    v, clock = flying()
    v.intake.take_estimator_status(COASTING)
    ekf = built(v, "EKF_STATUS_REPORT")
    assert ekf.flags & mav.EKF_CONST_POS_MODE and not ekf.flags & mav.EKF_POS_HORIZ_ABS
    assert ekf.flags & mav.EKF_POS_VERT_ABS                         # the barometer still holds the height
    clock.t += STATUS_STALE_S + 0.1                                  # the estimator silent, the poses not
    v.telemetry.updated_monotonic = clock.t
    assert built(v, "EKF_STATUS_REPORT").flags == mav.EKF_UNINITIALIZED
    assert built(v, "EKF_STATUS_REPORT").pos_horiz_variance == 1.0
    assert not built(v, "SYS_STATUS").onboard_control_sensors_health & mav.MAV_SYS_STATUS_AHRS
    assert v.prearm_failure().startswith("estimator")


def test_the_position_lost_in_loiter_is_the_ekf_failsafe_and_a_good_one_clears_it():
    v, clock = flying()
    command(v, mav.MAV_CMD_DO_SET_MODE, 1, NUMBER_OF_NAV[NavMode.LOITER])
    v.intake.take_estimator_status(COASTING)
    out = v.due()
    assert v.nav.mode == NavMode.LAND and v.nav.ekf_failsafe
    assert any("EKF failsafe" in t and "LAND" in t for t in texts(out))
    assert v.health()[0] == "warn" and v.system_status() == mav.MAV_STATE_CRITICAL
    v.telemetry.armed = True                                          # armed again: LOITER still refused, and why
    denied = command(v, mav.MAV_CMD_DO_SET_MODE, 1, NUMBER_OF_NAV[NavMode.LOITER])
    assert denied[0].result == mav.MAV_RESULT_DENIED
    assert any("needs a position (position estimate not good enough" in t for t in texts(v.due()))
    v.intake.take_estimator_status(GOOD)
    assert any("EKF failsafe cleared" in t for t in texts(v.due()))
    assert not v.nav.ekf_failsafe
    assert command(v, mav.MAV_CMD_DO_SET_MODE, 1, NUMBER_OF_NAV[NavMode.LOITER])[0].result == mav.MAV_RESULT_ACCEPTED


def test_with_the_failsafe_set_to_report_only_the_mode_stays():
    v, _ = flying(fs_ekf_action=0)
    command(v, mav.MAV_CMD_DO_SET_MODE, 1, NUMBER_OF_NAV[NavMode.LOITER])
    v.intake.take_estimator_status(COASTING)
    out = v.due()
    assert v.nav.mode == NavMode.LOITER and v.nav.ekf_failsafe       # reported, not acted on: the check above fails
    assert any("EKF failsafe" in t for t in texts(out))


def test_a_vehicle_on_the_truth_has_a_perfect_estimator_and_no_failsafe():
    clock = Clock()
    v = Vehicle(VehicleConfig(state_source="truth"), Recorder(), clock=clock)
    v.intake.take_pose(1.0, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0] * 3, [0.0] * 3, [0.0] * 3)
    v.telemetry.armed = True
    v.due()
    ekf = built(v, "EKF_STATUS_REPORT")
    assert ekf.flags & mav.EKF_POS_HORIZ_ABS and ekf.pos_horiz_variance == 0.0 and not v.nav.ekf_failsafe
    sim = built(v, "SIM_STATE")                                       # the truth is the pose it flies on
    assert sim.lat_int == pytest.approx(31.025e7, abs=2) and sim.q1 == 1.0


def test_sim_state_carries_the_truth_beside_the_estimate():
    v, _ = flying()
    v.intake.take_truth(1.0, [10.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0] * 3)
    sim, gpi = built(v, "SIM_STATE"), built(v, "GLOBAL_POSITION_INT")
    assert sim.lat_int - gpi.lat == pytest.approx(10.0 / 111_000 * 1e7, rel=0.02)     # 10 m north of the estimate
    assert sim.vn == pytest.approx(0.5)


@pytest.mark.parametrize("key, value", [
    ("position_ok", "maybe"), ("aligned", ""), ("horizontal_sigma_m", "nan"), ("vertical_sigma_m", "inf"),
    ("horizontal_sigma_m", "-1"), ("velocity_sigma_mps", "1e300"), ("velocity_test_ratio", "abc"),
    ("heading_test_ratio", "-0.5"), ("gnss_fresh", None),
])
def test_a_bad_status_is_refused_counted_and_the_last_good_one_kept(key, value):
    v, _ = flying()
    bad = {**COASTING, key: value} if value is not None else {k: x for k, x in COASTING.items() if k != key}
    with pytest.raises(TelemetryRejected):
        v.intake.take_estimator_status(bad)
    assert v.counters.telemetry_rejected == 1
    assert v.estimator.position_ok and built(v, "EKF_STATUS_REPORT").flags & mav.EKF_POS_HORIZ_ABS
    assert all(math.isfinite(x) for x in (built(v, "EKF_STATUS_REPORT").pos_horiz_variance,))


def test_a_status_the_estimates_contradict_is_refused():
    """A status that says aligned while every estimate of the last second held no state is not the estimator's
    (a forged one), nor one that says aligned while every estimate held a state; beside both kinds it is taken."""
    from aerostat_ros.mavlink.estimator import ESTIMATE_WINDOW_S, EstimatorTelemetry

    clock = Clock()
    est = EstimatorTelemetry(clock, in_use=True)
    est.take_status(GOOD)                               # no estimates yet: nothing to check it against
    est.take_estimate(False)
    clock.t += ESTIMATE_WINDOW_S / 2
    with pytest.raises(TelemetryRejected, match="says aligned, but every estimate of the last 1 s held no state"):
        est.take_status(GOOD)
    est.take_status({**GOOD, "aligned": "false", "position_ok": "false"})
    assert not est.status["aligned"]
    est.take_estimate(True)                             # aligning: both kinds within the window, both statuses taken
    est.take_status(GOOD)
    assert est.status["aligned"]
    clock.t += 2 * ESTIMATE_WINDOW_S
    est.take_estimate(True)
    with pytest.raises(TelemetryRejected, match="says not aligned, but every estimate of the last 1 s held a state"):
        est.take_status({**GOOD, "aligned": "false"})
    assert est.status["aligned"]                        # the last good one kept


def statustexts(messages):
    return [(m.severity, m.text) for m in messages if m.get_type() == "STATUSTEXT"]


def test_the_ground_station_is_told_when_the_gnss_is_lost_and_when_it_is_back():
    """As ArduPilot's EKF3 tells it ("stopped aiding", "is using GPS"): once each way, a warning and a notice;
    a status that does not change says nothing (the failing case)."""
    from aerostat_ros.mavlink.monitors import GNSS_BACK, GNSS_LOST

    v, clock = flying(fs_ekf_action=0)
    assert not any(GNSS_LOST in t for _, t in statustexts(v.due()))
    v.intake.take_estimator_status({**GOOD, "gnss_fresh": "false"})
    out = v.due()
    assert GNSS_LOST in texts(out)                             # in two chunks: it is longer than 50 characters
    assert {s for s, t in statustexts(out) if t.startswith("EKF IMU0")} == {mav.MAV_SEVERITY_WARNING}
    v.intake.take_estimator_status({**GOOD, "gnss_fresh": "false"})
    assert not any(t.startswith("EKF IMU0") for _, t in statustexts(v.due()))      # no news: nothing said
    v.intake.take_estimator_status(GOOD)
    assert (mav.MAV_SEVERITY_INFO, GNSS_BACK) in statustexts(v.due())


def test_a_failsafe_ended_by_disarming_says_the_estimate_is_still_bad():
    """The EKF failsafe's LAND disarms the vehicle: the failsafe ends, but the message says the vehicle is
    disarmed and the estimate still not good enough, as a warning; "cleared" is for an estimate good again."""
    v, clock = flying()
    command(v, mav.MAV_CMD_DO_SET_MODE, 1, NUMBER_OF_NAV[NavMode.LOITER])
    v.intake.take_estimator_status(COASTING)
    v.due()
    v.telemetry.armed = False                                 # LAND stopped the thrust and disarmed
    out = v.due()
    over = [t for t in texts(out) if t.startswith("EKF failsafe")]
    assert len(over) == 1 and over[0].startswith("EKF failsafe over: disarmed in LAND; the position estimate is "
                                                  "still not good enough"), over
    assert {s for s, t in statustexts(out) if t.startswith("EKF failsafe")} == {mav.MAV_SEVERITY_WARNING}
    assert not v.nav.ekf_failsafe and "cleared" not in over[0]
