"""The reference controller without ROS (aerostat_ros/control): the closed loop's eigenvalues where the study says,
a position step, station keeping in a steady wind, a path, the anti-windup, and bad setpoints and parameters."""

import math

import numpy as np
import pytest

from aerostat_ros.sim.closed_loop import fly
from aerostat_ros.control.controller import (Mode, PathSetpoint, PositionSetpoint, SetpointRejected,
                                             StationKeepingController, VelocitySetpoint)
from aerostat_ros.control.design import (N_AUG, closed_loop_matrix, design, max_forward_speed, trim_at_speed)
from aerostat_ros.control.params import TABLE, ControllerParams
from aerostat_ros.model.dynamics import Model
from aerostat_ros.model.params import preset
from aerostat_ros.model.state import STATE_SIZE, VELOCITY, WRENCH_SIZE, X_N, Y_E
from aerostat_ros.model.wind import WindConfig
from aerostat_ros.studies.closed_loop import closed_loop_point

PARAMS = preset("demo_15m")
MODEL = Model(PARAMS)


@pytest.fixture(scope="module")
def schedule():
    return design(MODEL, np.linspace(0.0, max_forward_speed(MODEL, 200.0), 9))


@pytest.mark.parametrize("ratio", [0.05, 0.5, 2.5])
def test_the_closed_loop_is_stable_at_every_reachable_speed_where_the_open_loop_is_not(ratio):
    point = closed_loop_point((PARAMS, ratio, 200.0))
    assert point.stable_everywhere and point.closed_loop_max_speed_mps == pytest.approx(point.reachable_speed_mps)
    assert max(point.closed_loop_max_real) < -0.05 and point.least_damping > 0.3
    if ratio < 1.0:                      # the open loop goes unstable on the way (Fig. 26)
        assert max(point.open_loop_max_real) > 0.0
        assert point.open_loop_max_speed_mps < 0.9 * point.reachable_speed_mps


def test_without_its_gain_the_loop_is_the_open_loop_and_the_check_fails(schedule):
    trim = trim_at_speed(MODEL, 4.0)                     # above the demo's open-loop threshold
    lam = np.linalg.eigvals(closed_loop_matrix(MODEL, trim, np.zeros((WRENCH_SIZE, N_AUG))))
    assert lam.real.max() > 0.0
    gain, _, _ = schedule.at(4.0)
    assert np.linalg.eigvals(closed_loop_matrix(MODEL, trim, gain)).real.max() < 0.0


def test_a_position_step_settles_without_overshoot(schedule):
    c = StationKeepingController(schedule)
    c.set_position(PositionSetpoint((20.0, 0.0, 0.0), 0.0))
    f = fly(PARAMS, c, 120.0)
    north = f.states[:, X_N]
    outside = np.where(np.abs(north - 20.0) > 1.0)[0]
    assert f.t[outside[-1] + 1] < 45.0                   # within 1 m (5 %) for good after 45 s (measured 36.7 s)
    assert north.max() - 20.0 < 0.5                       # overshoot (measured 0.0002 m)
    assert abs(north[-1] - 20.0) < 0.2 and np.max(np.abs(f.states[:, Y_E])) < 0.5


@pytest.mark.slow
def test_it_holds_station_in_a_steady_wind(schedule):
    c = StationKeepingController(schedule)
    c.set_position(PositionSetpoint((0.0, 0.0, 0.0), 0.0))
    f = fly(PARAMS, c, 300.0, wind=WindConfig(mean_ned_mps=(0.0, -1.5, 0.0)))
    dist = np.hypot(f.states[:, X_N], f.states[:, Y_E])
    assert dist.max() < 2.0 and np.all(dist[f.t > 60.0] < 1.0)
    assert f.thrust_n[-1].sum() > 10.0                   # it is working against the wind
    uncontrolled = StationKeepingController(schedule)    # the same check fails with nobody flying
    drift = fly(PARAMS, uncontrolled, 300.0, wind=WindConfig(mean_ned_mps=(0.0, -1.5, 0.0)))
    assert np.hypot(drift.states[-1, X_N], drift.states[-1, Y_E]) > 100.0


@pytest.mark.slow
def test_a_square_path_reaches_every_waypoint_then_holds(schedule):
    square = ((200.0, 0.0, 0.0), (200.0, 200.0, 0.0), (0.0, 200.0, 0.0), (0.0, 0.0, 0.0))
    c = StationKeepingController(schedule)
    c.set_path(PathSetpoint(square, 1.5), np.zeros(STATE_SIZE))
    f = fly(PARAMS, c, 900.0)                      # 800 m at 1.5 m/s, slowing for each corner
    reached = {o.path_index for o in f.outputs}
    assert {0, 1, 2, 3} <= reached and c.mode == Mode.POSITION_HOLD
    corners = [(0.0, 0.0)] + [s[:2] for s in square]

    def cross_track(pt):
        best = math.inf
        for a, b in zip(corners[:-1], corners[1:]):
            a, b = np.array(a), np.array(b)
            u = np.clip(np.dot(pt - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
            best = min(best, float(np.linalg.norm(pt - (a + u * (b - a)))))
        return best

    xt = np.array([cross_track(p) for p in f.states[:, [X_N, Y_E]]])
    assert np.percentile(xt, 95) < 2.0 and xt.max() < 3.0          # measured 0.59 and 2.6 m


@pytest.mark.slow
def test_saturation_does_not_wind_the_integrators_up(schedule):
    """A large step with little force, reversed half way: with the anti-windup the reversal overshoots less, and
    the integrators end near empty; with it off (a tolerance no residual reaches) the check fails."""
    def reversal(tolerance_n):
        c = StationKeepingController(schedule, ControllerParams(max_force_n=15.0, saturation_tolerance_n=tolerance_n))
        c.set_position(PositionSetpoint((40.0, 0.0, 0.0), 0.0))
        state = {}

        def on_sample(t, x, out):
            if "t" not in state and x[X_N] > 20.0:
                c.set_position(PositionSetpoint((0.0, 0.0, 0.0), 0.0))
                state["t"] = t
        f = fly(PARAMS, c, 600.0, on_sample=on_sample)
        return -f.states[f.t > state["t"], X_N].min(), abs(f.outputs[-1].integrator_n[0])

    overshoot, held = reversal(1.0)
    wound_overshoot, wound_held = reversal(1000.0)
    assert overshoot < 11.5 and held < 0.5
    assert wound_overshoot > overshoot + 1.5 and wound_held > 1.0


def test_a_gap_in_the_estimates_winds_no_integrator_when_held(schedule):
    """Updates at 50 Hz with a steady position error, a 5 s gap (the node sends zero meanwhile and holds the
    controller), updates again: held, the integrators go on from where they were; not held (the failing case), the
    first update after the gap integrates half a second of error at once, and the comparison with the last
    request (not what was sent) makes it worse."""
    x = np.zeros(STATE_SIZE)

    def integrator_jump(hold: bool):
        c = StationKeepingController(schedule)
        c.set_position(PositionSetpoint((30.0, 0.0, 0.0), 0.0))
        for k in range(50):
            out = c.update(0.02 * k, x)
        before = out.integrator_n.copy()
        per_step = np.abs(before - c.update(0.02 * 50, x).integrator_n)
        if hold:
            c.hold()
        after = c.update(0.02 * 50 + 5.0, x).integrator_n
        return np.abs(after - before).max(), per_step.max()

    held, per_step = integrator_jump(True)
    assert held <= 2.0 * per_step + 1e-9
    unheld, _ = integrator_jump(False)
    assert unheld > 10.0 * per_step


@pytest.mark.parametrize("make", [
    lambda: PositionSetpoint((math.nan, 0.0, 0.0)), lambda: PositionSetpoint((0.0, math.inf, 0.0)),
    lambda: PositionSetpoint((1e9, 0.0, 0.0)), lambda: PositionSetpoint((0.0, 0.0)),
    lambda: PositionSetpoint((0.0, 0.0, 0.0), math.nan), lambda: VelocitySetpoint((0.0, 0.0, 1e4)),
    lambda: VelocitySetpoint((0.0, 0.0, 0.0), math.inf), lambda: PathSetpoint(()),
    lambda: PathSetpoint(((0.0, 0.0, 0.0),), speed_mps=-1.0), lambda: PathSetpoint(((0.0, math.nan, 0.0),)),
])
def test_bad_setpoints_are_rejected_and_the_last_good_one_stays(schedule, make):
    c = StationKeepingController(schedule)
    good = PositionSetpoint((5.0, 0.0, 0.0), 0.0)
    c.set_position(good)
    with pytest.raises(SetpointRejected):
        make()
    assert c.setpoint is good and c.mode == Mode.POSITION_HOLD
    out = c.update(0.0, np.zeros(STATE_SIZE))
    assert np.all(np.isfinite(out.wrench_frd))
    with pytest.raises(ValueError):
        c.update(0.1, np.full(STATE_SIZE, math.nan))


def test_idle_is_a_zero_request_and_every_request_is_within_the_limits(schedule):
    c = StationKeepingController(schedule)
    assert np.all(c.update(0.0, np.zeros(STATE_SIZE)).wrench_frd == 0.0)
    c.set_position(PositionSetpoint((1e5, 0.0, 0.0), 0.0))
    out = c.update(0.0, np.zeros(STATE_SIZE))
    p = ControllerParams()
    assert out.saturated or np.all(np.abs(out.wrench_frd[:3]) <= p.max_force_n)
    assert np.all(np.abs(out.wrench_frd[:3]) <= p.max_force_n) and np.all(np.abs(out.wrench_frd[3:]) <= p.max_moment_nm)


def test_the_parameter_table_checks_every_value_and_names_it():
    for name, p in TABLE.items():
        assert p.low <= p.default <= p.high and p.unit and p.description
        for bad in (math.nan, math.inf, p.low - 1.0, p.high * 2 + 1.0, "1", True):
            with pytest.raises(ValueError, match=name):
                ControllerParams(**{name: bad})
    with pytest.raises(ValueError, match="unknown controller parameter"):
        ControllerParams.from_dict({"gain": 1.0})


def test_the_closed_loop_study_cli_writes_its_files_and_refuses_bad_arguments(tmp_path, capsys):
    from aerostat_ros.cli import study

    assert study.main(["closed-loop", "--points", "2", "--executor", "serial", "--no-progress",
                       "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "stable at every reachable speed for every mass ratio: yes" in out
    assert len((tmp_path / "closed_loop.csv").read_text().splitlines()) == 3
    assert (tmp_path / "closed_loop.png").stat().st_size > 10_000
    assert (tmp_path / "closed_loop_speeds.csv").read_text().count("\n") == 1 + 2 * 25
    assert study.main(["closed-loop", "--ratio-min", "2", "--ratio-max", "1", "--out", str(tmp_path)]) == 2
    assert "above --ratio-max" in capsys.readouterr().err


def test_a_path_is_bounded_in_length_and_its_waypoints_converted_once(schedule):
    """A path of more waypoints than a mission may have is refused (a 100 000-pose path stalled the controller);
    the waypoints are converted when the path is set, not at every update."""
    from aerostat_ros.control.controller import MAX_PATH_WAYPOINTS

    with pytest.raises(SetpointRejected, match=f"at most {MAX_PATH_WAYPOINTS} waypoints, got 100000"):
        PathSetpoint(tuple((float(i), 0.0, 0.0) for i in range(100_000)))
    sp = PathSetpoint(tuple((float(i), 0.0, 0.0) for i in range(MAX_PATH_WAYPOINTS)))
    c = StationKeepingController(schedule)
    x = np.zeros(STATE_SIZE)
    c.set_path(sp, x)
    converted = c.path_waypoints
    assert converted.shape == (MAX_PATH_WAYPOINTS, 3)
    for k in range(5):
        c.update(0.1 * k, x)
    assert c.path_waypoints is converted and c.mode == Mode.PATH


@pytest.mark.parametrize("speed_mps", [1.0, 1.5])
def test_a_go_to_flies_at_its_speed_not_at_the_controllers_maximum(schedule, speed_mps):
    """A single waypoint 200 m away, diagonal, at a speed below max_speed_mps (2 m/s): once up to speed, the ground
    speed stays within 10 % of the one asked, not at the maximum as the carrot's catch-up flew it (issue 39: 1.96
    m/s for 1.5)."""
    c = StationKeepingController(schedule)
    c.set_path(PathSetpoint(((140.0, 140.0, 0.0),), speed_mps), np.zeros(STATE_SIZE))
    f = fly(PARAMS, c, 198.0 / speed_mps + 20.0)     # the leg at its speed, and 20 s to speed up and slow down
    left_m = np.hypot(f.states[-1, X_N] - 140.0, f.states[-1, Y_E] - 140.0)
    assert left_m < 3.0, left_m                    # and it arrives: the cap is the leg's speed, not the carrot's
    ground = np.hypot(f.states[:, VELOCITY][:, 0], f.states[:, VELOCITY][:, 1])
    up_to_speed = f.t[np.argmax(ground > 0.9 * speed_mps)]
    cruise = ground[(f.t >= up_to_speed) & (np.hypot(f.states[:, X_N], f.states[:, Y_E]) < 150.0)]
    assert len(cruise) > 500
    assert 0.9 * speed_mps < cruise.min() and cruise.max() < 1.1 * speed_mps, (cruise.min(), cruise.max())
