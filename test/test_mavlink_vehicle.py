"""The MAVLink vehicle protocol without ROS or sockets: a fake clock, messages in, replies out.  Then the UDP
links alone, on loopback."""

import math
import select
import socket
import struct
import sys
import time

import numpy as np
import pytest

from aerostat_ros.mavlink import mavlink2 as mav
from aerostat_ros.mavlink.links import EndpointError, Links, parse_endpoint
from aerostat_ros.control.navigator import NavMode
from aerostat_ros.mavlink.vehicle import Actions, Vehicle, VehicleConfig


class Clock:
    def __init__(self):
        self.t = 100.0

    def __call__(self):
        return self.t


class Recorder(Actions):
    def __init__(self):
        self.armed = []
        self.wrenches = []

    def arm(self, armed, done):
        self.armed.append(armed)
        done(mav.MAV_RESULT_ACCEPTED, "")

    def manual_wrench(self, wrench_frd):
        self.wrenches.append(np.asarray(wrench_frd))


def make_vehicle():
    clock = Clock()
    actions = Recorder()
    v = Vehicle(VehicleConfig(state_source="truth"), actions, clock=clock)
    v.telemetry.received = True
    v.telemetry.updated_monotonic = clock.t
    return v, clock, actions


def incoming(msg, src_system=255, src_component=190):
    """A message as the parser hands it over (packed and parsed back)."""
    packer = mav.MAVLink(None, src_system, src_component)
    return mav.MAVLink(None, 1, 1).parse_buffer(msg.pack(packer))[0]


def send(v, msg):
    out = []
    v.handle(incoming(msg), out.append, out.append)
    return out


def command(v, cmd, *p):
    params = list(p) + [math.nan] * (7 - len(p))     # unused parameters as MAVSDK sends them
    return send(v, mav.MAVLink_command_long_message(1, 1, cmd, 0, *params))


def test_streams_follow_their_rates_on_the_vehicle_clock():
    v, clock, _ = make_vehicle()
    counts = {}
    for _ in range(1000):                                   # 10 s in 10 ms ticks
        v.telemetry.updated_monotonic = clock.t
        for m in v.due():
            counts[m.get_type()] = counts.get(m.get_type(), 0) + 1
        clock.t += 0.01
    assert counts["HEARTBEAT"] == 10 and counts["ATTITUDE"] == 100 and counts["HOME_POSITION"] == 5
    v.set_rate("attitude", 0.0)
    clock.t += 1.0
    assert "ATTITUDE" not in [m.get_type() for m in v.due()]


def test_a_stall_does_not_burst_the_streams():
    v, clock, _ = make_vehicle()
    v.due()
    clock.t += 5.0                                          # the node was stalled for 5 s
    v.telemetry.updated_monotonic = clock.t
    assert [m.get_type() for m in v.due()].count("ATTITUDE") == 1


@pytest.mark.parametrize("params, result, mode", [
    ((1, 1), mav.MAV_RESULT_ACCEPTED, 1),                   # MAVProxy: Blimp MANUAL
    ((1 | 128, 1, 0), mav.MAV_RESULT_ACCEPTED, 1),          # MAVSDK: PX4 MANUAL, armed flag set
    ((1, 4, 3), mav.MAV_RESULT_ACCEPTED, 6),                # MAVSDK's hold: PX4 AUTO/LOITER -> HOLD
    ((1, 4, 5), mav.MAV_RESULT_ACCEPTED, 4),                # PX4 AUTO/RTL -> RTL
    ((1, 3, 0), mav.MAV_RESULT_ACCEPTED, 3),                # Blimp LOITER (PX4 POSCTL alike)
    ((1, 2), mav.MAV_RESULT_ACCEPTED, 2),                   # Blimp VELOCITY
    ((1, 4, 4), mav.MAV_RESULT_DENIED, 1),                  # PX4 AUTO/MISSION -> AUTO: no mission loaded
    ((1, 5), mav.MAV_RESULT_DENIED, 1),                     # Blimp AUTO: no mission loaded
    ((1, 6, 1), mav.MAV_RESULT_DENIED, 1),                  # PX4 OFFBOARD/1: no such mode
    ((1, 99), mav.MAV_RESULT_DENIED, 1),                    # nothing at all
    ((0, 1), mav.MAV_RESULT_DENIED, 1),                     # not a custom mode
])
def test_mode_encodings(params, result, mode):
    v, _, _ = make_vehicle()
    v.telemetry.armed = True
    v.intake.take_pose(1.0, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0] * 3, [0.0] * 3, [0.0] * 3)
    acks = [m for m in command(v, mav.MAV_CMD_DO_SET_MODE, *params) if m.get_type() == "COMMAND_ACK"]
    assert acks[0].result == result
    assert v.mode == mode and v.build(mav.MAVLINK_MSG_ID_HEARTBEAT).custom_mode == mode
    if result == mav.MAV_RESULT_DENIED:
        assert any(m.get_type() == "STATUSTEXT" for m in v.due())


def test_modes_that_need_a_position_or_arming_are_denied_with_the_reason():
    v, _, _ = make_vehicle()
    (ack,) = command(v, mav.MAV_CMD_DO_SET_MODE, 1, 3)
    assert ack.result == mav.MAV_RESULT_DENIED
    texts = [m.text for m in v.due() if m.get_type() == "STATUSTEXT"]
    assert texts == ["Mode LOITER: needs a position (no odometry)"]
    v.intake.take_pose(1.0, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0] * 3, [0.0] * 3, [0.0] * 3)
    (ack,) = command(v, mav.MAV_CMD_NAV_RETURN_TO_LAUNCH)
    assert ack.result == mav.MAV_RESULT_DENIED
    assert [m.text for m in v.due() if m.get_type() == "STATUSTEXT"] == ["Mode RTL: disarmed: arm first"]


def test_arming_needs_fresh_simulator_data_unless_forced():
    v, clock, actions = make_vehicle()
    clock.t += 10.0                                         # no telemetry for 10 s
    (ack,) = command(v, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert ack.result == mav.MAV_RESULT_DENIED and actions.armed == []
    v.telemetry.updated_monotonic = clock.t
    (ack,) = command(v, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert ack.result == mav.MAV_RESULT_ACCEPTED and actions.armed == [True] and v.telemetry.armed
    hb = v.build(mav.MAVLINK_MSG_ID_HEARTBEAT)
    assert hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED and hb.system_status == mav.MAV_STATE_ACTIVE
    v.telemetry.sim_fault = "slack cable"
    (ack,) = command(v, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert ack.result == mav.MAV_RESULT_DENIED
    (ack,) = command(v, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1, 21196)
    assert ack.result == mav.MAV_RESULT_ACCEPTED


def test_manual_control_is_a_body_frd_wrench_and_times_out():
    v, clock, actions = make_vehicle()
    send(v, mav.MAVLink_manual_control_message(1, 1000, -500, 1000, 250, 0))
    x, y, z, l_, m_, n = actions.wrenches[-1]
    assert (x, y, z, n) == (50.0, -25.0, -50.0, 75.0) and l_ == m_ == 0.0    # full throttle is up: -Z
    send(v, mav.MAVLink_manual_control_message(1, 0x7FFF, 0, 500, 0, 0))     # x invalid, throttle centred
    assert np.all(actions.wrenches[-1] == 0.0)
    clock.t += 0.6
    v.due()
    assert np.all(actions.wrenches[-1] == 0.0) and len(actions.wrenches) == 3
    send(v, mav.MAVLink_manual_control_message(7, 1000, 0, 500, 0, 0))         # for another vehicle
    assert len(actions.wrenches) == 3 and v.counters.wrong_target == 1


def test_signing_lets_only_link_housekeeping_through_unsigned():
    v, _, _ = make_vehicle()
    assert v.allow_unsigned(None, mav.MAVLINK_MSG_ID_HEARTBEAT)
    assert not v.allow_unsigned(None, mav.MAVLINK_MSG_ID_COMMAND_LONG)
    assert not v.allow_unsigned(None, mav.MAVLINK_MSG_ID_PARAM_SET)


# --- links: signing and peers, on loopback ------------------------------------------------------------------

KEY = bytes(range(32))


def free_port():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


@pytest.fixture
def signed_links():
    ports = [free_port(), free_port()]
    v, _, _ = make_vehicle()
    links = Links([f"udpin:127.0.0.1:{p}" for p in ports], system_id=1, signing_key=KEY,
                  allow_unsigned=v.allow_unsigned)
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sender.bind(("127.0.0.1", 0))
    yield links, ports, sender, v
    sender.close()
    links.close()


def gcs_packer(key=KEY, timestamp=None, link_id=0):
    packer = mav.MAVLink(None, 255, 190)
    if key is not None:
        packer.signing.secret_key = key
        packer.signing.sign_outgoing = True
        packer.signing.link_id = link_id
        packer.signing.timestamp = timestamp if timestamp is not None else int((time.time() - 1420070400) * 1e5)
    return packer


def deliver(links, vehicle, sender, port, frame):
    """Send one datagram to a link and hand what it parses to the vehicle; the parsed messages."""
    sender.sendto(frame, ("127.0.0.1", port))
    sock = next(link.sock for link in links.links if link.sock.getsockname()[1] == port)
    assert select.select([sock], [], [], 5.0)[0]
    got = []
    for link, addr, data in links.receive():
        for msg in links.parse(link, data):
            links.heard(link, addr, 0.0, msg)
            vehicle.handle(msg, lambda m: None, lambda m: None)
            got.append(msg)
    return got


def command_frame(packer):
    return mav.MAVLink_command_long_message(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0, 148, 0, 0, 0, 0, 0, 0).pack(packer)


def test_a_signed_frame_replayed_into_another_link_is_refused_once(signed_links):
    links, ports, sender, v = signed_links
    frame = command_frame(gcs_packer())
    (first,) = deliver(links, v, sender, ports[0], frame)
    assert first.get_type() == "COMMAND_LONG" and first._signed
    (again,) = deliver(links, v, sender, ports[1], frame)           # the same bytes, on the other link
    assert again.get_type() == "BAD_DATA"
    assert v.counters.unsigned_refused == 1 and v.counters.malformed == 0


def test_a_forged_far_future_frame_does_not_lock_the_ground_station_out(signed_links):
    links, ports, sender, v = signed_links
    future = bytearray(command_frame(gcs_packer(timestamp=int((time.time() - 1420070400 + 10 * 365 * 86400) * 1e5))))
    future[-1] ^= 0xFF                                               # the signature no longer verifies
    (forged,) = deliver(links, v, sender, ports[0], bytes(future))
    assert forged.get_type() == "BAD_DATA"
    (real,) = deliver(links, v, sender, ports[0], command_frame(gcs_packer()))
    assert real.get_type() == "COMMAND_LONG"                        # the real station still gets through
    assert v.counters.unsigned_refused == 1


def test_unsigned_and_wrongly_keyed_frames_are_refused_but_heartbeats_pass(signed_links):
    links, ports, sender, v = signed_links
    (unsigned,) = deliver(links, v, sender, ports[0], command_frame(gcs_packer(key=None)))
    (wrong_key,) = deliver(links, v, sender, ports[0], command_frame(gcs_packer(key=bytes(32))))
    assert unsigned.get_type() == wrong_key.get_type() == "BAD_DATA"
    hb = mav.MAVLink_heartbeat_message(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3)
    (beat,) = deliver(links, v, sender, ports[0], hb.pack(gcs_packer(key=None)))
    assert beat.get_type() == "HEARTBEAT"
    assert v.counters.unsigned_refused == 2
    assert links.peer_count(0.0) == 0                    # unsigned: no stream target when signing is on


def test_peers_need_a_valid_message_are_bounded_and_pruned():
    port = free_port()
    v, _, _ = make_vehicle()
    links = Links([f"udpin:127.0.0.1:{port}"], system_id=1, max_peers=2)
    senders = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(4)]
    try:
        for s_ in senders:
            s_.bind(("127.0.0.1", 0))
        deliver(links, v, senders[0], port, b"\x01")                   # garbage earns nothing
        assert links.peer_count(0.0) == 0
        hb = mav.MAVLink_heartbeat_message(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3)
        for s_ in senders[:2]:
            deliver(links, v, s_, port, hb.pack(gcs_packer(key=None)))
        first = set(links.links[0].destinations(0.0))
        assert len(first) == 2
        # a full link: a late ground station takes the place of the one heard least recently, it is not locked out
        for s_ in senders[2:]:
            deliver(links, v, s_, port, hb.pack(gcs_packer(key=None)))
        assert links.peer_count(0.0) == 2 and links.peers_evicted == 2
        late = {("127.0.0.1", s_.getsockname()[1]) for s_ in senders[2:]}
        assert set(links.links[0].destinations(0.0)) == late
        from aerostat_ros.mavlink.links import PEER_TIMEOUT_S
        assert links.peer_count(PEER_TIMEOUT_S + 1.0) == 0             # silent peers are pruned
        assert links.links[0].destinations(PEER_TIMEOUT_S + 1.0) == []
    finally:
        for s_ in senders:
            s_.close()
        links.close()


@pytest.mark.parametrize("text", ["tcp:127.0.0.1:5760", "udpout:127.0.0.1", "udpin:127.0.0.1:x",
                                  "udpout:127.0.0.1:70000"])
def test_bad_endpoints_are_named(text):
    with pytest.raises(EndpointError, match="endpoint"):
        parse_endpoint(text)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="SO_RXQ_OVFL is Linux's")
def test_datagrams_the_kernel_drops_are_counted():
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()
    links = Links([f"udpin:127.0.0.1:{port}"], system_id=1)
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        assert links.counts_drops
        links.links[0].sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)   # room for a few only
        n = 300
        for _ in range(n):
            sender.sendto(b"\xfd" + bytes(99), ("127.0.0.1", port))
        read = len(links.receive())
        links.refresh_kernel_drops()                       # read now, without another datagram
        assert links.kernel_drops > 0
        assert read + links.kernel_drops == n
        sender.sendto(b"\xfd", ("127.0.0.1", port))       # and the count that comes with the next datagram agrees
        assert select.select([links.links[0].sock], [], [], 5.0)[0]
        read += len(links.receive())
        assert read + links.kernel_drops == n + 1
    finally:
        sender.close()
        links.close()


def test_every_stream_and_requestable_message_has_a_builder_and_packs():
    from aerostat_ros.mavlink.streams import STREAM_OF_ID
    from aerostat_ros.mavlink.vehicle import ON_REQUEST

    v, _, _ = make_vehicle()
    assert set(v.builders) == set(STREAM_OF_ID) | set(ON_REQUEST)
    packer = mav.MAVLink(None, 1, 1)
    # the conditional ones say nothing without their subject: no target, no fence
    assert v.build(mav.MAVLINK_MSG_ID_POSITION_TARGET_GLOBAL_INT) is None
    assert v.build(mav.MAVLINK_MSG_ID_FENCE_STATUS) is None
    assert v.build(mav.MAVLINK_MSG_ID_BATTERY_STATUS) is None            # no battery heard yet
    v.intake.take_battery(1.0, 52.0, -10.0, 300.0, 577.0, 0.52, [52.0 / 14] * 14)
    v.nav.config.fence_enable = True
    v.nav.update(1.0, [0.0, 0.0, 0.0], 0.0)
    assert v.nav.set_mode(NavMode.LOITER) == ""
    for msg_id in v.builders:
        msg = v.build(msg_id)
        assert msg.get_msgId() == msg_id
        msg.pack(packer)
    with pytest.raises(KeyError):
        v.build(mav.MAVLINK_MSG_ID_MISSION_ITEM_INT)


def test_signing_keys_from_hex_or_a_passphrase(tmp_path):
    import hashlib

    from aerostat_ros.mavlink.links import load_signing_key

    key = bytes(range(32))
    (tmp_path / "hex").write_text(key.hex().upper() + "\n")
    assert load_signing_key(tmp_path / "hex") == key
    (tmp_path / "phrase").write_text("  correct horse battery staple\n")
    assert load_signing_key(tmp_path / "phrase") == hashlib.sha256(b"correct horse battery staple").digest()
    (tmp_path / "short").write_text("abcd")                   # hex, but not 32 bytes: a passphrase
    assert load_signing_key(tmp_path / "short") == hashlib.sha256(b"abcd").digest()
    (tmp_path / "empty").write_text(" \n")
    with pytest.raises(ValueError, match="empty"):
        load_signing_key(tmp_path / "empty")
    with pytest.raises(OSError):
        load_signing_key(tmp_path / "missing")


# --- telemetry in: checked at the edge; packing never fails ---------------------------------------------------
GOOD_POSE = dict(sim_time_s=12.5, position_ned_m=[10.0, -5.0, -100.0], q_ned_frd=[1.0, 0, 0, 0],
                 velocity_ned_mps=[1.0, 0.5, 0.0], velocity_frd_mps=[1.0, 0.5, 0.0], rates_frd_radps=[0, 0, 0.1])


@pytest.mark.parametrize("field, bad", [
    ("sim_time_s", -1.0), ("sim_time_s", math.nan), ("sim_time_s", 1e300),
    ("position_ned_m", [0.0, 0.0, -1e9]), ("position_ned_m", [math.nan, 0, 0]), ("position_ned_m", [0.0, 0.0]),
    ("q_ned_frd", [0.0, 0.0, 0.0, 0.0]), ("q_ned_frd", [math.inf, 0, 0, 0]), ("q_ned_frd", [1.0, 0, 0]),
    ("velocity_ned_mps", [math.nan, 0, 0]), ("velocity_ned_mps", [1e6, 0, 0]),
    ("velocity_frd_mps", [0, -math.inf, 0]), ("rates_frd_radps", [0, 0, 1e4]), ("rates_frd_radps", "abc"),
])
def test_a_bad_pose_is_refused_counted_and_the_last_good_kept(field, bad):
    from aerostat_ros.mavlink.telemetry import TelemetryRejected

    v, _, _ = make_vehicle()
    v.intake.take_pose(**GOOD_POSE)
    before = v.build(mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT)
    with pytest.raises(TelemetryRejected):
        v.intake.take_pose(**{**GOOD_POSE, field: bad})
    assert v.counters.telemetry_rejected == 1
    after = v.build(mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT)
    assert (after.relative_alt, after.vx, after.time_boot_ms) == (before.relative_alt, before.vx, 12500)


@pytest.mark.parametrize("thrust, tilt", [([math.nan] * 4, [0.0] * 4), ([1.0] * 3, [0.0] * 4),
                                          ([1.0] * 4, [math.inf] * 4), ([1e300] * 4, [0.0] * 4)])
def test_bad_thruster_states_are_refused(thrust, tilt):
    from aerostat_ros.mavlink.telemetry import TelemetryRejected

    v, _, _ = make_vehicle()
    v.intake.take_thrusters(1.0, [10.0] * 4, [0.1] * 4)
    with pytest.raises(TelemetryRejected):
        v.intake.take_thrusters(1.0, thrust, tilt)
    assert v.build(mav.MAVLINK_MSG_ID_VFR_HUD).throttle == 10
    assert v.counters.telemetry_rejected == 1


def test_wind_goes_out_as_wind_cov_and_ardupilot_wind_with_its_variability():
    from aerostat_ros.mavlink.telemetry import TelemetryRejected

    v, _, _ = make_vehicle()
    v.intake.take_wind(0.0, [0.0, -2.0, 0.5])                 # air moving west and down: blowing from the east
    cov, ardu = v.build(mav.MAVLINK_MSG_ID_WIND_COV), v.build(mav.MAVLINK_MSG_ID_WIND)
    assert (cov.wind_x, cov.wind_y, cov.wind_z) == pytest.approx((0.0, -2.0, 0.5))
    assert (cov.var_horiz, cov.var_vert) == (0.0, 0.0)
    assert (ardu.direction, ardu.speed, ardu.speed_z) == pytest.approx((90.0, 2.0, 0.5))
    rng = np.random.default_rng(0)
    for k in range(1, 2001):                           # 200 s of 10 Hz samples, sigma 0.5 m/s east
        v.intake.take_wind(0.1 * k, [0.0, -2.0 + 0.5 * rng.standard_normal(), 0.5])
    cov = v.build(mav.MAVLINK_MSG_ID_WIND_COV)
    assert cov.var_horiz == pytest.approx(0.5, rel=0.25) and cov.var_vert == pytest.approx(0.0, abs=1e-9)
    for bad in ([math.nan, 0, 0], [0, 0, 1e6], [1.0, 2.0]):
        with pytest.raises(TelemetryRejected):
            v.intake.take_wind(300.0, bad)
    assert v.build(mav.MAVLINK_MSG_ID_WIND_COV).wind_z == pytest.approx(0.5)


def test_every_message_packs_at_the_bounds_of_what_is_accepted():
    from aerostat_ros.mavlink import battery as bt
    from aerostat_ros.mavlink import telemetry as tm

    v, _, _ = make_vehicle()
    d, s = tm.MAX_DISTANCE_M, tm.MAX_SPEED_MPS
    v.intake.take_pose(tm.MAX_SIM_TIME_S, [d, -d, -d], [0.5, 0.5, 0.5, 0.5], [s, -s, s], [s, s, -s], [100, -100, 100])
    v.intake.take_thrusters(tm.MAX_SIM_TIME_S, [tm.MAX_THRUST_N] * 4, [-2 * math.pi] * 4)
    v.intake.take_swing(0.0, [math.pi, -math.pi])
    v.intake.take_sling_force(0.0, [0.0, 0.0, tm.MAX_TENSION_N])
    v.intake.take_battery(tm.MAX_SIM_TIME_S, bt.MAX_VOLTAGE_V, -bt.MAX_CURRENT_A, bt.MAX_CHARGE_AH, bt.MAX_CHARGE_AH,
                          1.0, [bt.MAX_VOLTAGE_V] * bt.MAX_CELLS)
    v.nav.config.fence_enable = True
    assert v.nav.set_mode(NavMode.LOITER) == ""      # a target at the far corner
    packer = mav.MAVLink(None, 1, 1)
    for msg_id in v.builders:
        v.build(msg_id).pack(packer)
    assert v.build(mav.MAVLINK_MSG_ID_VFR_HUD).throttle == 100                  # clamped to its percent


def test_a_message_that_cannot_be_built_is_counted_and_the_others_still_go_out():
    v, clock, _ = make_vehicle()
    v.telemetry.swing_rad = np.array([1.0])              # bypassing the checks: DEBUG_VECT cannot be built
    clock.t += 10.0
    out = v.due()
    assert v.counters.build_errors == 1
    assert {m.get_type() for m in out} >= {"HEARTBEAT", "ATTITUDE", "GLOBAL_POSITION_INT"}


@pytest.mark.parametrize("value, kind, expected", [(1e20, "int32", 2 ** 31 - 1), (-1e20, "int16", -2 ** 15),
                                                   (math.nan, "uint16", 0), (math.inf, "int32", 0), (2.6, "uint8", 3),
                                                   (-3.0, "uint32", 0)])
def test_int_fields_clamp_to_their_range(value, kind, expected):
    from aerostat_ros.mavlink.telemetry import int_field

    assert int_field(value, kind) == expected


def test_float_fields_stay_packable():
    from aerostat_ros.mavlink.telemetry import FLOAT32_MAX, float_field

    assert float_field(1e300) == FLOAT32_MAX and float_field(-math.inf) == -FLOAT32_MAX
    assert math.isnan(float_field(math.nan)) and float_field(2.5) == 2.5


# --- ground-station conveniences: FTP NAK, long status texts, parameter encodings -----------------------------

def ftp_request(opcode, seq=7, target=1):
    from aerostat_ros.mavlink.ftp import FTP_HEADER, FTP_PAYLOAD

    body = FTP_HEADER.pack(seq, 0, opcode, 0, 0, 0, 0, 0) + b"@PARAM/param.pck"
    return mav.MAVLink_file_transfer_protocol_message(0, target, 1, list(body) + [0] * (FTP_PAYLOAD - len(body)))


@pytest.mark.parametrize("opcode, reply_op, error", [(4, 129, 10), (3, 129, 10), (5, 129, 4), (15, 129, 4),
                                                     (1, 129, 4), (2, 128, None), (6, 129, 7), (14, 129, 10)])
def test_ftp_requests_are_answered_at_once_so_clients_fall_back(opcode, reply_op, error):
    from aerostat_ros.mavlink.ftp import FTP_HEADER

    v, _, _ = make_vehicle()
    (ans,) = send(v, ftp_request(opcode))
    seq, _, op, size, req_op, _, _, _ = FTP_HEADER.unpack_from(bytes(ans.payload))
    assert (seq, op, req_op) == (8, reply_op, opcode)
    assert (bytes(ans.payload)[FTP_HEADER.size] if size else None) == error
    assert (ans.target_system, ans.target_component) == (255, 190)


def test_the_ftp_server_reads_its_files_in_sessions_and_refuses_the_rest():
    from aerostat_ros.mavlink import ftp

    server = ftp.FtpServer({"/a.json": bytes(range(256)) * 3})          # 768 bytes: four messages of 239 at most

    def request(opcode, session=0, offset=0, size=0, data=b""):
        body = ftp.FTP_HEADER.pack(1, session, opcode, size or len(data), 0, 0, 0, offset) + data
        msg = incoming(mav.MAVLink_file_transfer_protocol_message(0, 1, 1,
                                                                  list(body) + [0] * (ftp.FTP_PAYLOAD - len(body))))
        out = []
        for a in server.answers(msg):
            p = bytes(a.payload)
            head = ftp.FTP_HEADER.unpack_from(p)
            out.append((head, p[ftp.FTP_HEADER.size:ftp.FTP_HEADER.size + head[3]]))
        return out

    (head, data), = request(ftp.OP_OPEN_FILE_RO, data=b"a.json")
    assert head[2] == ftp.FTP_OP_ACK and struct.unpack("<I", data)[0] == 768
    session = head[1]
    burst = request(ftp.OP_BURST_READ_FILE, session, offset=0)
    assert [h[7] for h, _ in burst] == [0, 239, 478, 717] and [h[5] for h, _ in burst] == [0, 0, 0, 1]
    assert b"".join(d for _, d in burst) == bytes(range(256)) * 3
    (head, data), = request(ftp.OP_READ_FILE, session, offset=700, size=100)
    assert head[2] == ftp.FTP_OP_ACK and data == (bytes(range(256)) * 3)[700:768]
    assert request(ftp.OP_READ_FILE, session, offset=768, size=10)[0][1] == bytes([ftp.ERR_EOF])
    assert request(ftp.OP_READ_FILE, session + 1, size=10)[0][1] == bytes([ftp.ERR_INVALID_SESSION])
    for _ in range(ftp.MAX_SESSIONS - 1):
        assert request(ftp.OP_OPEN_FILE_RO, data=b"/a.json")[0][0][2] == ftp.FTP_OP_ACK
    assert request(ftp.OP_OPEN_FILE_RO, data=b"a.json")[0][1] == bytes([ftp.ERR_NO_SESSIONS])
    assert request(ftp.OP_OPEN_FILE_RO, data=b"b.json")[0][1] == bytes([ftp.ERR_FILE_NOT_FOUND])
    assert request(ftp.OP_RESET_SESSIONS)[0][0][2] == ftp.FTP_OP_ACK and server.sessions == {}
    assert request(ftp.OP_TERMINATE_SESSION, session)[0][1] == bytes([ftp.ERR_INVALID_SESSION])


def test_ftp_for_another_vehicle_or_too_short_is_counted_not_answered():
    v, _, _ = make_vehicle()
    assert send(v, ftp_request(4, target=9)) == [] and v.counters.wrong_target == 1
    short = mav.MAVLink_file_transfer_protocol_message(0, 1, 1, [0] * 251)
    assert len(send(v, short)) == 1                      # a zero header is a valid request (opcode 0: unknown)


def test_long_status_texts_go_in_chunks_a_ground_station_can_join():
    v, _, _ = make_vehicle()
    text = "SIM_RTF: " + "x" * 120
    v.status_text(text)
    v.status_text("short")
    out = [m for m in v.due() if m.get_type() == "STATUSTEXT"]
    chunks = [m for m in out if m.id != 0]
    assert len({m.id for m in chunks}) == 1 and [m.chunk_seq for m in chunks] == [0, 1, 2]
    joined = b"".join(bytes(m.text, "latin-1") if isinstance(m.text, str) else m.text for m in chunks).decode()
    assert joined == text
    assert [m.text for m in out if m.id == 0] == ["short"]
    v.status_text("y" * 100)                             # an exact multiple ends with an empty chunk
    assert [len(m.text) for m in v.due() if m.get_type() == "STATUSTEXT"] == [50, 50, 0]


@pytest.mark.parametrize("value, ptype, expected", [
    (250.0, mav.MAV_PARAM_TYPE_INT32, 250.0),                                              # C-cast
    (struct.unpack(">f", struct.pack(">i", 400))[0], mav.MAV_PARAM_TYPE_INT32, 400.0),   # bytewise
    (struct.unpack(">f", struct.pack(">xxxB", 1))[0], mav.MAV_PARAM_TYPE_UINT8, 1.0),
    (0.75, mav.MAV_PARAM_TYPE_REAL32, 0.75), (1e20, mav.MAV_PARAM_TYPE_INT32, 1e20),
])
def test_param_set_values_are_read_in_either_integer_encoding(value, ptype, expected):
    from aerostat_ros.mavlink.param_protocol import param_set_value

    assert param_set_value(value, ptype) == expected


def test_a_param_set_always_gets_a_param_value_even_for_absurd_values():
    class Store:
        def ids(self):
            return ["MAN_Z_CENTER"]

        def get(self, pid):
            return 500.0, mav.MAV_PARAM_TYPE_REAL32

        def set(self, pid, value, done):
            done(False, f"0..500, got {value:g}")

    v = Vehicle(VehicleConfig(state_source="truth"), Recorder(), Store(), clock=Clock())
    for value in (1e20, 3.4e38, math.inf, -math.inf, math.nan):
        out = send(v, mav.MAVLink_param_set_message(1, 1, b"MAN_Z_CENTER", value, mav.MAV_PARAM_TYPE_INT32))
        assert [m.param_value for m in out] == [500.0]
    assert v.counters.param_sets_rejected == 5


# --- the standard modes protocol -------------------------------------------------------------------------------

def test_available_modes_on_request_name_every_mode_and_mark_what_cannot_be_entered():
    from aerostat_ros.mavlink.modes import AVAILABLE_MODES, FLIGHT_MODES

    v, _, _ = make_vehicle()
    out = command(v, mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AVAILABLE_MODES, 0)
    ack, modes = out[0], out[1:]
    assert ack.result == mav.MAV_RESULT_ACCEPTED
    assert [m.mode_name for m in modes] == [f.name for f in FLIGHT_MODES]
    assert [m.mode_index for m in modes] == list(range(1, len(FLIGHT_MODES) + 1))
    assert all(m.number_modes == len(FLIGHT_MODES) for m in modes)
    by_name = {m.mode_name: m for m in modes}
    assert by_name["LOITER"].standard_mode == mav.MAV_STANDARD_MODE_POSITION_HOLD
    assert by_name["RTL"].standard_mode == mav.MAV_STANDARD_MODE_SAFE_RECOVERY
    assert by_name["LAND"].standard_mode == mav.MAV_STANDARD_MODE_LAND
    for m in modes:
        selectable = not m.properties & mav.MAV_MODE_PROPERTY_NOT_USER_SELECTABLE
        assert selectable == (m.custom_mode in AVAILABLE_MODES)
    (ack, one) = command(v, mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AVAILABLE_MODES, 2)
    assert one.mode_index == 2 and one.mode_name == "MANUAL"
    (ack,) = command(v, mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AVAILABLE_MODES, 99)
    assert ack.result == mav.MAV_RESULT_DENIED


def test_current_mode_streams_and_the_monitor_answers():
    v, clock, _ = make_vehicle()
    clock.t += 10.0
    current = [m for m in v.due() if m.get_type() == "CURRENT_MODE"]
    assert len(current) == 1 and current[0].custom_mode == 1
    assert current[0].standard_mode == mav.MAV_STANDARD_MODE_NON_STANDARD
    (ack, monitor) = command(v, mav.MAV_CMD_REQUEST_MESSAGE, mav.MAVLINK_MSG_ID_AVAILABLE_MODES_MONITOR)
    assert ack.result == mav.MAV_RESULT_ACCEPTED and monitor.seq == 0


def test_a_reboot_resets_the_simulation_and_other_reboot_kinds_are_unsupported():
    class Resets(Recorder):
        resets = 0

        def reset_simulation(self, done):
            Resets.resets += 1
            done(mav.MAV_RESULT_ACCEPTED, "")

    clock = Clock()
    v = Vehicle(VehicleConfig(state_source="truth"), Resets(), clock=clock)
    (ack, *_) = command(v, mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1)
    assert ack.result == mav.MAV_RESULT_ACCEPTED and Resets.resets == 1
    (ack,) = command(v, mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 0)
    assert ack.result == mav.MAV_RESULT_ACCEPTED and Resets.resets == 1
    for kind in (2, 3):
        (ack,) = command(v, mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, kind)
        assert ack.result == mav.MAV_RESULT_UNSUPPORTED


def test_a_sim_fault_is_told_once_with_its_cause_and_shows_in_heartbeat_and_sys_status():
    v, clock, _ = make_vehicle()
    v.intake.take_sim_fault("SlackCableError at t = 12 s: sling tension -3 N <= min_tension_n = 0 N (slack cable)")
    v.intake.take_sim_fault("SlackCableError at t = 12 s: sling tension -3 N <= min_tension_n = 0 N (slack cable)")
    clock.t += 10
    out = v.due()
    texts = [m for m in out if m.get_type() == "STATUSTEXT"]
    assert {m.severity for m in texts} == {mav.MAV_SEVERITY_CRITICAL}
    assert "slack cable" in "".join(m.text for m in texts) and len({m.id for m in texts}) == 1   # one text, chunked
    hb = next(m for m in out if m.get_type() == "HEARTBEAT")
    assert hb.system_status == mav.MAV_STATE_CRITICAL
    st = next(m for m in out if m.get_type() == "SYS_STATUS")
    assert not st.onboard_control_sensors_health & mav.MAV_SYS_STATUS_AHRS
    v.intake.take_sim_fault("")
    assert any("cleared" in m.text for m in v.due() if m.get_type() == "STATUSTEXT")


def test_sys_status_is_consistent_and_the_battery_unknown():
    v, clock, _ = make_vehicle()
    st = v.build(mav.MAVLINK_MSG_ID_SYS_STATUS)
    present, enabled, health = (st.onboard_control_sensors_present, st.onboard_control_sensors_enabled,
                                st.onboard_control_sensors_health)
    assert health & ~present == 0 and enabled & ~present == 0
    assert (st.voltage_battery, st.current_battery, st.battery_remaining) == (65535, -1, -1)


def test_manual_control_to_every_vehicle_is_taken_and_a_plain_mode_denial_counted():
    v, _, actions = make_vehicle()
    send(v, mav.MAVLink_manual_control_message(0, 1000, 0, 500, 0, 0))
    assert len(actions.wrenches) == 1 and v.counters.wrong_target == 0
    (ack,) = command(v, mav.MAV_CMD_DO_SET_MODE, 0, 1)             # no custom-mode flag
    assert ack.result == mav.MAV_RESULT_DENIED and v.counters.mode_changes_denied == 1


ADDRESSED = [
    lambda s, c: mav.MAVLink_command_long_message(s, c, mav.MAV_CMD_REQUEST_MESSAGE, 0,
                                                  mav.MAVLINK_MSG_ID_HEARTBEAT, 0, 0, 0, 0, 0, 0),
    lambda s, c: mav.MAVLink_param_request_list_message(s, c),
    lambda s, c: mav.MAVLink_mission_request_list_message(s, c, 0),
    lambda s, c: mav.MAVLink_file_transfer_protocol_message(0, s, c, [0] * 251),
    lambda s, c: mav.MAVLink_set_mode_message(s, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 3),
]


@pytest.mark.parametrize("make", ADDRESSED)
def test_one_addressing_rule_for_every_handler(make):
    """System 0 is every vehicle, component 0 every component; another system or component is counted and left
    alone, whatever the message."""
    v, clock, _ = make_vehicle()
    v.intake.take_pose(1.0, [0, 0, 0], [1, 0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0])
    for system, component in ((7, 0), (1, 99)):
        if system == 1 and not hasattr(make(1, 1), "target_component"):
            continue                                  # SET_MODE has no component to get wrong
        assert send(v, make(system, component)) == [] and v.counters.wrong_target >= 1
    before = v.counters.wrong_target
    for system in (0, 1):
        send(v, make(system, 0))
        send(v, make(system, mav.MAV_COMP_ID_AUTOPILOT1))
    assert v.counters.wrong_target == before
    if isinstance(make(1, 1), mav.MAVLink_set_mode_message):
        assert v.mode == 3                            # a SET_MODE to every vehicle is taken


def test_timesync_answers_on_the_vehicles_clock():
    v, clock, _ = make_vehicle()
    clock.t = 12.5
    (reply,) = send(v, mav.MAVLink_timesync_message(0, 777))
    assert (reply.tc1, reply.ts1) == (12_500_000_000, 777)
    clock.t = 13.0
    assert send(v, mav.MAVLink_timesync_message(0, 778))[0].tc1 == 13_000_000_000
    assert send(v, mav.MAVLink_timesync_message(5, 779)) == []      # an answer to someone's request: none


@pytest.mark.parametrize("cmd, params", [
    (mav.MAV_CMD_DO_SET_MODE, (mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, math.nan)),     # was mode 0: LAND
    (mav.MAV_CMD_DO_SET_MODE, (math.inf, 3)),
    (mav.MAV_CMD_COMPONENT_ARM_DISARM, (math.nan,)),                                  # was a disarm
    (mav.MAV_CMD_DO_PAUSE_CONTINUE, (math.nan,)),                                     # was a pause (HOLD)
    (mav.MAV_CMD_SET_MESSAGE_INTERVAL, (mav.MAVLINK_MSG_ID_ATTITUDE, math.nan)),
    (mav.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, (math.nan,)),
])
def test_a_nan_in_a_required_command_parameter_is_denied_and_changes_nothing(cmd, params):
    v, clock, actions = make_vehicle()
    v.intake.take_pose(1.0, [0, 0, 0], [1, 0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0])
    v.telemetry.armed = True
    assert v.set_mode(3) == mav.MAV_RESULT_ACCEPTED               # LOITER, armed
    rates = dict(v.schedule.intervals_s)
    (ack,) = [m for m in command(v, cmd, *params) if m.get_type() == "COMMAND_ACK"]
    assert ack.result == mav.MAV_RESULT_DENIED and v.counters.commands_denied == 1
    assert v.mode == 3 and v.telemetry.armed and actions.armed == [] and v.schedule.intervals_s == rates
    assert any("must be a number" in m.text for m in v.due() if m.get_type() == "STATUSTEXT")


def test_a_message_interval_is_held_to_the_stream_rate_limit():
    v, clock, _ = make_vehicle()
    attitude = mav.MAVLINK_MSG_ID_ATTITUDE
    (ack,) = command(v, mav.MAV_CMD_SET_MESSAGE_INTERVAL, attitude, 1)              # 1 us: 1 MHz
    assert ack.result == mav.MAV_RESULT_DENIED and v.schedule.intervals_s["attitude"] == pytest.approx(0.1)
    (ack,) = command(v, mav.MAV_CMD_SET_MESSAGE_INTERVAL, attitude, 9_999)          # just over 100 Hz
    assert ack.result == mav.MAV_RESULT_DENIED
    (ack,) = command(v, mav.MAV_CMD_SET_MESSAGE_INTERVAL, attitude, 10_000)         # 100 Hz: the limit
    assert ack.result == mav.MAV_RESULT_ACCEPTED and v.schedule.intervals_s["attitude"] == pytest.approx(0.01)


def test_health_is_an_error_while_the_simulator_is_faulted_or_stale():
    v, clock, _ = make_vehicle()
    v.intake.take_pose(1.0, [0, 0, 0], [1, 0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0])
    assert v.health() == ("ok", "streaming")
    v.intake.take_sim_fault("SlackCableError at t = 1 s")
    assert v.health() == ("error", "simulator fault: SlackCableError at t = 1 s")
    v.intake.take_sim_fault("")
    clock.t += 10.0
    assert v.health() == ("error", "simulator data stale")


def test_a_sim_falling_behind_and_a_stale_controller_are_told_once_with_a_health_bit():
    from aerostat_ros.mavlink.loop_health import CONTROL_BITS
    from aerostat_ros.mavlink.telemetry import TelemetryRejected

    v, _, _ = make_vehicle()
    texts = lambda: [(m.severity, m.text) for m in v.due() if m.get_type() == "STATUSTEXT"]  # noqa: E731
    status = lambda: v.build(mav.MAVLINK_MSG_ID_SYS_STATUS)                                 # noqa: E731
    assert not status().onboard_control_sensors_present & CONTROL_BITS      # no controller heard: not present
    keeping = {"falling_behind": "false", "real_time_factor_achieved": "5.0"}
    v.intake.take_loop_status("sim", keeping)
    assert texts() == []
    v.intake.take_loop_status("sim", {"falling_behind": "true", "real_time_factor_achieved": "4.5"})
    v.intake.take_loop_status("sim", {"falling_behind": "true", "real_time_factor_achieved": "4.4"})
    said = texts()
    assert len(said) == 1 and said[0][0] == mav.MAV_SEVERITY_WARNING and "4.50" in said[0][1]
    assert v.health() == ("warn", "simulator falling behind its real-time factor")
    v.intake.take_loop_status("sim", keeping)
    assert texts() == [(mav.MAV_SEVERITY_INFO, "Sim keeping pace again")] and v.health()[0] == "ok"

    v.intake.take_loop_status("controller", {"stale": "false"})
    st = status()
    assert st.onboard_control_sensors_present & CONTROL_BITS == CONTROL_BITS
    assert st.onboard_control_sensors_health & CONTROL_BITS == CONTROL_BITS
    v.intake.take_loop_status("controller", {"stale": "true"})
    assert texts() == [(mav.MAV_SEVERITY_ERROR, "Controller: odometry stale, zero thrust")]
    assert not status().onboard_control_sensors_health & CONTROL_BITS
    assert v.health() == ("warn", "controller: odometry stale, zero thrust")
    # bad values: refused, counted, the state as it was
    for node, values in (("sim", {"falling_behind": "yes"}), ("sim", {"real_time_factor_achieved": "nan"}),
                         ("controller", {"stale": "1"}), ("sim", {"real_time_factor_achieved": "-3"})):
        before = v.counters.telemetry_rejected
        with pytest.raises(TelemetryRejected):
            v.intake.take_loop_status(node, values)
        assert v.counters.telemetry_rejected == before + 1
    assert v.loop.controller_stale and not v.loop.sim_behind
    v.intake.take_loop_status("controller", {"stale": "false"})
    assert texts() == [(mav.MAV_SEVERITY_INFO, "Controller: odometry back")]
    assert status().onboard_control_sensors_health & CONTROL_BITS == CONTROL_BITS


def test_an_arm_answer_is_trusted_over_an_older_latched_sample_for_the_hold_then_the_sim_is():
    from aerostat_ros.mavlink.arming import ARMED_HOLD_S, Arming
    from aerostat_ros.mavlink.telemetry import Telemetry

    clock, telemetry = Clock(), Telemetry()
    arming = Arming(telemetry, clock)
    arming.take_sim(True)
    assert telemetry.armed                                   # no answer yet: the sim's sample is the state
    arming.answered(False)
    arming.take_sim(True)                                    # the latched sample from before the disarm
    assert not telemetry.armed
    clock.t += ARMED_HOLD_S + 0.01
    arming.take_sim(True)                                    # after the hold, the sim is believed again
    assert telemetry.armed
