"""Flight modes, guided flight, missions, the fence and the failsafes end to end: the sim (controller lock-step, as
fast as the loop runs), the allocator, the controller and the bridge, flown from real clients: pymavlink as
QGroundControl does it, MAVSDK's mission and action plugins, and MAVProxy headless."""

import asyncio
import contextlib
import math
import time

import pymap3d
import pytest

from aerostat_ros.mavlink import mavlink2 as mav
from mavlink_helpers import GroundStation, MavProxy, free_udp_ports
from ros_helpers import NodeProcess, ros_args

HOME = (31.025, 121.433, 0.0)           # the demo model's altitude: sea level
BLIMP = {0: "LAND", 1: "MANUAL", 2: "VELOCITY", 3: "LOITER", 4: "RTL", 5: "AUTO", 6: "HOLD"}
pytestmark = [pytest.mark.integration, pytest.mark.usefixtures("ros")]


@pytest.fixture(scope="module")
def flying(ros, tmp_path_factory, request):
    logs = tmp_path_factory.mktemp("flight")
    raw, sdk, proxy = free_udp_ports(3)
    sim_time = ros_args(use_sim_time=True, state_source="truth")
    procs = [
        NodeProcess("aerostat_ros.nodes.sim_node", ros_args(start_armed=False, controller_lockstep=True,
                                                            real_time_factor=0.0, controller_timeout_s=0.05),
                    logs / "sim.log"),
        NodeProcess("aerostat_ros.nodes.allocator_node", ros_args(use_sim_time=True), logs / "allocator.log"),
        NodeProcess("aerostat_ros.nodes.controller_node", sim_time, logs / "controller.log"),
        NodeProcess("aerostat_ros.nodes.mavlink_bridge_node",
                    sim_time + ros_args(endpoints=[f"udpout:127.0.0.1:{p}" for p in (raw, sdk, proxy)]),
                    logs / "bridge.log"),
    ]
    for p in procs:
        request.addfinalizer(p.stop)
    gcs = GroundStation(raw)
    assert gcs.wait_heartbeat(30) is not None, procs[3].output()
    assert gcs.wait("LOCAL_POSITION_NED", 30) is not None, procs[0].output()
    yield {"gcs": gcs, "ports": {"mavsdk": sdk, "mavproxy": proxy}, "procs": procs}
    gcs.close()
    for p in reversed(procs):
        p.stop()


def latlon_e7(n, e):
    lat, lon, _ = pymap3d.ned2geodetic(n, e, 0.0, *HOME)
    return int(round(lat * 1e7)), int(round(lon * 1e7))


def fresh_start(gcs):
    """A reboot (the sim back to its start, disarmed, MANUAL), then armed."""
    ack = gcs.command(mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1, timeout=5.0)
    assert ack is not None and ack.result == mav.MAV_RESULT_ACCEPTED
    assert gcs.wait("HEARTBEAT", 5, lambda m: m.get_srcComponent() == 1 and m.custom_mode == 1) is not None
    for _ in range(5):
        ack = gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        if ack is not None and ack.result == mav.MAV_RESULT_ACCEPTED:
            break
        time.sleep(0.5)
    assert ack.result == mav.MAV_RESULT_ACCEPTED


def position(gcs):
    m = gcs.wait("LOCAL_POSITION_NED", 5)
    assert m is not None
    return m


def set_param(gcs, name, value):
    gcs.mav.param_set_send(1, 1, name.encode(), float(value), mav.MAV_PARAM_TYPE_REAL32)
    got = gcs.wait("PARAM_VALUE", 5, lambda m: m.param_id == name)
    assert got is not None and got.param_value == value, (name, got)


@contextlib.contextmanager
def params_set(gcs, **values):
    """Bridge parameters set for the block, back to what they were after it."""
    before = {}
    try:
        for name, value in values.items():
            gcs.mav.param_request_read_send(1, 1, name.encode(), -1)
            got = gcs.wait("PARAM_VALUE", 5, lambda m: m.param_id == name)
            assert got is not None, name
            before[name] = got.param_value
            set_param(gcs, name, value)
        yield
    finally:
        for name in reversed(list(before)):
            set_param(gcs, name, before[name])


def mode_of(gcs, timeout=5.0, predicate=lambda mode: True):
    hb = gcs.wait("HEARTBEAT", timeout, lambda m: m.get_srcComponent() == 1 and predicate(BLIMP.get(m.custom_mode)))
    return None if hb is None else BLIMP.get(hb.custom_mode)


def wait_near(gcs, n, e, radius, sim_seconds, wall_seconds=240.0):
    """The LOCAL_POSITION_NED samples until within radius (horizontal) of (n, e), sim_seconds passed, or (a sim that
    stands still must fail the test, not hang it) wall_seconds."""
    start = position(gcs).time_boot_ms
    track, wall_end = [], time.monotonic() + wall_seconds
    while True:
        m = position(gcs)
        track.append(m)
        if (math.hypot(m.x - n, m.y - e) < radius or m.time_boot_ms - start > sim_seconds * 1000
                or time.monotonic() > wall_end):
            return track


def test_reposition_as_qgroundcontrol_sends_it_flies_100_m_and_arrives(flying):
    gcs = flying["gcs"]
    fresh_start(gcs)
    x, y = latlon_e7(80.0, 60.0)                     # 100 m away
    gcs.mav.command_int_send(1, 1, mav.MAV_FRAME_GLOBAL, mav.MAV_CMD_DO_REPOSITION, 0, 0, -1,
                             mav.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, 0, math.nan, x, y, HOME[2])
    ack = gcs.wait("COMMAND_ACK", 3, lambda m: m.command == mav.MAV_CMD_DO_REPOSITION)
    assert ack is not None and ack.result == mav.MAV_RESULT_ACCEPTED
    assert mode_of(gcs) == "LOITER"
    target = gcs.wait("POSITION_TARGET_GLOBAL_INT", 5)
    assert target is not None and (target.lat_int, target.lon_int) == pytest.approx((x, y), abs=2)
    track = wait_near(gcs, 80.0, 60.0, 5.0, 200)
    last = track[-1]
    assert math.hypot(last.x - 80.0, last.y - 60.0) < 5.0, [(m.x, m.y) for m in track[-5:]]
    assert (last.time_boot_ms - track[0].time_boot_ms) / 1000 < 150     # flown at about the cruise speed
    # and it stays there (LOITER), with the altitude held
    later = wait_near(gcs, 1e6, 1e6, 0.0, 20)[-1]
    assert math.hypot(later.x - 80.0, later.y - 60.0) < 3.0 and abs(later.z) < 2.0


def test_a_fence_breach_triggers_rtl_with_a_status_text(flying):
    gcs = flying["gcs"]
    fresh_start(gcs)
    with params_set(gcs, FENCE_RADIUS=25.0, FENCE_ENABLE=1.0):
        x, y = latlon_e7(0.0, 60.0)
        gcs.mav.command_int_send(1, 1, mav.MAV_FRAME_GLOBAL_INT, mav.MAV_CMD_DO_REPOSITION, 0, 0, -1, 1, 0,
                                 math.nan, x, y, HOME[2])
        assert mode_of(gcs, 5, lambda m: m == "LOITER") == "LOITER"
        texts, end = [], time.monotonic() + 90
        while time.monotonic() < end and not any(t.startswith("Fence breach") for t in texts):
            m = gcs.wait("STATUSTEXT", 1.0)
            if m is not None:
                texts.append(m.text)
        assert any(t.startswith("Fence breach: 2") and t.endswith("RTL") for t in texts), texts
        assert mode_of(gcs, 5, lambda m: m == "RTL") == "RTL"
        fence = gcs.wait("FENCE_STATUS", 5)
        assert fence is not None and fence.breach_count == 1
        track = wait_near(gcs, 0.0, 0.0, 5.0, 120)
        assert math.hypot(track[-1].x, track[-1].y) < 5.0            # home again
        assert gcs.wait("FENCE_STATUS", 5, lambda m: m.breach_status == 0) is not None


def test_losing_the_ground_station_triggers_the_gcs_failsafe(flying):
    gcs = flying["gcs"]
    fresh_start(gcs)
    with params_set(gcs, FS_GCS_TIMEOUT=2.0, FS_GCS_ENABLE=1.0):
        gcs.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 3)
        for _ in range(3):                                # heard, then silent
            gcs.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            time.sleep(0.5)
        assert mode_of(gcs) == "LOITER"
        text = gcs.wait("STATUSTEXT", 10, lambda m: m.text.startswith("GCS failsafe"))
        assert text is not None and text.text.endswith("RTL") and text.severity == mav.MAV_SEVERITY_CRITICAL
        hb = gcs.wait("HEARTBEAT", 3, lambda m: m.get_srcComponent() == 1)
        assert BLIMP[hb.custom_mode] == "RTL" and hb.system_status == mav.MAV_STATE_CRITICAL
        gcs.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        assert gcs.wait("STATUSTEXT", 5, lambda m: "failsafe cleared" in m.text) is not None


def test_a_bad_mission_over_the_wire_is_refused_and_the_loaded_one_kept(flying):
    gcs = flying["gcs"]

    def upload(items):
        gcs.drain()
        gcs.mav.mission_count_send(1, 1, len(items), mav.MAV_MISSION_TYPE_MISSION)
        while True:
            m = gcs.wait("MISSION_REQUEST_INT", 3) if items else None
            if m is None:
                break
            gcs.mav.send(items[m.seq])
            if m.seq == len(items) - 1:
                break
        return gcs.wait("MISSION_ACK", 3)

    def wp(seq, n, e, x=None):
        lat, lon = latlon_e7(n, e)
        return mav.MAVLink_mission_item_int_message(1, 1, seq, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                                    mav.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, math.nan,
                                                    lat if x is None else x, lon, 0.0)
    ack = upload([wp(0, 10, 0), wp(1, 10, 10)])
    assert ack is not None and ack.type == mav.MAV_MISSION_ACCEPTED
    ack = upload([wp(0, 10, 0), wp(1, 0, 0, x=2 ** 31 - 1)])             # latitude 214 deg
    assert ack is not None and ack.type == mav.MAV_MISSION_INVALID_PARAM5_X
    gcs.mav.mission_request_list_send(1, 1, mav.MAV_MISSION_TYPE_MISSION)
    count = gcs.wait("MISSION_COUNT", 3)
    assert count is not None and count.count == 2
    gcs.mav.mission_clear_all_send(1, 1, mav.MAV_MISSION_TYPE_MISSION)
    assert gcs.wait("MISSION_ACK", 3).type == mav.MAV_MISSION_ACCEPTED


def test_mavsdk_flies_a_mission_to_the_end_then_returns_home_and_holds(flying):
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.mavlink_direct import MavlinkDirectAsync
    from mavsdk.asyncio.plugins.mission import MissionAsync, MissionItem, MissionPlan
    from mavsdk.plugins.telemetry import FlightMode
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    gcs = flying["gcs"]
    fresh_start(gcs)
    side = 20.0
    corners = [(0.0, side), (side, side), (side, 0.0), (side / 2, 0.0)]      # it ends 10 m from home

    async def first(gen):
        async for x in gen:
            return x

    async def scenario():
        config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
        async with Mavsdk(config) as sdk:
            await sdk.add_any_connection(f"udpin://127.0.0.1:{flying['ports']['mavsdk']}")
            system = await sdk.first_autopilot(timeout_s=20.0)
            mission, action, tel = MissionAsync(system), ActionAsync(system), TelemetryAsync(system)
            direct = MavlinkDirectAsync(system)
            items = []
            for n, e in corners:
                lat, lon, _ = pymap3d.ned2geodetic(n, e, 0.0, *HOME)
                items.append(MissionItem(latitude_deg=lat, longitude_deg=lon, relative_altitude_m=0.0,
                                         speed_m_s=1.5, is_fly_through=False, acceptance_radius_m=3.0))
            await mission.set_return_to_launch_after_mission(False)
            await mission.upload_mission(MissionPlan(items))
            downloaded = await mission.download_mission()
            assert len(downloaded.mission_items) == 4
            assert downloaded.mission_items[1].latitude_deg == pytest.approx(items[1].latitude_deg, abs=1e-7)
            await mission.start_mission()
            progress, end = [], time.monotonic() + 150
            while not await mission.is_mission_finished():
                assert time.monotonic() < end, f"mission not finished: {progress[-3:]}"
                p = await mission.mission_progress()
                progress.append((p.current, p.total))
                await asyncio.sleep(0.5)
            assert {c for c, _ in progress} >= {1, 2, 3} and all(t == 4 for _, t in progress), progress
            # the flight mode: MAVSDK names PX4 and ArduPilot numbers only, so for a generic autopilot it reads
            # UNKNOWN; the name comes with the standard modes protocol (CURRENT_MODE + AVAILABLE_MODES)
            assert await asyncio.wait_for(first(tel.subscribe_flight_mode()), 5) == FlightMode.UNKNOWN
            current = await asyncio.wait_for(first(direct.subscribe_message("CURRENT_MODE")), 5)
            assert '"custom_mode":5' in current.fields_json.replace(" ", "")
            await action.return_to_launch()
            assert mode_of(gcs, 5, lambda m: m == "RTL") == "RTL"
            end = time.monotonic() + 60
            while math.hypot(*(lambda m: (m.x, m.y))(position(gcs))) > 3.0:
                assert time.monotonic() < end, "RTL did not bring it home"
                await asyncio.sleep(0.2)
            await action.hold()
            assert mode_of(gcs, 5, lambda m: m == "HOLD") == "HOLD"

    asyncio.run(asyncio.wait_for(scenario(), 240))          # the upload's time: bench_mission


def test_mavproxy_loads_a_waypoint_file_lists_it_and_switches_auto_loiter_rtl(flying, tmp_path):
    gcs = flying["gcs"]
    fresh_start(gcs)
    lines = ["QGC WPL 110"]
    for seq, (n, e) in enumerate([(0.0, 0.0), (15.0, 0.0), (15.0, 15.0)]):
        lat, lon, _ = pymap3d.ned2geodetic(n, e, 0.0, *HOME)
        lines.append(f"{seq}\t{int(seq == 0)}\t3\t16\t0\t0\t0\t0\t{lat:.8f}\t{lon:.8f}\t0.0\t1")
    wp_file = tmp_path / "square.txt"
    wp_file.write_text("\n".join(lines) + "\n")
    proxy = MavProxy(flying["ports"]["mavproxy"], tmp_path)
    wait_log, send = proxy.wait_log, proxy.send
    try:
        assert wait_log("Detected vehicle 1:1"), proxy.text()
        send(f"wp load {wp_file}")
        assert wait_log("Sent all 3 waypoints") or wait_log("Loaded 3 waypoints"), proxy.text()
        send("wp list")
        assert wait_log("Requesting 3 waypoints"), proxy.text()
        assert wait_log("Saved 3 waypoints") or wait_log("2 3 0 16"), proxy.text()
        gcs.drain()                                       # a ground station that comes later gets the same
        gcs.mav.mission_request_list_send(1, 1, mav.MAV_MISSION_TYPE_MISSION)
        count = gcs.wait("MISSION_COUNT", 3)
        assert count is not None and count.count == 3
        send("mode AUTO")
        assert mode_of(gcs, 10, lambda m: m == "AUTO") == "AUTO", proxy.text()
        send("mode LOITER")
        assert mode_of(gcs, 10, lambda m: m == "LOITER") == "LOITER", proxy.text()
        send("rtl")
        assert mode_of(gcs, 10, lambda m: m == "RTL") == "RTL", proxy.text()
    finally:
        proxy.stop()


def test_mavproxy_loads_a_file_whose_item_0_is_home_in_ardupilots_convention(flying, tmp_path):
    """MIS_ITEM0_HOME 1: item 0 of MAVProxy's file (a home line at 0, 0) is home, not flown and not refused; the
    vehicle sends its own home back as item 0, and AUTO starts at item 1."""
    gcs = flying["gcs"]
    fresh_start(gcs)
    lines = ["QGC WPL 110", "0\t1\t0\t16\t0\t0\t0\t0\t0.00000000\t0.00000000\t0.0\t1"]
    for seq, (n, e) in enumerate([(20.0, 0.0), (20.0, 20.0)], start=1):
        lat, lon, _ = pymap3d.ned2geodetic(n, e, 0.0, *HOME)
        lines.append(f"{seq}\t0\t3\t16\t0\t0\t0\t0\t{lat:.8f}\t{lon:.8f}\t0.0\t1")
    wp_file = tmp_path / "ardupilot.txt"
    wp_file.write_text("\n".join(lines) + "\n")
    with params_set(gcs, MIS_ITEM0_HOME=1.0):
        proxy = MavProxy(flying["ports"]["mavproxy"], tmp_path)
        try:
            assert proxy.wait_log("Detected vehicle 1:1"), proxy.text()
            proxy.send(f"wp load {wp_file}")
            assert proxy.wait_log("Sent all 3 waypoints") or proxy.wait_log("Loaded 3 waypoints"), proxy.text()
            assert "upload refused" not in proxy.text()
            gcs.drain()
            gcs.mav.mission_request_int_send(1, 1, 0, mav.MAV_MISSION_TYPE_MISSION)
            home = gcs.wait("MISSION_ITEM_INT", 5)
            assert home is not None and (home.x, home.y) == latlon_e7(0.0, 0.0)      # the vehicle's home, not 0, 0
            proxy.send("mode AUTO")
            assert mode_of(gcs, 10, lambda m: m == "AUTO") == "AUTO", proxy.text()
            current = gcs.wait("MISSION_CURRENT", 5, lambda m: m.seq == 1)
            assert current is not None and current.total == 3
        finally:
            proxy.stop()
