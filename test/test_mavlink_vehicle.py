"""The MAVLink vehicle protocol without ROS or sockets: a fake clock, messages in, replies out.  Then the UDP
links alone, on loopback."""

import math
import select
import socket
import sys

import numpy as np
import pytest

from aerostat_ros.mavlink import mavlink2 as mav
from aerostat_ros.mavlink.links import EndpointError, Links, parse_endpoint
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
    v = Vehicle(VehicleConfig(), actions, clock=clock)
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


@pytest.mark.parametrize("params, result", [
    ((1, 1), mav.MAV_RESULT_ACCEPTED),                      # MAVProxy: Blimp MANUAL
    ((1 | 128, 1, 0), mav.MAV_RESULT_ACCEPTED),             # MAVSDK: PX4 MANUAL, armed flag set
    ((1, 6, 0), mav.MAV_RESULT_DENIED),                     # PX4 OFFBOARD
    ((1, 4, 3), mav.MAV_RESULT_DENIED),                     # PX4 AUTO/LOITER
    ((1, 2), mav.MAV_RESULT_DENIED),                        # Blimp VELOCITY
    ((1, 99), mav.MAV_RESULT_DENIED),                       # nothing at all
    ((0, 1), mav.MAV_RESULT_DENIED),                        # not a custom mode
])
def test_mode_encodings(params, result):
    v, _, _ = make_vehicle()
    acks = [m for m in command(v, mav.MAV_CMD_DO_SET_MODE, *params) if m.get_type() == "COMMAND_ACK"]
    assert acks[0].result == result
    assert v.mode == 1
    if result == mav.MAV_RESULT_DENIED:
        assert any(m.get_type() == "STATUSTEXT" for m in v.due())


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
    assert v.counters.unsigned_refused == 2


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
        sender.sendto(b"\xfd", ("127.0.0.1", port))       # the count comes with the next datagram read
        assert select.select([links.links[0].sock], [], [], 5.0)[0]
        read += len(links.receive())
        assert links.kernel_drops > 0
        assert read + links.kernel_drops == n + 1
    finally:
        sender.close()
        links.close()


def test_every_stream_and_requestable_message_has_a_builder_and_packs():
    from aerostat_ros.mavlink.vehicle import ON_REQUEST, STREAM_OF_ID

    v, _, _ = make_vehicle()
    assert set(v.builders) == set(STREAM_OF_ID) | set(ON_REQUEST)
    packer = mav.MAVLink(None, 1, 1)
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
