"""The mission protocol (MISSION, FENCE, RALLY), guided commands, position targets and failsafes of the MAVLink
vehicle, without ROS or sockets: messages in, replies out, on a fake clock."""

import math

import numpy as np
import pymap3d
import pytest

from aerostat_ros.control.controller import IdleSetpoint, PositionSetpoint
from aerostat_ros.control.navigator import MissionState, NavMode, target_of
from aerostat_ros.mavlink import mavlink2 as mav
from aerostat_ros.mavlink.mission import ITEM_RETRIES, ITEM_TIMEOUT_S
from test_mavlink_vehicle import command, incoming, make_vehicle, send

HOME = (31.025, 121.433, 0.0)           # the demo model's altitude: sea level
MISSION, FENCE, RALLY = mav.MAV_MISSION_TYPE_MISSION, mav.MAV_MISSION_TYPE_FENCE, mav.MAV_MISSION_TYPE_RALLY


def latlon(n, e):
    lat, lon, _ = pymap3d.ned2geodetic(n, e, 0.0, *HOME)
    return int(round(lat * 1e7)), int(round(lon * 1e7))


def item(seq, command_id=mav.MAV_CMD_NAV_WAYPOINT, n=0.0, e=0.0, alt=0.0, p=(0.0, 0.0, 0.0, math.nan),
         frame=mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mission_type=MISSION):
    x, y = latlon(n, e)
    return mav.MAVLink_mission_item_int_message(1, 1, seq, frame, command_id, int(seq == 0), 1, *p, x, y, alt,
                                                mission_type)


def pose(v, t, n=0.0, e=0.0):
    v.telemetry.updated_monotonic = v.clock()
    v.intake.take_pose(t, [n, e, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0] * 3, [0.0] * 3, [0.0] * 3)


def upload(v, items, mission_type=MISSION):
    """The upload as a ground station runs it: COUNT, then each requested item; the final MISSION_ACK."""
    out = send(v, mav.MAVLink_mission_count_message(1, 1, len(items), mission_type))
    for _ in range(len(items) + 1):
        if not out or out[-1].get_type() != "MISSION_REQUEST_INT":
            break
        out = send(v, items[out[-1].seq])
    assert out[-1].get_type() == "MISSION_ACK" and out[-1].mission_type == mission_type
    return out[-1].type


def download(v, mission_type=MISSION):
    (count,) = send(v, mav.MAVLink_mission_request_list_message(1, 1, mission_type))
    got = []
    for seq in range(count.count):
        (m,) = send(v, mav.MAVLink_mission_request_int_message(1, 1, seq, mission_type))
        got.append((m.seq, m.command, m.x, m.y, m.param1, m.mission_type))
    return got


def square(side=40.0):
    pts = [(0.0, side), (side, side), (side, 0.0), (0.0, 0.0)]
    return [item(i, n=n, e=e, p=(2.0 if i == 1 else 0.0, 0.0, 0.0, math.nan)) for i, (n, e) in enumerate(pts)]


def test_missions_fences_and_rally_points_are_uploaded_downloaded_and_cleared_each_apart():
    v, _, _ = make_vehicle()
    assert upload(v, square()) == mav.MAV_MISSION_ACCEPTED
    poly = [item(i, mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, n, e, p=(4, 0, 0, 0), mission_type=FENCE)
            for i, (n, e) in enumerate([(-100, -100), (-100, 100), (100, 100), (100, -100)])]
    assert upload(v, poly, FENCE) == mav.MAV_MISSION_ACCEPTED
    assert upload(v, [item(0, mav.MAV_CMD_NAV_RALLY_POINT, 10, 10, mission_type=RALLY)], RALLY) == \
        mav.MAV_MISSION_ACCEPTED
    mission = download(v)
    assert [m[:4] for m in mission] == [(m.seq, m.command, m.x, m.y) for m in square()]
    assert mission[1][4] == 2.0
    assert len(download(v, FENCE)) == 4 and len(download(v, RALLY)) == 1
    assert len(v.nav.mission) == 4 and len(v.nav.fence.polygons[0]) == 4 and len(v.nav.rally) == 1
    (ack,) = send(v, mav.MAVLink_mission_clear_all_message(1, 1, FENCE))
    assert ack.type == mav.MAV_MISSION_ACCEPTED and download(v, FENCE) == [] and len(download(v)) == 4
    assert v.nav.fence.polygons == ()
    (ack,) = send(v, mav.MAVLink_mission_clear_all_message(1, 1, mav.MAV_MISSION_TYPE_ALL))
    assert download(v) == [] and download(v, RALLY) == [] and v.nav.mission == ()
    (current,) = [m for m in [v.build(mav.MAVLINK_MSG_ID_MISSION_CURRENT)]]
    assert (current.total, current.mission_state) == (0, mav.MISSION_STATE_NO_MISSION)
    assert v.build(mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION).capabilities & mav.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE


@pytest.mark.parametrize("bad, result", [
    (item(1, mav.MAV_CMD_NAV_TAKEOFF), mav.MAV_MISSION_UNSUPPORTED),
    (item(1, frame=mav.MAV_FRAME_LOCAL_NED), mav.MAV_MISSION_UNSUPPORTED_FRAME),
    (mav.MAVLink_mission_item_int_message(1, 1, 1, 6, 16, 0, 1, 0, 0, 0, math.nan, 950_000_000, 0, 0, 0),
     mav.MAV_MISSION_INVALID_PARAM5_X),                                         # latitude 95 deg
    (mav.MAVLink_mission_item_message(1, 1, 1, 3, 16, 0, 1, 0, 0, 0, math.nan, math.nan, 121.4, 0, 0),
     mav.MAV_MISSION_INVALID_PARAM5_X),                                         # a NaN waypoint (float item)
    (item(1, alt=math.inf), mav.MAV_MISSION_INVALID_PARAM7),
    (item(1, p=(-5.0, 0.0, 0.0, 0.0)), mav.MAV_MISSION_INVALID_PARAM1),         # negative hold
    (item(1, p=(0.0, math.inf, 0.0, 0.0)), mav.MAV_MISSION_INVALID_PARAM2),     # infinite acceptance radius
    (item(1, p=(0.0, 0.0, 0.0, 1e9)), mav.MAV_MISSION_INVALID_PARAM4),          # yaw
    (item(1, mav.MAV_CMD_DO_CHANGE_SPEED, p=(1.0, math.nan, -1, 0)), mav.MAV_MISSION_INVALID_PARAM2),
    (item(1, mav.MAV_CMD_DO_JUMP, p=(1.0, 3.0, 0, 0)), mav.MAV_MISSION_INVALID_PARAM1),   # a jump to itself
    (item(1, mav.MAV_CMD_DO_JUMP, p=(0.5, 3.0, 0, 0)), mav.MAV_MISSION_INVALID_PARAM1),
])
def test_a_bad_item_ends_the_upload_with_its_result_and_the_loaded_mission_is_untouched(bad, result):
    v, _, _ = make_vehicle()
    assert upload(v, square()) == mav.MAV_MISSION_ACCEPTED
    before = download(v)
    items = [square()[0], bad, square()[2]]
    assert upload(v, items) == result
    assert download(v) == before and len(v.nav.mission) == 4
    assert any("mission upload refused" in m.text for m in v.due() if m.get_type() == "STATUSTEXT")


def test_a_jump_loop_over_no_waypoint_is_refused_when_the_upload_completes():
    v, _, _ = make_vehicle()
    items = [item(0), item(1, mav.MAV_CMD_DO_CHANGE_SPEED, p=(1, 2.0, -1, 0)),
             item(2, mav.MAV_CMD_DO_JUMP, p=(1.0, -1.0, 0, 0))]
    assert upload(v, items) == mav.MAV_MISSION_INVALID_PARAM1 and v.nav.mission == ()


def test_out_of_order_and_duplicate_items_are_requested_again_and_a_silent_upload_times_out():
    v, clock, _ = make_vehicle()
    items = square()
    (req,) = send(v, mav.MAVLink_mission_count_message(1, 1, 4, MISSION))
    assert req.seq == 0
    (req,) = send(v, items[0])
    (again,) = send(v, items[2])                    # out of order
    assert req.seq == again.seq == 1
    (again,) = send(v, items[0])                    # a duplicate
    assert again.seq == 1
    other = mav.MAVLink_mission_count_message(1, 1, 2, MISSION)
    out = []
    v.handle(incoming(other, src_system=250), out.append, out.append)
    assert out[0].get_type() == "MISSION_ACK" and out[0].type == mav.MAV_MISSION_DENIED    # another GCS
    sent = []
    for _ in range(ITEM_RETRIES + 1):
        clock.t += ITEM_TIMEOUT_S + 0.01
        v.missions.upload and setattr(v.missions.upload, "reply", sent.append)
        v.due()
    assert [m.get_type() for m in sent] == ["MISSION_REQUEST_INT"] * ITEM_RETRIES + ["MISSION_ACK"]
    assert all(m.seq == 1 for m in sent[:-1]) and sent[-1].type == mav.MAV_MISSION_OPERATION_CANCELLED
    assert v.nav.mission == () and v.missions.counters["upload_timeouts"] == 1


def test_a_fence_polygon_needs_its_vertices_together():
    v, _, _ = make_vehicle()
    three = [item(i, mav.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, i, i * i, p=(4, 0, 0, 0), mission_type=FENCE)
             for i in range(3)]
    assert upload(v, three, FENCE) == mav.MAV_MISSION_INVALID_PARAM1
    exclusion = [item(0, mav.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, p=(10, 0, 0, 0), mission_type=FENCE)]
    assert upload(v, exclusion, FENCE) == mav.MAV_MISSION_UNSUPPORTED
    circle = [item(0, mav.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, p=(50, 0, 0, 0), mission_type=FENCE)]
    assert upload(v, circle, FENCE) == mav.MAV_MISSION_ACCEPTED and v.nav.fence.circles[0][1] == 50.0


def fly(v, clock, seconds, speed=2.0, dt=0.5):
    """Move the vehicle as the controller would (straight at the guidance's target), feeding poses."""
    t = v.telemetry.sim_time_s
    for _ in range(int(seconds / dt)):
        target = target_of(v.nav.guidance)
        p = v.telemetry.position_ned_m.copy()
        if target is not None:
            d = np.asarray(target) - p
            dist = np.linalg.norm(d)
            if dist > 1e-9:
                p = p + d / dist * min(dist, speed * dt)
        t += dt
        clock.t += dt
        pose(v, t, p[0], p[1])
        yield v.due()


def test_auto_flies_the_uploaded_mission_reporting_each_item_then_rtl_brings_it_home():
    v, clock, actions = make_vehicle()
    pose(v, 0.0)
    v.arming.answered(True)
    assert upload(v, square()) == mav.MAV_MISSION_ACCEPTED
    (ack,) = command(v, mav.MAV_CMD_MISSION_START, 0, 3)
    assert ack.result == mav.MAV_RESULT_ACCEPTED and v.mode == 5
    reached, states = [], set()
    for out in fly(v, clock, 200):
        reached += [m.seq for m in out if m.get_type() == "MISSION_ITEM_REACHED"]
        states |= {m.mission_state for m in out if m.get_type() == "MISSION_CURRENT"}
    assert reached == [0, 1, 2, 3] and mav.MISSION_STATE_COMPLETE in states
    (ack,) = command(v, mav.MAV_CMD_DO_SET_HOME, 0, math.nan, math.nan, math.nan, *(c * 1e-7 for c in latlon(-30, 20)),
                     HOME[2])
    # COMMAND_LONG carries degrees as float32: about 0.3 m at this latitude (COMMAND_INT is exact)
    assert ack.result == mav.MAV_RESULT_ACCEPTED and v.nav.home_ned_m == pytest.approx((-30.0, 20.0, 0.0), abs=0.5)
    (ack,) = command(v, mav.MAV_CMD_NAV_RETURN_TO_LAUNCH)
    assert ack.result == mav.MAV_RESULT_ACCEPTED and v.mode == 4
    texts = []
    for out in fly(v, clock, 60):
        texts += [m.text for m in out if m.get_type() == "STATUSTEXT"]
    assert np.linalg.norm(v.telemetry.position_ned_m - (-30.0, 20.0, 0.0)) < 5.0
    assert "RTL: home reached, loitering" in texts
    home = v.build(mav.MAVLINK_MSG_ID_HOME_POSITION)
    assert (home.latitude, home.longitude) == pytest.approx(latlon(-30, 20), abs=60)     # the float32 above


def test_item_0_is_home_in_ardupilots_convention_and_flown_in_px4s():
    """MAVProxy's file: item 0 the home line (here at 0, 0, as a ground station without a home writes it), then two
    waypoints.  With MIS_ITEM0_HOME it is taken as home: accepted, not flown, sent back as the vehicle's home; the
    others keep their numbers.  Without it (the failing case) the line at 0, 0 is refused as too far away."""
    def mission():
        home_line = mav.MAVLink_mission_item_int_message(1, 1, 0, mav.MAV_FRAME_GLOBAL, mav.MAV_CMD_NAV_WAYPOINT, 1,
                                                         1, 0, 0, 0, 0, 0, 0, 0.0, MISSION)
        return [home_line, item(1, n=30.0, e=0.0), item(2, n=30.0, e=30.0)]

    v, clock, _ = make_vehicle()
    pose(v, 0.0)
    assert upload(v, mission()) != mav.MAV_MISSION_ACCEPTED and v.missions.counters["uploads_refused"] == 1
    assert any("over 1000 km from home" in m.text for m in v.due() if m.get_type() == "STATUSTEXT")
    v.config.mission_item0_home = True
    assert upload(v, mission()) == mav.MAV_MISSION_ACCEPTED
    got = download(v)
    assert [g[0] for g in got] == [0, 1, 2] and got[0][2:4] == latlon(0.0, 0.0)      # home, not 0, 0
    assert got[1][2:4] == latlon(30.0, 0.0)
    v.arming.answered(True)
    (ack,) = command(v, mav.MAV_CMD_MISSION_START, 0, 2)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    reached, current = [], set()
    for out in fly(v, clock, 120):
        reached += [m.seq for m in out if m.get_type() == "MISSION_ITEM_REACHED"]
        current |= {m.seq for m in out if m.get_type() == "MISSION_CURRENT"}
    assert reached == [1, 2] and 0 not in current               # home is neither flown nor the current item
    assert np.linalg.norm(v.telemetry.position_ned_m - (30.0, 30.0, 0.0)) < 6.0


def test_mission_start_and_auto_need_what_they_need():
    v, _, _ = make_vehicle()
    pose(v, 0.0)
    (ack,) = command(v, mav.MAV_CMD_MISSION_START, 0, 0)
    assert ack.result == mav.MAV_RESULT_DENIED                      # disarmed
    v.arming.answered(True)
    (ack,) = command(v, mav.MAV_CMD_MISSION_START, 0, 0)
    assert ack.result == mav.MAV_RESULT_DENIED                      # no mission
    upload(v, square())
    (ack,) = command(v, mav.MAV_CMD_MISSION_START, 7, 0)
    assert ack.result == mav.MAV_RESULT_DENIED                      # no item 7
    (ack,) = command(v, mav.MAV_CMD_DO_SET_MISSION_CURRENT, 2)
    assert ack.result == mav.MAV_RESULT_ACCEPTED and v.nav.progress.current == 2
    (ack,) = command(v, mav.MAV_CMD_DO_SET_MODE, 1, 5)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    assert v.nav.guidance.waypoints_ned_m[0][0] == pytest.approx(40.0, abs=0.01)
    (ack,) = command(v, mav.MAV_CMD_DO_PAUSE_CONTINUE, 0)
    assert ack.result == mav.MAV_RESULT_ACCEPTED and v.mode == 6 and v.nav.progress.state == MissionState.PAUSED


def test_reposition_as_qgroundcontrol_and_mavsdk_send_it_and_bad_ones_refused():
    v, clock, _ = make_vehicle()
    pose(v, 0.0)
    v.arming.answered(True)
    x, y = latlon(100.0, 0.0)

    def reposition(frame, flags, x, y, z, yaw=math.nan, speed=-1.0):
        return send(v, mav.MAVLink_command_int_message(1, 1, frame, mav.MAV_CMD_DO_REPOSITION, 0, 0, speed, flags,
                                                       0, yaw, x, y, z))[0].result

    assert reposition(mav.MAV_FRAME_GLOBAL, 0, x, y, HOME[2]) == mav.MAV_RESULT_DENIED     # MANUAL, no mode flag
    assert reposition(mav.MAV_FRAME_GLOBAL, 1, x, y, HOME[2], yaw=0.5) == mav.MAV_RESULT_ACCEPTED
    assert v.mode == 3 and v.nav.guidance.waypoints_ned_m[0] == pytest.approx((100.0, 0.0, 0.0), abs=0.01)
    target = v.build(mav.MAVLINK_MSG_ID_POSITION_TARGET_GLOBAL_INT)
    assert (target.lat_int, target.lon_int) == pytest.approx((x, y), abs=2) and target.yaw == 0.5
    for _ in fly(v, clock, 80):
        pass
    assert np.linalg.norm(v.telemetry.position_ned_m - (100.0, 0.0, 0.0)) < 1.0
    assert isinstance(v.nav.guidance, PositionSetpoint) and v.nav.guidance.heading_rad == 0.5
    before = v.nav.guidance
    for frame, x_, y_, z in ((mav.MAV_FRAME_LOCAL_NED, x, y, 0.0), (mav.MAV_FRAME_GLOBAL, 950_000_000, y, 0.0),
                             (mav.MAV_FRAME_GLOBAL_INT, x, y, math.nan), (mav.MAV_FRAME_GLOBAL_INT, x, y, 1e9)):
        assert reposition(frame, 1, x_, y_, z) == mav.MAV_RESULT_DENIED
    assert v.nav.guidance is before and v.counters.targets_rejected == 5
    texts = [m.text for m in v.due() if m.get_type() == "STATUSTEXT"]
    assert len([t for t in texts if t.startswith("Go-to refused")]) == 1      # one text per 5 s, all counted


def test_position_and_velocity_targets_follow_the_type_mask_and_the_mode():
    v, clock, _ = make_vehicle()
    pose(v, 0.0)
    v.arming.answered(True)
    vel_only = 0x05C7              # velocity + yaw rate (MAVSDK offboard velocity)
    pos_only = 0x0DF8

    def local(frame, mask, xyz=(0, 0, 0), vel=(0, 0, 0), yaw_rate=0.0):
        send(v, mav.MAVLink_set_position_target_local_ned_message(0, 1, 1, frame, mask, *xyz, *vel, 0, 0, 0, 0,
                                                                  yaw_rate))

    local(mav.MAV_FRAME_LOCAL_NED, vel_only, vel=(1.0, 0.0, 0.0))
    assert v.counters.targets_rejected == 1                          # MANUAL: not flown
    command(v, mav.MAV_CMD_DO_SET_MODE, 1, 2)
    local(mav.MAV_FRAME_BODY_NED, vel_only, vel=(1.0, 0.0, 0.0), yaw_rate=0.05)
    assert v.nav.guidance.velocity_ned_mps == pytest.approx((1.0, 0.0, 0.0))
    assert v.nav.guidance.yaw_rate_radps == pytest.approx(0.05)
    for bad in ((mav.MAV_FRAME_LOCAL_NED, 0x0DC0), (mav.MAV_FRAME_LOCAL_NED, 0x0C07), (mav.MAV_FRAME_LOCAL_NED, 0x0DC1),
                (mav.MAV_FRAME_GLOBAL_INT, vel_only)):
        local(*bad, vel=(1.0, 0.0, 0.0))
    local(mav.MAV_FRAME_LOCAL_NED, vel_only, vel=(math.nan, 0.0, 0.0))
    local(mav.MAV_FRAME_LOCAL_NED, vel_only, vel=(1e6, 0.0, 0.0))
    assert v.counters.targets_rejected == 7 and v.nav.guidance.velocity_ned_mps == pytest.approx((1.0, 0.0, 0.0))
    command(v, mav.MAV_CMD_DO_SET_MODE, 1, 3)
    local(mav.MAV_FRAME_LOCAL_OFFSET_NED, 0xFFF8, xyz=(0.0, 0.0, -5.0))    # QGC's altitude change
    assert target_of(v.nav.guidance) == pytest.approx((0.0, 0.0, -5.0))
    lat, lon = latlon(20.0, 30.0)
    send(v, mav.MAVLink_set_position_target_global_int_message(0, 1, 1, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                                               pos_only, lat, lon, 3.0, 0, 0, 0, 0, 0, 0, 0, 0))
    assert target_of(v.nav.guidance) == pytest.approx((20.0, 30.0, -3.0), abs=0.01)


def test_the_gcs_failsafe_shows_in_heartbeat_and_status_text_and_the_fence_in_sys_status():
    v, clock, _ = make_vehicle()
    v.config.nav.fs_gcs_enable, v.config.nav.fs_gcs_timeout_s = 1, 5.0
    v.config.nav.fence_enable, v.config.nav.fence_radius_m = True, 50.0
    pose(v, 0.0)
    v.arming.answered(True)
    send(v, mav.MAVLink_heartbeat_message(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))
    command(v, mav.MAV_CMD_DO_SET_MODE, 1, 3)
    clock.t += 5.5
    pose(v, 5.5)
    texts = [m.text for m in v.due() if m.get_type() == "STATUSTEXT"]
    assert any(t.startswith("GCS failsafe: no heartbeat for") and t.endswith("RTL") for t in texts)
    hb = v.build(mav.MAVLINK_MSG_ID_HEARTBEAT)
    assert hb.system_status == mav.MAV_STATE_CRITICAL and hb.custom_mode == 4
    st = v.build(mav.MAVLINK_MSG_ID_SYS_STATUS)
    assert st.onboard_control_sensors_enabled & mav.MAV_SYS_STATUS_GEOFENCE
    assert st.onboard_control_sensors_health & mav.MAV_SYS_STATUS_GEOFENCE
    send(v, mav.MAVLink_heartbeat_message(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))
    assert v.build(mav.MAVLINK_MSG_ID_HEARTBEAT).system_status == mav.MAV_STATE_ACTIVE
    pose(v, 6.0, 60.0, 0.0)                          # 60 m from home: beyond FENCE_RADIUS
    st = v.build(mav.MAVLINK_MSG_ID_SYS_STATUS)
    assert not st.onboard_control_sensors_health & mav.MAV_SYS_STATUS_GEOFENCE
    fence = v.build(mav.MAVLINK_MSG_ID_FENCE_STATUS)
    assert (fence.breach_status, fence.breach_count) == (1, 1)
    assert v.build(mav.MAVLINK_MSG_ID_HEARTBEAT).system_status == mav.MAV_STATE_CRITICAL


def test_land_zeroes_thrust_and_disarms():
    v, _, actions = make_vehicle()
    pose(v, 0.0)
    v.arming.answered(True)
    (ack,) = command(v, mav.MAV_CMD_NAV_LAND)
    assert ack.result == mav.MAV_RESULT_ACCEPTED and v.mode == 0 and v.nav.guidance == IdleSetpoint(stop=True)
    texts = [m.text for m in v.due() if m.get_type() == "STATUSTEXT"]
    assert actions.armed == [False] and not v.telemetry.armed and "LAND: thrust off, disarmed" in texts
    assert v.nav.mode == NavMode.LAND
