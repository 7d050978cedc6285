"""The navigator (flight modes, missions, fence, failsafes) without ROS or MAVLink: a point vehicle that flies
each Guidance as a controller would (straight at the path speed, or towards the position target), on sim time."""

import math

import numpy as np
import pytest

from aerostat_ros.control.controller import IdleSetpoint, PathSetpoint, PositionSetpoint, VelocitySetpoint
from aerostat_ros.control.fence import Fence, inside_polygon
from aerostat_ros.control.link_watch import LinkWatch
from aerostat_ros.control.mission_items import (ChangeSpeed, Jump, LoiterTime, LoiterUnlimited, MissionRejected,
                                                ReturnToLaunch, Waypoint, check_mission)
from aerostat_ros.control.navigator import EventKind, MissionState, NavConfig, NavMode, Navigator
from aerostat_ros.control.scores import cross_track_m


class PointVehicle:
    """Flies the navigator's guidance: a path at its speed, a position at up to 1.5 m/s, a velocity as given."""

    def __init__(self, nav, position=(0.0, 0.0, 0.0), heading=0.0, dt=0.5):
        self.nav, self.p, self.heading, self.dt, self.t = nav, np.array(position, float), heading, dt, 0.0
        self.events = []
        nav.update(self.t, self.p, self.heading)

    def step(self, n=1, armed=True):
        for _ in range(n):
            g = self.nav.guidance
            if isinstance(g, PathSetpoint):
                self._toward(np.array(g.waypoints_ned_m[-1]), g.speed_mps)
            elif isinstance(g, PositionSetpoint):
                self._toward(np.array(g.position_ned_m), 1.5)
            elif isinstance(g, VelocitySetpoint):
                self.p = self.p + np.array(g.velocity_ned_mps) * self.dt
                self.heading += g.yaw_rate_radps * self.dt
            self.t += self.dt
            self.nav.update(self.t, self.p, self.heading, armed)
            self.events += self.nav.drain_events()

    def _toward(self, target, speed):
        d = target - self.p
        dist = float(np.linalg.norm(d))
        if dist > 1e-9:
            self.p = self.p + d / dist * min(dist, speed * self.dt)

    def reached(self):
        return [e.value for e in self.events if e.kind == EventKind.REACHED]

    def texts(self):
        return [e.value for e in self.events if e.kind == EventKind.TEXT]


def test_modes_are_entered_only_when_they_can_be_flown():
    nav = Navigator()
    assert nav.set_mode(NavMode.LOITER) == "needs a position (no odometry)"
    assert nav.mode == NavMode.MANUAL and nav.guidance == IdleSetpoint()
    PointVehicle(nav)
    assert nav.set_mode(NavMode.LOITER, position_ok=False) == "needs a position (no odometry)"
    assert nav.set_mode(NavMode.RTL, armed=False) == "disarmed: arm first"
    assert nav.set_mode(NavMode.AUTO) == "no mission loaded"
    assert nav.mode == NavMode.MANUAL
    assert nav.set_mode(NavMode.LOITER) == "" and isinstance(nav.guidance, PositionSetpoint)
    assert nav.set_mode(NavMode.LAND, armed=False) == ""
    assert nav.guidance == IdleSetpoint(stop=True) and [e.kind for e in nav.drain_events()] == [EventKind.DISARM]


def square(side=40.0, hold_s=0.0):
    return [Waypoint((0.0, side, 0.0)), Waypoint((side, side, 0.0), hold_s=hold_s), Waypoint((side, 0.0, 0.0)),
            Waypoint((0.0, 0.0, 0.0))]


def test_a_mission_is_flown_item_by_item_with_its_hold_and_speed_then_it_holds_at_the_end():
    nav = Navigator(NavConfig(wp_radius_m=2.0))
    v = PointVehicle(nav)
    nav.load_mission([ChangeSpeed(2.0)] + square(hold_s=10.0))
    assert nav.start_mission(0) == ""
    arrivals = {}
    for _ in range(400):
        v.step()
        for seq in v.reached():
            arrivals.setdefault(seq, v.t)
        if nav.progress.state == MissionState.COMPLETE:
            break
    assert v.reached() == [0, 1, 2, 3, 4]
    assert nav.progress.state == MissionState.COMPLETE and isinstance(nav.guidance, PositionSetpoint)
    assert np.linalg.norm(v.p) < 2.0
    assert nav.speed_mps == 2.0
    # the hold at item 2 (the second waypoint) lasts its 10 s before the next leg; each leg is flown at 2 m/s
    leg_s = 40.0 / 2.0
    assert arrivals[3] - arrivals[2] == pytest.approx(10.0 + leg_s, abs=2.0)
    assert arrivals[4] - arrivals[3] == pytest.approx(leg_s, abs=2.0)


def test_a_vehicle_that_cannot_move_reaches_nothing():
    nav = Navigator()
    v = PointVehicle(nav)
    nav.load_mission(square())
    assert nav.start_mission(0) == ""
    for _ in range(100):
        nav.update(v.t + 1, v.p, 0.0)        # the position never changes
    assert [e.value for e in nav.drain_events() if e.kind == EventKind.REACHED] == []
    assert nav.progress.state == MissionState.ACTIVE and nav.progress.current == 0


def test_hold_pauses_the_mission_and_auto_resumes_the_same_item():
    nav = Navigator()
    v = PointVehicle(nav)
    nav.load_mission(square(side=100.0))
    nav.set_mode(NavMode.AUTO)
    v.step(10)
    assert nav.set_mode(NavMode.HOLD) == ""
    held = v.p.copy()
    v.step(20)
    assert nav.progress.state == MissionState.PAUSED and np.linalg.norm(v.p - held) < 1e-9
    assert nav.set_mode(NavMode.AUTO) == "" and nav.progress.state == MissionState.ACTIVE and nav.progress.current == 0
    assert nav.guidance.waypoints_ned_m == ((0.0, 100.0, 0.0),)


def test_jumps_repeat_a_loop_the_given_number_of_times_and_loops_that_fly_nowhere_are_refused():
    nav = Navigator(NavConfig(wp_radius_m=1.0))
    v = PointVehicle(nav)
    nav.load_mission([Waypoint((10.0, 0.0, 0.0)), Waypoint((0.0, 0.0, 0.0)), Jump(0, 2), Waypoint((0.0, 5.0, 0.0))])
    nav.start_mission(0)
    for _ in range(300):
        v.step()
        if nav.progress.state == MissionState.COMPLETE:
            break
    assert v.reached() == [0, 1, 0, 1, 0, 1, 3]          # the loop three times: once, then repeated twice
    for bad in ([Jump(0, 1)], [Waypoint((1.0, 0.0, 0.0)), ChangeSpeed(1.0), Jump(1, -1)], [Jump(5, 1)]):
        with pytest.raises(MissionRejected):
            check_mission(bad)
    with pytest.raises(MissionRejected):
        check_mission([Waypoint((0.0, 0.0, 0.0))] * 1001)


def test_an_endless_jump_keeps_flying_and_each_update_stays_bounded():
    nav = Navigator(NavConfig(wp_radius_m=1.0))
    v = PointVehicle(nav)
    nav.load_mission([Waypoint((3.0, 0.0, 0.0)), Waypoint((0.0, 0.0, 0.0)), Jump(0, -1)])
    nav.start_mission(0)
    v.step(200)
    assert len(v.reached()) > 20 and nav.progress.state == MissionState.ACTIVE


def test_a_return_to_launch_item_flies_home_and_loiters_there():
    nav = Navigator()
    v = PointVehicle(nav, position=(5.0, 5.0, 0.0))
    nav.set_home((-20.0, 10.0, 0.0))
    nav.load_mission([Waypoint((30.0, 0.0, 0.0)), ReturnToLaunch()])
    nav.start_mission(0)
    v.step(200)
    assert nav.mode == NavMode.RTL and v.reached() == [0, 1]
    assert np.linalg.norm(v.p - np.array(nav.home_ned_m)) < 5.0
    assert "RTL: home reached, loitering" in v.texts()


def test_loiter_items_wait_their_time_or_for_ever():
    nav = Navigator(NavConfig(wp_radius_m=1.0))
    v = PointVehicle(nav)
    nav.load_mission([LoiterTime((5.0, 0.0, 0.0), 30.0), LoiterUnlimited((0.0, 5.0, 0.0))])
    nav.start_mission(0)
    v.step(40)
    assert v.reached() == [0] and nav.progress.current == 0     # 20 s in: still loitering at item 0
    v.step(200)
    assert v.reached() == [0, 1] and nav.progress.current == 1 and nav.progress.state == MissionState.ACTIVE


def test_a_fence_breach_triggers_the_action_once_and_report_only_does_not():
    poly = ((-50.0, -50.0), (-50.0, 50.0), (50.0, 50.0), (50.0, -50.0))
    assert inside_polygon((0.0, 0.0), list(poly)) and not inside_polygon((60.0, 0.0), list(poly))
    for action, expected in ((1, NavMode.RTL), (2, NavMode.LAND), (0, NavMode.VELOCITY)):
        nav = Navigator(NavConfig(fence_enable=True, fence_action=action))
        nav.load_fence(Fence(polygons=(poly,)))
        v = PointVehicle(nav)
        nav.set_mode(NavMode.VELOCITY)
        nav.velocity_target((2.0, 0.0, 0.0), 0.0)
        v.step(30)                         # 30 m north: inside
        assert nav.fence_breached == "" and nav.mode == NavMode.VELOCITY
        v.step(20) if action else v.step(40)
        assert nav.mode == expected, action
        assert nav.fence_breaches == 1 and any("Fence breach: outside fence polygon 1" in t for t in v.texts())
    # the maximum distance from home, and no action while disarmed
    nav = Navigator(NavConfig(fence_enable=True, fence_radius_m=20.0))
    v = PointVehicle(nav)
    nav.set_mode(NavMode.VELOCITY)
    nav.velocity_target((0.0, 2.0, 0.0), 0.0)
    v.step(30, armed=False)
    assert nav.fence_breached == "30 m from home, max 20"
    assert nav.mode == NavMode.VELOCITY and any("Fence breach" in t for t in v.texts())


def test_the_gcs_failsafe_acts_in_guided_modes_after_the_timeout_and_clears():
    nav = Navigator(NavConfig(fs_gcs_enable=1, fs_gcs_timeout_s=5.0))
    watch = LinkWatch(nav)
    PointVehicle(nav)
    nav.set_mode(NavMode.LOITER)
    watch.check(100.0, armed=True)
    assert not nav.gcs_failsafe                       # no ground station heard yet: nothing to lose
    watch.heartbeat(100.0)
    watch.check(104.9, armed=True)
    assert not nav.gcs_failsafe and nav.mode == NavMode.LOITER
    watch.check(105.1, armed=True)
    assert nav.gcs_failsafe and nav.mode == NavMode.RTL and nav.failsafe == "ground station lost"
    watch.heartbeat(106.0)
    assert not nav.gcs_failsafe and nav.mode == NavMode.RTL
    assert any("cleared" in e.value for e in nav.drain_events() if e.kind == EventKind.TEXT)
    for mode, enable, armed in ((NavMode.MANUAL, 1, True), (NavMode.LOITER, 0, True), (NavMode.LOITER, 1, False)):
        nav = Navigator(NavConfig(fs_gcs_enable=enable))
        watch = LinkWatch(nav)
        PointVehicle(nav)
        nav.set_mode(mode)
        watch.heartbeat(0.0)
        watch.check(60.0, armed=armed)
        assert nav.mode == mode and not nav.gcs_failsafe, (mode, enable, armed)


def test_velocity_sticks_are_body_axes_and_an_external_target_times_out():
    nav = Navigator(NavConfig(velocity_max_mps=1.0, climb_max_mps=0.3, yaw_rate_max_radps=0.1))
    watch = LinkWatch(nav)
    PointVehicle(nav, heading=math.pi / 2)            # facing east
    nav.set_mode(NavMode.VELOCITY)
    nav.set_sticks(1.0, 0.5, 1.0, -1.0)
    assert nav.guidance.velocity_ned_mps == pytest.approx((-0.5, 1.0, -0.3))
    assert nav.guidance.yaw_rate_radps == -0.1
    assert nav.velocity_target((0.0, 0.0, 0.5), 0.0) == ""
    watch.velocity_target(10.0)
    nav.set_sticks(None, None, None, None)
    watch.check(10.5, armed=True)
    assert nav.guidance.velocity_ned_mps == (0.0, 0.0, 0.5)
    watch.check(11.5, armed=True)
    assert nav.guidance.velocity_ned_mps == (0.0, 0.0, 0.0)
    nav.set_mode(NavMode.LOITER)
    assert "VELOCITY" in nav.velocity_target((1.0, 0.0, 0.0), 0.0)
    with pytest.raises(MissionRejected):
        nav.set_mode(NavMode.VELOCITY)
        nav.velocity_target((math.nan, 0.0, 0.0), 0.0)


def test_loiter_sticks_move_the_target_at_the_loiter_speed_on_a_bounded_lead():
    nav = Navigator(NavConfig(loiter_speed_mps=0.5))
    v = PointVehicle(nav)
    nav.set_mode(NavMode.LOITER)
    nav.set_sticks(1.0, 0.0, 0.0, 0.0)
    for t in np.arange(0.5, 3.01, 0.5):                # 3 s of full stick, the vehicle not moving
        nav.update(float(t), v.p, 0.0)
    assert nav.guidance.position_ned_m == pytest.approx((1.5, 0.0, 0.0))
    for t in range(4, 100):
        nav.update(float(t), v.p, 0.0)
    assert nav.guidance.position_ned_m[0] == pytest.approx(5.0)      # the lead: 10 s of stick rate


def test_go_to_flies_there_and_holds_its_heading_and_bad_targets_are_refused():
    nav = Navigator()
    v = PointVehicle(nav)
    assert "LOITER" in nav.go_to((50.0, 0.0, 0.0), change_mode=False)
    assert nav.go_to((50.0, 30.0, 0.0), heading_rad=1.0, speed_mps=2.5) == ""
    assert nav.mode == NavMode.LOITER and nav.guidance.speed_mps == 2.5
    v.step(60)
    assert np.linalg.norm(v.p - (50.0, 30.0, 0.0)) < 1.0
    assert isinstance(nav.guidance, PositionSetpoint) and nav.guidance.heading_rad == 1.0
    for bad in ((math.nan, 0.0, 0.0), (1e7, 0.0, 0.0), (1.0, 2.0)):
        with pytest.raises(MissionRejected):
            nav.go_to(bad)
    with pytest.raises(MissionRejected):
        nav.go_to((1.0, 0.0, 0.0), speed_mps=math.inf)
    assert nav.guidance.position_ned_m == (50.0, 30.0, 0.0)          # kept


def test_mission_items_refuse_what_cannot_be_flown():
    for make in (lambda: Waypoint((0.0, 0.0, math.nan)), lambda: Waypoint((0.0, 0.0, 0.0), hold_s=-1.0),
                 lambda: Waypoint((0.0, 0.0, 0.0), acceptance_radius_m=0.0), lambda: LoiterTime((0, 0, 0), math.inf),
                 lambda: ChangeSpeed(0.0), lambda: ChangeSpeed(100.0), lambda: Jump(0, -5),
                 lambda: Waypoint((0.0, 0.0, 0.0), yaw_rad=math.nan), lambda: Fence(polygons=(((0, 0), (1, 1)),)),
                 lambda: Fence(circles=(((0.0, 0.0), -1.0),))):
        with pytest.raises(MissionRejected):
            make()


def test_cross_track_is_the_distance_to_the_nearest_leg():
    corners = [(0.0, 0.0), (20.0, 0.0), (20.0, 20.0)]
    assert cross_track_m([(10.0, 0.0), (20.0, 7.0)], corners) == pytest.approx([0.0, 0.0])
    assert cross_track_m([(0.0, 5.0), (10.0, -3.0), (20.0, 25.0), (-4.0, -3.0)], corners) == \
        pytest.approx([5.0, 3.0, 5.0, 5.0])          # beyond a leg's end: the distance to that corner
    assert cross_track_m([(30.0, 10.0)], corners) != pytest.approx([0.0])


def test_a_loop_of_endless_jumps_that_flies_nowhere_is_refused_wherever_it_sits():
    wp = Waypoint((10.0, 0.0, 0.0))
    with pytest.raises(MissionRejected, match="items 1, 3: jumps for ever"):
        check_mission([wp, Jump(3, -1), Waypoint((0.0, 5.0, 0.0)), Jump(1, -1)])   # WP2 never flown
    with pytest.raises(MissionRejected, match="flies nowhere"):
        check_mission([wp, ChangeSpeed(2.0), Jump(3, -1), Jump(1, -1)])
    with pytest.raises(MissionRejected, match="items 2, 4: jumps for ever"):
        check_mission([wp, wp, Jump(4, -1), wp, Jump(2, -1)])        # forward then back over a waypoint it skips
    check_mission([wp, Jump(0, -1)])                                  # an endless loop over a waypoint flies
    check_mission([wp, Jump(3, 2), wp, Jump(1, -1)])                  # a counted jump ends its loop
    check_mission([Jump(2, -1), ChangeSpeed(1.0), wp])                # a forward jump to a waypoint


def test_a_fence_that_encloses_nothing_is_refused():
    with pytest.raises(MissionRejected, match="encloses nothing"):
        Fence(polygons=(((1.0, 1.0), (1.0, 1.0), (1.0, 1.0)),))
    with pytest.raises(MissionRejected, match="encloses nothing"):
        Fence(polygons=(((0.0, 0.0), (10.0, 0.0), (20.0, 0.0)),))    # collinear
    with pytest.raises(MissionRejected, match="radius"):
        Fence(circles=(((0.0, 0.0), 1e-30),))
    with pytest.raises(MissionRejected, match="encloses nothing"):
        Fence(polygons=(((0.0, 0.0), (math.nan, 0.0), (0.0, 1.0)),))
    Fence(polygons=(((0.0, 0.0), (0.0, 10.0), (10.0, 0.0)),), circles=(((0.0, 0.0), 1.0),))


@pytest.mark.parametrize("origin_alt_m, down_m, refused", [
    (0.0, 100.0, False), (0.0, 1000.0, True),              # 1 km below sea level: under the ground
    (0.0, -79_000.0, False), (0.0, -81_000.0, True),       # above 80 km: out of the model's atmosphere
    (20_000.0, 15_000.0, False), (20_000.0, -61_000.0, True),
])
def test_targets_below_the_ground_or_above_the_atmosphere_are_refused(origin_alt_m, down_m, refused):
    nav = Navigator(NavConfig(origin_alt_m=origin_alt_m))
    nav.update(0.0, (0.0, 0.0, 0.0), 0.0)
    assert nav.set_mode(NavMode.LOITER, armed=True) == ""
    mission = [Waypoint((10.0, 0.0, down_m))]
    if refused:
        with pytest.raises(MissionRejected, match="above sea level"):
            nav.go_to((10.0, 0.0, down_m))
        with pytest.raises(MissionRejected, match="item 0"):
            nav.load_mission(mission)
        assert nav.mission == ()
    else:
        assert nav.go_to((10.0, 0.0, down_m)) == ""
        nav.load_mission(mission)
        assert len(nav.mission) == 1
