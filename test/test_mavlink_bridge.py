"""aerostat_mavlink_bridge with real clients started here: a raw pymavlink ground station, MAVSDK and MAVProxy,
against the live sim (and allocator), all on loopback ports of their own."""

import asyncio
import json
import math
import os
import random
import signal
import socket
import struct
import time

import numpy as np
import pymap3d
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import BatteryState

from aerostat_ros import contract, frames
from aerostat_ros.mavlink import component_info  # noqa: F401 - COMPONENT_METADATA for this process's parser
from aerostat_ros.mavlink import mavlink2 as mav
from aerostat_ros.nodes.topics import seconds_of
from mavlink_helpers import GroundStation, MavProxy, free_udp_ports
from aerostat_ros.parameters.bridge import mavlink_table
from ros_helpers import NodeProcess, Probe, diagnostic_status, diagnostic_values, ros_args, wait_diagnostic, wait_status

pytestmark = pytest.mark.integration

BRIDGE = "aerostat_ros.nodes.mavlink_bridge_node"
SIM = contract.load("aerostat_sim")
WRENCH = contract.load("aerostat_allocator").topic("wrench_request").resolved
HOME = (31.025, 121.433, 0.0)           # the demo model's altitude: sea level


def assert_streams_at_rates(gcs, expected_hz, seconds):
    """Each stream arrives, and never faster than its rate: over `seconds` at most max(1.5, 25 %) above
    rate x seconds (a stall must not make it burst).  No lower bound: on a loaded machine the wall clock a stream
    is paced by runs on while the bridge waits, and the rates themselves are the vehicle clock's
    (test_mavlink_vehicle) and bench_bridge's.  The messages received, by type."""
    gcs.drain()
    got = gcs.collect(seconds)
    for kind, rate in expected_hz.items():
        arrivals = [m.received_s for m in got.get(kind, [])]
        expected_n = rate * seconds
        assert 1 <= len(arrivals) <= expected_n + max(1.5, 0.25 * expected_n), (kind, len(arrivals))
    return got


@pytest.fixture(scope="module")
def stack(ros, tmp_path_factory, request):
    """sim (disarmed at start), allocator and a bridge sending to three ground-station ports."""
    logs = tmp_path_factory.mktemp("bridge")
    raw, sdk, proxy = free_udp_ports(3)
    procs = [
        NodeProcess("aerostat_ros.nodes.sim_node", ros_args(start_armed=False), logs / "sim.log"),
        NodeProcess("aerostat_ros.nodes.allocator_node", [], logs / "allocator.log"),
        NodeProcess(BRIDGE, ros_args(endpoints=[f"udpout:127.0.0.1:{p}" for p in (raw, sdk, proxy)],
                                     state_source="truth"),
                    logs / "bridge.log"),
    ]
    for p in procs:
        request.addfinalizer(p.stop)          # stopped by PID even when the set-up below fails
    probe = Probe("bridge_test_probe")
    probe.listen(Odometry, SIM.topic("odom").resolved)
    probe.listen(DiagnosticArray, "/diagnostics")
    probe.listen(WrenchStamped, WRENCH)
    probe.listen(BatteryState, SIM.topic("power_battery").resolved)
    gcs = GroundStation(raw)
    assert gcs.wait_heartbeat(30) is not None, procs[2].output()

    def streaming():
        _, st = diagnostic_status(probe, "aerostat_mavlink_bridge")
        return st is not None and st.level == DiagnosticStatus.OK

    assert probe.wait_for(streaming, 30), procs[2].output()
    yield {"procs": procs, "probe": probe, "gcs": gcs, "ports": {"raw": raw, "mavsdk": sdk, "mavproxy": proxy},
           "logs": logs}
    gcs.close()
    probe.destroy()
    for p in reversed(procs):
        p.stop()


def set_sim_parameter(stack, name, value):
    from rcl_interfaces.msg import Parameter
    from rcl_interfaces.srv import SetParameters

    from ros_helpers import parameter_value
    req = SetParameters.Request(parameters=[Parameter(name=name, value=parameter_value(value))])
    result = stack["probe"].call(SetParameters, "/aerostat/aerostat_sim/set_parameters", req).results[0]
    assert result.successful, result.reason


def test_a_gnss_outage_reaches_the_ground_station_and_the_fix_comes_back(stack):
    gcs = stack["gcs"]
    set_sim_parameter(stack, "gnss_fault", "dropout")
    try:
        lost = gcs.wait("GPS_RAW_INT", 10, lambda m: m.fix_type == mav.GPS_FIX_TYPE_NO_FIX)
        assert lost.satellites_visible == 0
        status = gcs.wait("SYS_STATUS", 10, lambda m: not m.onboard_control_sensors_health
                          & mav.MAV_SYS_STATUS_SENSOR_GPS)
        assert status.onboard_control_sensors_present & mav.MAV_SYS_STATUS_SENSOR_GPS
        assert status.onboard_control_sensors_health & mav.MAV_SYS_STATUS_SENSOR_3D_GYRO      # the others stay
    finally:
        set_sim_parameter(stack, "gnss_fault", "")
    assert gcs.wait("GPS_RAW_INT", 10, lambda m: m.fix_type == 3).satellites_visible == 20


def test_a_sim_that_cannot_keep_its_pace_is_told_to_the_ground_station_and_diagnostics(stack):
    """A real-time factor no machine makes (5000: 1 M steps a wall second): the sim says it falls behind, the
    ground station hears it once; set back to a pace any machine keeps, it hears that too."""
    gcs, probe = stack["gcs"], stack["probe"]
    set_sim_parameter(stack, "real_time_factor", 5000.0)
    try:
        text = gcs.wait("STATUSTEXT", 20, lambda m: m.text.startswith("Sim falling behind"))
        assert text is not None and text.severity == mav.MAV_SEVERITY_WARNING
        wait_diagnostic(probe, "aerostat_sim", "falling_behind", lambda v: v == "true", 10)
        _, st = diagnostic_status(probe, "aerostat_sim")
        assert st.level >= DiagnosticStatus.WARN          # WARN (or a WARN of its own, such as a stale command)
        set_sim_parameter(stack, "real_time_factor", 0.5)
        assert gcs.wait("STATUSTEXT", 20, lambda m: m.text == "Sim keeping pace again") is not None
    finally:
        set_sim_parameter(stack, "real_time_factor", 1.0)


def arm_sim(stack, armed):
    from std_srvs.srv import SetBool
    res = stack["probe"].call(SetBool, SIM.service("arm").resolved, SetBool.Request(data=armed))
    assert res.success


# --- identity, streams, commands ----------------------------------------------------------------------------
def test_heartbeat_identity_and_stream_rates(stack):
    gcs = stack["gcs"]
    hb = gcs.wait_heartbeat()
    assert (hb.type, hb.autopilot, hb.mavlink_version) == (mav.MAV_TYPE_AIRSHIP, mav.MAV_AUTOPILOT_GENERIC, 3)
    assert hb.get_srcSystem() == 1 and hb.get_srcComponent() == 1
    assert hb.get_msgbuf()[0] == 0xFD                       # MAVLink 2 framing
    assert hb.custom_mode == 1 and hb.base_mode & mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    expected = {"HEARTBEAT": 1.0, "SYS_STATUS": 1.0, "ATTITUDE": 10.0, "ATTITUDE_QUATERNION": 10.0,
                "GLOBAL_POSITION_INT": 5.0, "LOCAL_POSITION_NED": 5.0, "GPS_RAW_INT": 2.0, "VFR_HUD": 4.0,
                "EXTENDED_SYS_STATE": 1.0, "SYSTEM_TIME": 1.0, "DEBUG_VECT": 5.0, "ACTUATOR_OUTPUT_STATUS": 5.0,
                "HIGHRES_IMU": 10.0, "SCALED_PRESSURE": 2.0}
    got = assert_streams_at_rates(gcs, expected, 6.0)
    ss = got["SYS_STATUS"][-1]
    assert ss.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK       # armable
    sensors = (mav.MAV_SYS_STATUS_SENSOR_3D_GYRO | mav.MAV_SYS_STATUS_SENSOR_3D_ACCEL | mav.MAV_SYS_STATUS_SENSOR_3D_MAG
               | mav.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE | mav.MAV_SYS_STATUS_SENSOR_GPS)
    assert ss.onboard_control_sensors_present & sensors == sensors
    assert ss.onboard_control_sensors_health & sensors == sensors
    assert got["EXTENDED_SYS_STATE"][-1].landed_state == mav.MAV_LANDED_STATE_IN_AIR
    gps = got["GPS_RAW_INT"][-1]
    assert (gps.fix_type, gps.satellites_visible, gps.eph, gps.epv) == (3, 20, 90, 140)       # the sim's receiver
    assert 1000 < gps.h_acc < 3000                                   # mm: its 1.6 m Gauss-Markov and 0.3 m white
    imu = got["HIGHRES_IMU"][-1]
    assert imu.zacc == pytest.approx(-9.81, abs=0.1) and imu.fields_updated & 0x1FF == 0x1FF    # FRD: -g when still
    assert got["SCALED_PRESSURE"][-1].press_abs == pytest.approx(1013.6, abs=1.0)              # hPa, sea-level air
    home = gcs.command(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_HOME_POSITION)
    assert home.result == mav.MAV_RESULT_ACCEPTED
    hp = gcs.wait("HOME_POSITION")
    assert (hp.latitude, hp.longitude, hp.altitude) == (310250000, 1214330000, 0)
    # the GNSS altitude agrees with the atmosphere the model flies in (sea level here), and the fused position too
    gps, gpos = gcs.wait("GPS_RAW_INT"), gcs.wait("GLOBAL_POSITION_INT")
    assert abs(gps.alt / 1000.0) < 15.0 and abs(gpos.alt / 1000.0) < 15.0, (gps.alt, gpos.alt)


def test_every_command_long_gets_an_ack_known_or_not(stack):
    gcs = stack["gcs"]
    known = [
        (mav.MAV_CMD_DO_SET_MODE, [mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 1], mav.MAV_RESULT_ACCEPTED),
        (mav.MAV_CMD_DO_SET_MODE, [mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 3], mav.MAV_RESULT_ACCEPTED),   # LOITER
        (mav.MAV_CMD_DO_SET_MODE, [mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 6], mav.MAV_RESULT_ACCEPTED),   # HOLD
        (mav.MAV_CMD_DO_SET_MODE, [mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4, 3], mav.MAV_RESULT_ACCEPTED),  # PX4 hold
        (mav.MAV_CMD_DO_SET_MODE, [mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 5], mav.MAV_RESULT_DENIED),     # no mission
        (mav.MAV_CMD_DO_SET_MODE, [mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 6, 1], mav.MAV_RESULT_DENIED),  # OFFBOARD/1
        (mav.MAV_CMD_NAV_RETURN_TO_LAUNCH, [], mav.MAV_RESULT_DENIED),                                # disarmed
        (mav.MAV_CMD_NAV_LAND, [], mav.MAV_RESULT_ACCEPTED),
        (mav.MAV_CMD_DO_SET_MODE, [mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 1], mav.MAV_RESULT_ACCEPTED),
        (mav.MAV_CMD_REQUEST_MESSAGE, [mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION], mav.MAV_RESULT_ACCEPTED),
        (mav.MAV_CMD_REQUEST_MESSAGE, [397], mav.MAV_RESULT_ACCEPTED),             # COMPONENT_METADATA
        (mav.MAV_CMD_REQUEST_MESSAGE, [395], mav.MAV_RESULT_UNSUPPORTED),          # COMPONENT_INFORMATION (old)
        (mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, [1], mav.MAV_RESULT_ACCEPTED),
        (mav.MAV_CMD_SET_MESSAGE_INTERVAL, [mav.MAVLINK_MSG_ID_VFR_HUD, 500_000], mav.MAV_RESULT_ACCEPTED),
        (mav.MAV_CMD_SET_MESSAGE_INTERVAL, [mav.MAVLINK_MSG_ID_VFR_HUD, 0], mav.MAV_RESULT_ACCEPTED),
        (mav.MAV_CMD_SET_MESSAGE_INTERVAL, [9999, 100_000], mav.MAV_RESULT_UNSUPPORTED),
        (mav.MAV_CMD_NAV_TAKEOFF, [], mav.MAV_RESULT_UNSUPPORTED),
        (mav.MAV_CMD_DO_REPOSITION, [], mav.MAV_RESULT_DENIED),              # to 0 N 0 E: over 1000 km away
    ]
    rng = random.Random(4)
    unknown = [(c, [rng.uniform(-1e3, 1e3)], mav.MAV_RESULT_UNSUPPORTED) for c in (0, 1, 7777, 40000, 65535)]
    gcs.drain()
    for command, params, result in known + unknown:
        ack = gcs.command(command, *params)
        assert ack is not None, f"no ACK for command {command}"
        assert ack.result == result, (command, ack.result)
        assert (ack.target_system, ack.target_component) == (255, 190)
    # the same over COMMAND_INT
    gcs.mav.command_int_send(1, 1, 0, mav.MAV_CMD_REQUEST_MESSAGE, 0, 0, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION,
                             0, 0, 0, 0, 0, 0)
    ack = gcs.wait("COMMAND_ACK", 3, lambda m: m.command == mav.MAV_CMD_REQUEST_MESSAGE)
    assert ack is not None and ack.result == mav.MAV_RESULT_ACCEPTED
    av = gcs.wait("AUTOPILOT_VERSION")
    assert av.capabilities & mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2 and av.uid != 0
    both = mav.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE | mav.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
    assert av.capabilities & both == both and av.capabilities & mav.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    # a denied mode says why
    gcs.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 5)
    text = gcs.wait("STATUSTEXT", 3, lambda m: "AUTO" in m.text)
    assert text is not None and text.text == "Mode AUTO: no mission loaded"


def test_legacy_set_mode_message_is_honoured_and_refusals_explained(stack):
    gcs = stack["gcs"]
    gcs.drain()
    gcs.mav.set_mode_send(1, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4)               # RTL: disarmed
    assert gcs.wait("STATUSTEXT", 3, lambda m: m.text == "Mode RTL: disarmed: arm first") is not None
    hb = gcs.wait("HEARTBEAT", 3)
    assert hb.custom_mode == 1                                                        # still MANUAL
    gcs.mav.set_mode_send(1, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 1)
    assert gcs.wait("HEARTBEAT", 3).custom_mode == 1


def test_commands_for_another_vehicle_are_ignored_and_counted(stack):
    gcs, probe = stack["gcs"], stack["probe"]
    assert gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1, target_system=7, timeout=1.0) is None
    assert probe.wait_for(
        lambda: int(diagnostic_values(probe, "aerostat_mavlink_bridge").get("wrong_target", 0)) >= 1, 5)


def test_parameters_list_read_and_set_with_validation(stack):
    gcs = stack["gcs"]
    gcs.drain()
    gcs.mav.param_request_list_send(1, 1)
    seen = {}
    end = time.monotonic() + 5
    while time.monotonic() < end:
        m = gcs.wait("PARAM_VALUE", 0.5)
        if m is not None:
            seen[m.param_index] = m
        if seen and len(seen) == next(iter(seen.values())).param_count:
            break
    count = next(iter(seen.values())).param_count
    assert len(seen) == count == len(mavlink_table())
    by_name = {m.param_id: m for m in seen.values()}
    assert by_name["SIM_RTF"].param_value == 1.0 and by_name["SIM_RTF"].param_type == mav.MAV_PARAM_TYPE_REAL32
    assert all(m.param_type == mav.MAV_PARAM_TYPE_REAL32 for m in seen.values())      # one encoding for all
    assert by_name["MAV_SYSID"].param_value == 1.0 and by_name["MAN_Z_CENTER"].param_value == 500.0
    assert by_name["SIM_LOCKSTEP"].param_value == 0.0 and by_name["SIM_LOCK_STEPS"].param_value == 1.0
    # read by index
    gcs.mav.param_request_read_send(1, 1, b"", by_name["HOME_ALT"].param_index)
    assert gcs.wait("PARAM_VALUE", 3, lambda m: m.param_id == "HOME_ALT").param_value == 0.0    # the model's
    # a good set on the bridge and on the sim, each answered with the new value
    gcs.mav.param_set_send(1, 1, b"MAN_MAX_FORCE", 42.0, mav.MAV_PARAM_TYPE_REAL32)
    assert gcs.wait("PARAM_VALUE", 3, lambda m: m.param_id == "MAN_MAX_FORCE").param_value == 42.0
    gcs.mav.param_set_send(1, 1, b"SIM_CMD_TIMEOUT", 0.75, mav.MAV_PARAM_TYPE_REAL32)
    assert gcs.wait("PARAM_VALUE", 3, lambda m: m.param_id == "SIM_CMD_TIMEOUT").param_value == 0.75
    # refused sets still answer, with the value kept and a reason
    for pid, value in ((b"SIM_RTF", -5.0), (b"SIM_PHYS_HZ", 400.0), (b"SIM_LOCK_STEPS", 2.5),
                       (b"MAV_SYSID", 9.0), (b"SR_ATTITUDE", 1e6), (b"MAN_Z_CENTER", 1e20),
                       (b"SIM_LOCK_STEPS", 3.4e38), (b"MAN_Z_CENTER", math.inf), (b"SIM_LOCKSTEP", 2.0),
                       (b"SIM_RTF", math.nan)):
        gcs.drain()
        gcs.mav.param_set_send(1, 1, pid, value, mav.MAV_PARAM_TYPE_REAL32)
        reply = gcs.wait("PARAM_VALUE", 3, lambda m, pid=pid: m.param_id == pid.decode())
        assert reply is not None and reply.param_value == by_name[pid.decode()].param_value, pid
    # the refusal names the valid range
    gcs.drain()
    gcs.mav.param_set_send(1, 1, b"SIM_RTF", -1.0, mav.MAV_PARAM_TYPE_REAL32)
    assert gcs.wait("STATUSTEXT", 3, lambda m: m.text == "SIM_RTF: 0..10000, got -1") is not None
    # an integer sent with an integer type, C-cast (MAVProxy) or bytewise (MAVSDK, QGroundControl): both read right
    gcs.mav.param_set_send(1, 1, b"MAN_Z_CENTER", 250.0, mav.MAV_PARAM_TYPE_INT32)
    assert gcs.wait("PARAM_VALUE", 3, lambda m: m.param_id == "MAN_Z_CENTER").param_value == 250.0
    bytewise = struct.unpack(">f", struct.pack(">i", 400))[0]
    gcs.mav.param_set_send(1, 1, b"MAN_Z_CENTER", bytewise, mav.MAV_PARAM_TYPE_INT32)
    assert gcs.wait("PARAM_VALUE", 3, lambda m: m.param_id == "MAN_Z_CENTER").param_value == 400.0
    gcs.mav.param_set_send(1, 1, b"MAN_Z_CENTER", 500.0, mav.MAV_PARAM_TYPE_REAL32)
    assert gcs.wait("PARAM_VALUE", 3, lambda m: m.param_id == "MAN_Z_CENTER").param_value == 500.0
    gcs.mav.param_set_send(1, 1, b"NO_SUCH_PARAM", 1.0, mav.MAV_PARAM_TYPE_REAL32)
    assert gcs.wait("STATUSTEXT", 3, lambda m: "NO_SUCH_PARAM" in m.text) is not None
    gcs.mav.param_set_send(1, 1, b"MAN_MAX_FORCE", 50.0, mav.MAV_PARAM_TYPE_REAL32)    # restore
    assert gcs.wait("PARAM_VALUE", 3, lambda m: m.param_id == "MAN_MAX_FORCE").param_value == 50.0


def test_no_mission_at_start_an_empty_upload_accepted_timesync_and_ping(stack):
    gcs = stack["gcs"]
    gcs.drain()
    for kind in (mav.MAV_MISSION_TYPE_MISSION, mav.MAV_MISSION_TYPE_FENCE, mav.MAV_MISSION_TYPE_RALLY):
        gcs.mav.mission_request_list_send(1, 1, kind)
        count = gcs.wait("MISSION_COUNT", 3, lambda m: m.mission_type == kind)
        assert count is not None and count.count == 0
    gcs.mav.mission_count_send(1, 1, 0, mav.MAV_MISSION_TYPE_MISSION)
    ack = gcs.wait("MISSION_ACK")
    assert ack is not None and ack.type == mav.MAV_MISSION_ACCEPTED
    gcs.mav.timesync_send(0, 123456789)
    ts = gcs.wait("TIMESYNC", 3, lambda m: m.ts1 == 123456789)
    assert ts is not None and ts.tc1 > 0
    gcs.mav.ping_send(5_000_000, 42, 0, 0)
    ping = gcs.wait("PING", 3, lambda m: m.seq == 42)
    assert ping is not None and (ping.target_system, ping.target_component) == (255, 190)


def test_manual_control_becomes_a_wrench_request_and_times_out(stack):
    gcs, probe = stack["gcs"], stack["probe"]
    ack = gcs.command(mav.MAV_CMD_DO_SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 1)
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    probe.messages[WRENCH].clear()
    for _ in range(10):                       # half stick forward, quarter right, full yaw right, 0.75 throttle
        gcs.mav.manual_control_send(1, 500, 250, 750, 1000, 0)
        probe.spin_for(0.05)
    assert probe.wait_for(lambda: len(probe.messages[WRENCH]) >= 5, 5)
    w = probe.last(WRENCH)
    assert w.header.frame_id == "base_link"
    assert (w.wrench.force.x, w.wrench.force.y, w.wrench.force.z) == pytest.approx((25.0, -12.5, 25.0))
    assert w.wrench.torque.z == pytest.approx(-300.0)      # yaw right is negative about FLU z
    probe.spin_for(1.0)                                    # no more input: one zero request
    last = probe.last(WRENCH)
    assert (last.wrench.force.x, last.wrench.force.y, last.wrench.torque.z) == (0.0, 0.0, 0.0)


def test_garbage_leaves_the_bridge_streaming(stack):
    gcs, probe = stack["gcs"], stack["probe"]
    target = gcs.vehicle_address
    # counters as of now (the bridge on the system clock), not as of the last status the probe happened to read
    before = wait_status(probe, "aerostat_mavlink_bridge", after_s=time.time(), timeout=5)
    rng = random.Random(7)
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    # pure noise, truncated and corrupted MAVLink 2 frames, and valid frames for another vehicle
    packer = mav.MAVLink(None, 255, 190)
    valid = mav.MAVLink_command_long_message(9, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0).pack(packer)
    n = 10_000
    try:
        for i in range(n):
            kind = i % 4
            if kind == 0:
                data = rng.randbytes(rng.randint(1, 300))
            elif kind == 1:
                data = b"\xfd" + rng.randbytes(rng.randint(0, 40))
            elif kind == 2:
                frame = bytearray(valid)
                frame[rng.randrange(1, len(frame))] ^= 0xFF
                data = bytes(frame)
            else:
                data = valid
            sender.sendto(data, target)
            if i % 100 == 99:
                time.sleep(0.01)       # paced; what the kernel still drops in a VM stall is counted below
        time.sleep(0.2)
        sender.sendto(valid, target)   # Linux reports its drop count with the next datagram read
    finally:
        sender.close()
    total = n + 1
    assert_streams_at_rates(gcs, {"ATTITUDE": 10.0, "HEARTBEAT": 1.0}, 5.0)      # still streaming at its rates
    assert all(p.alive() for p in stack["procs"])

    def delta(key):
        return int(diagnostic_values(probe, "aerostat_mavlink_bridge").get(key, 0)) - int(before.get(key, 0))

    # nothing lost silently: every datagram was read, or counted as dropped by the kernel
    assert probe.wait_for(lambda: delta("datagrams") + delta("datagrams_dropped_by_kernel") >= total, 5), \
        (delta("datagrams"), delta("datagrams_dropped_by_kernel"))
    dropped = delta("datagrams_dropped_by_kernel")
    assert delta("datagrams") + dropped == total
    assert dropped < n // 10
    assert delta("wrong_target") >= n // 4 + 1 - dropped      # every valid frame for vehicle 9 counted
    assert delta("malformed") >= n // 4 - dropped             # and at least one bad part per noise datagram
    log = stack["procs"][2].output()
    assert "malformed MAVLink data" in log                                               # logged, throttled
    assert "another system" not in log           # traffic for another vehicle is counted, not warned of (issue 39)
    assert log.count("malformed MAVLink data") < 20
    assert ("dropped by the kernel" in log) == (dropped > 0)
    assert gcs.command(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AUTOPILOT_VERSION).result == 0


# --- real clients -------------------------------------------------------------------------------------------
def test_mavsdk_connects_reads_health_attitude_position_arms_and_sets_a_parameter(stack):
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.param import ParamAsync
    from mavsdk.plugins.param import ParamError, ParamResult
    from mavsdk.plugins.telemetry import FixType, FlightMode
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    probe = stack["probe"]
    odom_topic = SIM.topic("odom").resolved

    async def first(gen):
        async for x in gen:
            return x

    async def spin_ros():
        while True:
            rclpy.spin_once(probe.node, timeout_sec=0)
            await asyncio.sleep(0.005)

    async def push_wrench():
        pub = probe.node.create_publisher(WrenchStamped, WRENCH, 10)
        while True:
            msg = WrenchStamped()
            msg.header.frame_id = "base_link"
            msg.wrench.force.x, msg.wrench.torque.z = 40.0, 300.0
            pub.publish(msg)
            await asyncio.sleep(0.1)

    async def scenario():
        config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
        async with Mavsdk(config) as sdk:
            await sdk.add_any_connection(f"udpin://127.0.0.1:{stack['ports']['mavsdk']}")
            system = await sdk.first_autopilot(timeout_s=20.0)
            assert system is not None and await system.get_system_id() == 1
            tel, action, param = TelemetryAsync(system), ActionAsync(system), ParamAsync(system)
            health = None
            end = time.monotonic() + 15
            async for health in tel.subscribe_health():
                if health.is_home_position_ok and health.is_armable or time.monotonic() > end:
                    break
            assert health.is_home_position_ok and health.is_global_position_ok and health.is_local_position_ok
            assert health.is_armable and await asyncio.wait_for(first(tel.subscribe_health_all_ok()), 5)
            gps = await asyncio.wait_for(first(tel.subscribe_gps_info()), 10)        # from the sim's receiver
            assert (gps.num_satellites, gps.fix_type) == (20, FixType.FIX_3D)
            home = await asyncio.wait_for(first(tel.subscribe_home()), 10)
            assert (home.latitude_deg, home.longitude_deg) == pytest.approx(HOME[:2], abs=1e-7)
            assert home.absolute_altitude_m == pytest.approx(HOME[2], abs=0.01)

            await action.arm()
            assert probe.wait_for(lambda: diagnostic_values(probe, "aerostat_sim").get("armed") == "true", 5)
            end = time.monotonic() + 5
            while not await asyncio.wait_for(first(tel.subscribe_armed()), 5):
                assert time.monotonic() < end
                await asyncio.sleep(0.1)

            pusher = asyncio.create_task(push_wrench())

            def odom_sim_time():
                return seconds_of(probe.messages[odom_topic][-1][1].header.stamp) if probe.messages[odom_topic] else 0

            start, end = odom_sim_time(), time.monotonic() + 60
            while odom_sim_time() < start + 6.0:     # 6 s of sim time: the hull turns and moves
                assert time.monotonic() < end, "the sim did not advance 6 s"
                await asyncio.sleep(0.1)
            pos = await asyncio.wait_for(first(tel.subscribe_position()), 5)
            received_at = time.monotonic()

            # attitude: the odometry with the same sim-time stamp, converted by the frames module.  When this
            # process stalls, the probe misses odometry (the topic keeps 10), so take a sample the probe has.
            for _ in range(10):
                q = await asyncio.wait_for(first(tel.subscribe_attitude_quaternion()), 5)
                await asyncio.sleep(0.1)
                history = {round(m.header.stamp.sec * 1000 + m.header.stamp.nanosec / 1e6): m
                           for _, m in probe.messages[odom_topic]}
                stamp_ms = min(history, key=lambda k: abs(k - q.timestamp_us / 1000))
                if abs(stamp_ms - q.timestamp_us / 1000) < 1.0:
                    break
            assert abs(stamp_ms - q.timestamp_us / 1000) < 1.0, "no odometry with the attitude's sim time"
            pusher.cancel()
            odom = history[stamp_ms]
            o = odom.pose.pose.orientation
            q_ned = frames.q_ned_frd_from_enu_flu(np.array([o.w, o.x, o.y, o.z]))
            got = np.array([q.w, q.x, q.y, q.z])
            assert min(np.abs(got - q_ned).max(), np.abs(got + q_ned).max()) < 1e-6
            yaw = frames.euler_zyx_from_quat(q_ned)[2]
            assert abs(yaw) > 0.01                  # it did turn
            # position: against the odometry received around the same wall time
            n, e, d = pymap3d.geodetic2ned(pos.latitude_deg, pos.longitude_deg, pos.absolute_altitude_m, *HOME)
            near = [frames.enu_to_ned([m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z])
                    for t, m in probe.messages[odom_topic] if abs(t - received_at) < 0.6]
            assert min(np.linalg.norm(np.array([n, e, d]) - p) for p in near) < 0.05
            assert math.hypot(n, e) > 0.05          # it did move

            assert await param.get_param_float("SIM_RTF") == 1.0
            await param.set_param_float("MAN_MAX_MOMENT", 123.0)
            assert await param.get_param_float("MAN_MAX_MOMENT") == 123.0
            await param.set_param_float("MAN_MAX_MOMENT", 300.0)
            # every parameter, with its true value: integers and booleans as REAL32, read the same as pymavlink
            every = await param.get_all_params()
            got = {p.name: p.value for p in every.float_params}
            assert set(got) == set(mavlink_table()) and not every.int_params
            assert (got["MAN_Z_CENTER"], got["MAV_SYSID"], got["SIM_LOCKSTEP"], got["SIM_START_ARMED"],
                    got["SIM_LOCK_STEPS"]) == (500.0, 1.0, 0.0, 0.0, 1.0)
            await param.set_param_float("MAN_Z_CENTER", 400.0)
            assert await param.get_param_float("MAN_Z_CENTER") == 400.0
            await param.set_param_float("MAN_Z_CENTER", 500.0)
            with pytest.raises(ParamError) as refused:                 # an int set of a REAL32 parameter
                await param.set_param_int("MAN_Z_CENTER", 400)
            assert refused.value.result == ParamResult.WRONG_TYPE
            with pytest.raises(ParamError):                            # out of range: refused, not a hang
                await param.set_param_float("SIM_RTF", -1.0)
            assert await param.get_param_float("SIM_RTF") == 1.0
            # MAVSDK names flight modes for PX4 and ArduPilot autopilots only (README says so): MANUAL reads UNKNOWN
            assert await asyncio.wait_for(first(tel.subscribe_flight_mode()), 5) == FlightMode.UNKNOWN
            await action.disarm()
            assert probe.wait_for(lambda: diagnostic_values(probe, "aerostat_sim").get("armed") == "false", 5)

    async def main():
        spinner = asyncio.create_task(spin_ros())
        try:
            await asyncio.wait_for(scenario(), 90)
        finally:
            spinner.cancel()

    asyncio.run(main())


def test_mavproxy_headless_detects_the_vehicle_shows_blimp_modes_fetches_parameters_and_arms(stack, tmp_path):
    probe = stack["probe"]
    arm_sim(stack, False)
    proxy = MavProxy(stack["ports"]["mavproxy"], tmp_path)
    wait_log, send = proxy.wait_log, proxy.send
    try:
        assert wait_log("Detected vehicle 1:1"), proxy.text()
        assert wait_log("Mode MANUAL"), proxy.text()
        assert wait_log("GPS lock at"), proxy.text()                 # its first 3D fix, from GPS_RAW_INT
        count = len(mavlink_table())
        assert wait_log(f"Received {count} parameters", 60), proxy.text()
        send("mode")
        assert wait_log("Available modes:  LAND, MANUAL, VELOCITY, LOITER, RTL, AUTO, HOLD"), proxy.text()
        send("arm throttle")
        assert wait_log("COMPONENT_ARM_DISARM: ACCEPTED"), proxy.text()
        assert probe.wait_for(lambda: diagnostic_values(probe, "aerostat_sim").get("armed") == "true", 5)
        send("param show SIM_RTF")
        assert wait_log("SIM_RTF          1.0"), proxy.text()
        send("param show MAN_Z_CENTER")                      # an integer and a boolean, shown as pymavlink reads them
        assert wait_log("MAN_Z_CENTER     500.0"), proxy.text()
        send("param show SIM_LOCKSTEP")
        assert wait_log("SIM_LOCKSTEP     0.0"), proxy.text()
        send("param set MAN_Z_CENTER 250")

        def shows_250():
            send("param show MAN_Z_CENTER")
            return wait_log("MAN_Z_CENTER     250.0", 1.0)

        assert any(shows_250() for _ in range(10)), proxy.text()
        send("param set MAN_Z_CENTER 500")
    finally:
        proxy.stop()
        arm_sim(stack, False)


def test_the_battery_reaches_the_ground_stations_as_the_sim_publishes_it(stack, tmp_path):
    """BATTERY_STATUS and SYS_STATUS carry power/battery's values in MAVLink's units and signs (QGroundControl sums
    the cells, takes current / 100 and the percentage); MAVProxy's bat shows them."""
    gcs, probe = stack["gcs"], stack["probe"]
    topic = SIM.topic("power_battery").resolved
    assert probe.wait_for(lambda: probe.messages[topic], 10)
    status = gcs.wait("BATTERY_STATUS", 10)
    probe.spin_for(0.5)
    # the sample it was made from: the one whose charge gives its consumed mAh (they change every 0.1 s)
    ros = [m for _, m in probe.messages[topic][-100:]
           if abs(status.current_consumed - 1000.0 * (m.capacity - m.charge)) <= 1.0]
    assert ros, (status, probe.last(topic))
    ros = ros[-1]
    volts = sum(v for v in status.voltages if v != 65535) + sum(v for v in status.voltages_ext if v != 0)
    assert volts / 1000.0 == pytest.approx(ros.voltage, abs=0.002 * len(ros.cell_voltage))   # 1 mV a cell
    assert status.battery_remaining == round(100.0 * ros.percentage)
    assert status.current_battery == round(-100.0 * ros.current)                         # discharge positive, cA
    sys_status = gcs.wait("SYS_STATUS", 5)
    assert sys_status.voltage_battery / 1000.0 == pytest.approx(ros.voltage, abs=0.2)    # a later sample
    assert sys_status.battery_remaining == pytest.approx(status.battery_remaining, abs=1)
    assert sys_status.onboard_control_sensors_health & mav.MAV_SYS_STATUS_SENSOR_BATTERY
    proxy = MavProxy(stack["ports"]["mavproxy"], tmp_path)
    try:
        assert proxy.wait_log("Detected vehicle 1:1"), proxy.text()
        proxy.send(f"set numcells {len(ros.cell_voltage)}")
        time.sleep(2.0)
        proxy.send("bat")
        assert proxy.wait_log(f"Flight battery:   {status.battery_remaining}%"), proxy.text()
        assert proxy.wait_log(f"V/cell for {len(ros.cell_voltage)} cells"), proxy.text()
    finally:
        proxy.stop()


# --- signing ------------------------------------------------------------------------------------------------
def test_with_signing_an_unsigned_arm_is_refused_and_counted_a_signed_one_accepted(stack, tmp_path):
    key = bytes(range(32))
    key_file = tmp_path / "signing.key"
    key_file.write_text(key.hex())
    (port,) = free_udp_ports(1)
    probe = stack["probe"]
    arm_sim(stack, False)
    bridge = NodeProcess(BRIDGE, ros_args(endpoints=[f"udpout:127.0.0.1:{port}"], signing_key_file=str(key_file),
                                         state_source="truth"),
                         tmp_path / "signed_bridge.log")
    unsigned = GroundStation(port)
    try:
        hb = unsigned.wait_heartbeat(30)
        assert hb is not None
        assert hb.get_msgbuf()[2] & mav.MAVLINK_IFLAG_SIGNED          # the vehicle signs what it sends
        assert probe.wait_for(lambda: diagnostic_values(probe, "aerostat_sim").get("armed") == "false", 5)
        ack = unsigned.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1, timeout=2.0)
        assert ack is None
        probe.spin_for(1.5)                                            # a fresh sim status: still disarmed
        assert diagnostic_values(probe, "aerostat_sim").get("armed") == "false"
        assert probe.wait_for(lambda: any(int(st_values.get("unsigned_refused", 0)) >= 1
                                          for st_values in _bridge_diags(probe, "true")), 5)
        unsigned.close()

        signed = GroundStation(port, signing_key=key)
        assert signed.wait_heartbeat(10) is not None
        ack = signed.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1, timeout=5.0)
        assert ack is not None and ack.result == mav.MAV_RESULT_ACCEPTED
        assert probe.wait_for(lambda: diagnostic_values(probe, "aerostat_sim").get("armed") == "true", 5)
        signed.close()
    finally:
        bridge.stop()
        arm_sim(stack, False)


def _bridge_diags(probe, signing):
    out = []
    for _, msg in probe.messages.get("/diagnostics", []):
        for st in msg.status:
            values = {kv.key: kv.value for kv in st.values}
            if st.name == "aerostat_mavlink_bridge" and values.get("signing") == signing:
                out.append(values)
    return out


def test_bad_endpoints_stop_the_bridge_with_a_reason(tmp_path):
    bad = NodeProcess(BRIDGE, ros_args(endpoints=["tcp:127.0.0.1:5760"]), tmp_path / "bad.log")
    bad.proc.wait(timeout=30)
    assert bad.proc.returncode == 2
    assert "expected udpout:HOST:PORT or udpin:HOST:PORT" in bad.output()
    bad.stop()


def test_standard_modes_protocol_names_the_modes_for_any_ground_station(stack):
    """What QGroundControl asks a generic autopilot for (pymavlink here, with the `all` dialect)."""
    from aerostat_ros.mavlink.modes import FLIGHT_MODES

    gcs = stack["gcs"]
    gcs.drain()
    ack = gcs.command(mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AVAILABLE_MODES, 0)
    assert ack is not None and ack.result == mav.MAV_RESULT_ACCEPTED
    names = {}
    end = time.monotonic() + 5
    while len(names) < len(FLIGHT_MODES) and time.monotonic() < end:
        m = gcs.wait("AVAILABLE_MODES", 1.0)
        if m is not None:
            names[m.mode_index] = m.mode_name
    assert [names[i] for i in sorted(names)] == [f.name for f in FLIGHT_MODES]
    current = gcs.wait("CURRENT_MODE", 5)                 # streamed at 0.5 Hz
    assert current is not None and current.custom_mode == 1


def test_an_arm_request_that_times_out_never_takes_effect_later(stack):
    """Before: the sim, stopped, answered late and armed anyway; rclpy logged an unhandled exception."""
    gcs, probe = stack["gcs"], stack["probe"]
    sim = stack["procs"][0]
    arm_sim(stack, False)
    os.kill(sim.proc.pid, signal.SIGSTOP)
    try:
        gcs.drain()
        gcs.mav.command_long_send(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        ack = gcs.wait("COMMAND_ACK", 8, lambda m: m.command == mav.MAV_CMD_COMPONENT_ARM_DISARM)
        assert ack is not None and ack.result == mav.MAV_RESULT_FAILED
    finally:
        os.kill(sim.proc.pid, signal.SIGCONT)
    start = time.monotonic()

    def fresh_disarmed():
        msg, st = diagnostic_status(probe, "aerostat_sim")
        return msg is not None and seconds_of(msg.header.stamp) > 0 and probe.messages["/diagnostics"][-1][0] > start \
            and diagnostic_values(probe, "aerostat_sim").get("armed") == "false"

    assert probe.wait_for(fresh_disarmed, 10)
    probe.spin_for(2.0)
    assert diagnostic_values(probe, "aerostat_sim").get("armed") == "false"
    assert probe.wait_for(lambda: "ignored, its sender has given up on it" in sim.output(), 10), sim.output()
    assert "Unhandled exception" not in stack["procs"][2].output()
    gcs.wait_heartbeat(10)


def test_the_home_altitude_is_the_models_unless_given(stack, tmp_path):
    """Stratospheric: home at 20 km, where its air is; a home_alt_m given is kept."""
    from rcl_interfaces.srv import GetParameters

    (port,) = free_udp_ports(1)
    procs = [NodeProcess(BRIDGE, ["-r", f"__ns:=/alt{k}"] + ros_args(endpoints=[f"udpout:127.0.0.1:{port}"],
                                                                      state_source="truth", **extra),
                         tmp_path / f"bridge{k}.log")
             for k, extra in enumerate(({"model_preset": "stratospheric"}, {"home_alt_m": 100.0}))]
    try:
        for k, want in enumerate((20_000.0, 100.0)):
            res = stack["probe"].call(GetParameters, f"/alt{k}/aerostat_mavlink_bridge/get_parameters",
                                      GetParameters.Request(names=["home_alt_m"]), timeout=60)
            assert res.values[0].double_value == want, procs[k].output()
    finally:
        for p in procs:
            p.stop()


# --- the component information protocol, as QGroundControl fetches it ---------------------------------------------
def ftp_send(gcs, seq, opcode, session=0, offset=0, size=None, data=b""):
    from aerostat_ros.mavlink.ftp import FTP_HEADER, FTP_PAYLOAD

    body = FTP_HEADER.pack(seq, session, opcode, len(data) if size is None else size, 0, 0, 0, offset) + data
    gcs.mav.file_transfer_protocol_send(0, 1, 1, list(body) + [0] * (FTP_PAYLOAD - len(body)))


def ftp_replies(gcs, opcode, until, timeout=5.0):
    """(header fields, data) of the FTP replies to ``opcode`` until ``until(replies)``."""
    from aerostat_ros.mavlink.ftp import FTP_HEADER

    out = []
    end = time.monotonic() + timeout
    while time.monotonic() < end and not until(out):
        m = gcs.wait("FILE_TRANSFER_PROTOCOL", 0.5)
        if m is None:
            continue
        payload = bytes(m.payload)
        head = FTP_HEADER.unpack_from(payload)          # seq, session, opcode, size, req_opcode, burst, pad, offset
        if head[4] == opcode:
            out.append((head, payload[FTP_HEADER.size:FTP_HEADER.size + head[3]]))
    return out


def ftp_fetch(gcs, uri):
    """A file by its mftp:// URI as QGroundControl's FTP manager reads it: open, burst reads to its size, close."""
    from aerostat_ros.mavlink import ftp

    assert uri.startswith("mftp://"), uri
    ftp_send(gcs, 1, ftp.OP_OPEN_FILE_RO, data=uri[len("mftp://"):].encode())
    (head, data), = ftp_replies(gcs, ftp.OP_OPEN_FILE_RO, lambda r: r)
    assert head[2] == ftp.FTP_OP_ACK, data
    session, size = head[1], struct.unpack("<I", data)[0]
    content = b""
    while len(content) < size:
        ftp_send(gcs, 2, ftp.OP_BURST_READ_FILE, session=session, offset=len(content), size=239)
        for h, chunk in ftp_replies(gcs, ftp.OP_BURST_READ_FILE, lambda r: r and r[-1][0][5], 10.0):
            assert h[2] == ftp.FTP_OP_ACK and h[7] == len(content), (h, chunk)
            content += chunk
    ftp_send(gcs, 3, ftp.OP_READ_FILE, session=session, offset=size, size=239)         # past the end: EOF
    (head, data), = ftp_replies(gcs, ftp.OP_READ_FILE, lambda r: r)
    assert head[2] == ftp.FTP_OP_NAK and data == bytes([ftp.ERR_EOF])
    ftp_send(gcs, 4, ftp.OP_TERMINATE_SESSION, session=session)
    (head, _), = ftp_replies(gcs, ftp.OP_TERMINATE_SESSION, lambda r: r)
    assert head[2] == ftp.FTP_OP_ACK
    return content


def test_component_metadata_gives_every_parameter_its_description_unit_and_range(stack):
    """COMPONENT_METADATA names the general metadata file, that names the parameter metadata; both come over
    MAVLink FTP with the CRCs they were announced with, and every parameter the vehicle lists is described from the
    one parameter table."""
    from aerostat_ros.mavlink.component_info import crc32
    from aerostat_ros.parameters.bridge import mavlink_table

    gcs = stack["gcs"]
    gcs.drain()
    assert gcs.command(mav.MAV_CMD_REQUEST_MESSAGE, 397).result == mav.MAV_RESULT_ACCEPTED
    meta = gcs.wait("COMPONENT_METADATA", 5)
    assert meta is not None and meta.uri.startswith("mftp://")
    general_bytes = ftp_fetch(gcs, meta.uri)
    assert crc32(general_bytes) == meta.file_crc
    general = json.loads(general_bytes)
    (params_type,) = [t for t in general["metadataTypes"] if t["type"] == 1]          # COMP_METADATA_TYPE_PARAMETER
    params_bytes = ftp_fetch(gcs, params_type["uri"])
    assert crc32(params_bytes) == params_type["fileCrc"]
    described = {p["name"]: p for p in json.loads(params_bytes)["parameters"]}
    table = mavlink_table()
    assert set(described) == set(table)
    rtf = described["SIM_RTF"]
    assert (rtf["min"], rtf["max"], rtf["type"]) == (0.0, 10000.0, "Float") and rtf["shortDesc"]
    for pid, (owner, p) in table.items():
        d = described[pid]
        assert d["shortDesc"] == p.description and d["units"] == p.unit, pid
        if p.kind == "bool":
            assert [v["value"] for v in d["values"]] == [0, 1], pid
        elif p.low is not None:
            assert (d["min"], d["max"]) == (float(p.low), float(p.high)), pid
    # a file that is not there, and MAVProxy's parameter file, are still refused at once
    from aerostat_ros.mavlink import ftp
    ftp_send(gcs, 9, ftp.OP_OPEN_FILE_RO, data=b"@PARAM/param.pck")
    (head, data), = ftp_replies(gcs, ftp.OP_OPEN_FILE_RO, lambda r: r)
    assert head[2] == ftp.FTP_OP_NAK and data == bytes([ftp.ERR_FILE_NOT_FOUND])
