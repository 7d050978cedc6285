"""aerostat_viewer: a WebSocket client speaking foxglove.sdk.v1 connects to the live server, subscribes, and
decodes (protobuf, from the schemas the server advertises) SceneUpdate and FrameTransforms whose poses match the
sim's odometry (the viewer reads them from /tf) and which carry the mounts of /tf_static; the RViz MarkerArray in
odom has the hull's real size at the odometry's position."""

import asyncio
import base64
import json
import re
import struct
import time

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

from aerostat_ros import contract
from aerostat_ros.model.params import preset
from ros_helpers import NodeProcess, Probe

SIM = contract.load("aerostat_sim")
pytestmark = [pytest.mark.integration, pytest.mark.usefixtures("ros")]


def decoder(schema_name, schema_b64):
    """The protobuf message class of a channel, from the FileDescriptorSet the server advertised."""
    from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

    fds = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(schema_b64))
    pool = descriptor_pool.DescriptorPool()
    for f in fds.file:
        pool.Add(f)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema_name))


class ros2_decoder:
    """A CDR channel's messages as the ROS 2 type its ros2msg schema names (as a ROS-aware client decodes them)."""

    def __init__(self, channel):
        from rclpy.serialization import deserialize_message

        assert channel["schemaEncoding"] == "ros2msg" and channel["encoding"] == "cdr", channel
        self.channel = channel
        self.cls = contract.message_class(channel["schemaName"])
        self.FromString = lambda data: deserialize_message(data, self.cls)


async def foxglove_messages(port, topics, want, timeout_s=20.0):
    """{topic: [decoded message]} until each topic has ``want`` messages."""
    import websockets

    got = {t: [] for t in topics}
    async with websockets.connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"]) as ws:
        channels, subs, classes = {}, {}, {}
        end = time.monotonic() + timeout_s
        while time.monotonic() < end and not all(len(v) >= want for v in got.values()):
            raw = await asyncio.wait_for(ws.recv(), timeout=max(0.1, end - time.monotonic()))
            if isinstance(raw, str):
                msg = json.loads(raw)
                if msg.get("op") == "advertise":
                    for ch in msg["channels"]:
                        channels[ch["topic"]] = ch
                    new = [{"id": len(subs) + k + 1, "channelId": channels[t]["id"]}
                           for k, t in enumerate(t for t in topics if t in channels and t not in subs.values())]
                    for s in new:
                        ch = next(c for c in channels.values() if c["id"] == s["channelId"])
                        subs[s["id"]] = ch["topic"]
                        classes[s["id"]] = (decoder(ch["schemaName"], ch["schema"]) if ch["encoding"] == "protobuf"
                                            else ros2_decoder(ch))
                    if new:
                        await ws.send(json.dumps({"op": "subscribe", "subscriptions": new}))
                continue
            opcode, sub_id, log_time = struct.unpack_from("<BIQ", raw)
            if opcode == 1 and sub_id in subs:
                got[subs[sub_id]].append((log_time, classes[sub_id].FromString(raw[13:])))
    return got, channels


@pytest.fixture(scope="module")
def view(ros, tmp_path_factory, request):
    d = tmp_path_factory.mktemp("viewer")
    sim = NodeProcess("aerostat_ros.nodes.sim_node", ["-p", "lockstep:=true", "-p", "lockstep_steps:=200", "-p",
                                                      "start_armed:=true", "-p", "command_timeout_s:=1000.0"],
                      d / "sim.log")
    viewer = NodeProcess("aerostat_ros.nodes.viewer_node", ["-p", "foxglove_port:=0", "-p", "view_rate_hz:=20.0"],
                         d / "viewer.log")
    request.addfinalizer(sim.stop)
    request.addfinalizer(viewer.stop)
    probe = Probe("viewer_probe")
    odom = SIM.topic("odom").resolved
    probe.listen(Odometry, odom)
    probe.listen(MarkerArray, "/aerostat/markers")
    cmd = probe.node.create_publisher(JointState, SIM.topic("thruster_command").resolved, 10)
    assert probe.wait_for(lambda: cmd.get_subscription_count() >= 1 and probe.node.count_subscribers(odom) >= 2, 30)
    cmd.publish(JointState(name=list(SIM.topic("thruster_command").joints), position=[0.0, -1.5708, 0.0, 1.5708],
                           effort=[0.0, 40.0, 0.0, 40.0]))
    probe.spin_for(0.5)
    for _ in range(30):                                   # 30 s of sim time: it has moved
        assert probe.call(Trigger, SIM.service("step").resolved, Trigger.Request()).success
    assert probe.wait_for(lambda: probe.last(odom) is not None and probe.last(odom).header.stamp.sec >= 30, 10)
    found = None
    end = time.monotonic() + 20
    while found is None and time.monotonic() < end:
        found = re.search(r"foxglove server on 127\.0\.0\.1:(\d+)", viewer.output())
        probe.spin_for(0.2)
    assert found, viewer.output()
    yield int(found.group(1)), probe, probe.last(odom), viewer
    probe.destroy()


def test_foxglove_scene_and_transforms_match_the_odometry(view):
    port, probe, odom, viewer = view
    ns = "/aerostat"
    got, _ = asyncio.run(foxglove_messages(port, [f"{ns}/scene", f"{ns}/transforms", f"{ns}/location"], 2))
    _, tfs = got[f"{ns}/transforms"][-1]
    body = next(t for t in tfs.transforms if t.child_frame_id == "base_link")
    p, o = odom.pose.pose.position, odom.pose.pose.orientation
    assert body.parent_frame_id == "odom"
    np.testing.assert_allclose([body.translation.x, body.translation.y, body.translation.z], [p.x, p.y, p.z],
                               atol=1e-9)
    np.testing.assert_allclose([body.rotation.w, body.rotation.x, body.rotation.y, body.rotation.z],
                               [o.w, o.x, o.y, o.z], atol=1e-9)
    assert p.y > 1.0                                      # it flew north (ENU y): the poses are not the rest pose
    nacelle = next(t for t in tfs.transforms if t.child_frame_id == "nacelle")
    assert nacelle.parent_frame_id == "base_link" and nacelle.translation.z < -3.0
    mounts = {t.child_frame_id: t for t in tfs.transforms if t.parent_frame_id == "base_link"}
    assert {"thruster_1", "thruster_4", "imu_link", "gnss_link"} <= set(mounts)          # /tf_static, forwarded
    assert mounts["thruster_1"].translation.x == pytest.approx(preset("demo_15m").derived.thruster_arm_m)
    _, scene = got[f"{ns}/scene"][-1]
    by_id = {e.id: e for e in scene.entities}
    params = preset("demo_15m")
    hull = by_id["hull"].spheres[0].size
    assert (hull.x, hull.y, hull.z) == pytest.approx((2 * params.hull_semi_axis_a_m, 2 * params.hull_semi_axis_a_m,
                                                      2 * params.hull_semi_axis_c_m))
    assert by_id["hull"].frame_id == "base_link" and len(by_id["thruster_2"].arrows) == 1
    assert by_id["thruster_2"].arrows[0].shaft_length > 1.0          # 40 N along its tilt
    _, fix = got[f"{ns}/location"][-1]
    assert fix.latitude > 31.025 and abs(fix.altitude) < 10.0    # north of home: a larger latitude; at the model's
    # altitude (sea level)


def test_rviz_markers_in_odom_have_the_hull_at_the_odometry(view):
    port, probe, odom, viewer = view
    assert probe.wait_for(lambda: probe.last("/aerostat/markers") is not None, 10)
    markers = {m.ns: m for m in probe.last("/aerostat/markers").markers}
    hull = markers["hull"]
    assert hull.header.frame_id == "odom"
    p = odom.pose.pose.position
    np.testing.assert_allclose([hull.pose.position.x, hull.pose.position.y, hull.pose.position.z], [p.x, p.y, p.z],
                               atol=1e-9)
    assert (hull.scale.x, hull.scale.z) == pytest.approx((15.0, 6.0))
    assert {"nacelle", "sling", "thruster_1", "thruster_4", "wind"} <= set(markers)
    assert len(markers["sling"].points) == 2 and markers["sling"].points[1].z < p.z - 3.0
    assert viewer.alive()


def test_bad_input_leaves_the_viewer_alive_and_its_markers_finite(ros, tmp_path):
    """The viewer fed by this test in place of the sim: NaN, inf and huge transforms on /tf (pose, sling,
    rotation), wrong-sized thruster states, a non-finite wind: nothing it publishes is non-finite, and it keeps
    running."""
    import math

    from geometry_msgs.msg import Vector3Stamped

    viewer = NodeProcess("aerostat_ros.nodes.viewer_node", ["-p", "foxglove:=false"], tmp_path / "viewer.log")
    probe = Probe("viewer_bad_probe")
    try:
        probe.listen(MarkerArray, "/aerostat/markers")
        from tf2_msgs.msg import TFMessage
        pubs = {"tf": probe.node.create_publisher(TFMessage, SIM.topic("tf").resolved, 10),
                "thrusters": probe.node.create_publisher(JointState, SIM.topic("thruster_state").resolved, 10),
                "wind": probe.node.create_publisher(Vector3Stamped, SIM.topic("wind").resolved, 10)}
        assert probe.wait_for(lambda: all(p.get_subscription_count() > 0 for p in pubs.values()), 30), viewer.output()

        def tf(x, nacelle_z=-4.0, qw=1.0):
            """/tf as the sim sends it: odom -> base_link at (x, 0, 0), base_link -> nacelle below."""
            from geometry_msgs.msg import TransformStamped
            body, nacelle = TransformStamped(), TransformStamped()
            body.header.frame_id, body.child_frame_id = "odom", "base_link"
            body.transform.translation.x, body.transform.rotation.w = x, qw
            nacelle.header.frame_id, nacelle.child_frame_id = "base_link", "nacelle"
            nacelle.transform.translation.z, nacelle.transform.rotation.w = nacelle_z, 1.0
            return TFMessage(transforms=[body, nacelle])
        pubs["tf"].publish(tf(5.0))
        assert probe.wait_for(lambda: probe.last("/aerostat/markers") is not None, 10)
        for bad in (math.nan, math.inf, -1e300):
            pubs["tf"].publish(tf(bad))
            pubs["tf"].publish(tf(1.0, nacelle_z=bad))
            pubs["tf"].publish(tf(1.0, qw=bad))
            probe.spin_for(0.2)
        pubs["thrusters"].publish(JointState(effort=[1.0, 2.0], position=[0.0]))
        pubs["thrusters"].publish(JointState(effort=[math.nan] * 4, position=[0.0] * 4))
        probe.spin_for(0.3)
        pubs["thrusters"].publish(JointState(effort=[10.0] * 4, position=[0.0] * 4))     # good again: it draws
        w = Vector3Stamped()
        w.vector.x = math.inf
        pubs["wind"].publish(w)
        pubs["tf"].publish(tf(7.0))
        probe.messages["/aerostat/markers"].clear()
        assert probe.wait_for(lambda: probe.last("/aerostat/markers") is not None, 5)
        probe.spin_for(0.5)
        last = {m.ns: m for m in probe.last("/aerostat/markers").markers}
        assert last["hull"].pose.position.x == 7.0 and "wind" not in last      # drawn, without the bad wind
        for _, arr in probe.messages["/aerostat/markers"]:
            for m in arr.markers:
                values = [m.pose.position.x, m.pose.position.y, m.pose.position.z, m.scale.x, m.scale.y, m.scale.z]
                values += [v for p in m.points for v in (p.x, p.y, p.z)]
                assert all(math.isfinite(v) for v in values), (m.ns, values)
        assert viewer.alive() and "Traceback" not in viewer.output()
    finally:
        probe.destroy()
        viewer.stop()


def test_the_contracts_topics_go_to_foxglove_as_their_ros2_types(view):
    """The forwarded topics are advertised with their ros2msg schemas (the full definitions the recorder writes)
    and CDR messages, and decode as the ROS messages the sim published."""
    import threading

    from aerostat_ros.recording.msgdefs import full_definition

    port, probe, _, viewer = view
    names = {key: SIM.topic(key).resolved for key in ("odom", "sling_wrench", "thruster_state", "diagnostics")}
    result = {}
    client = threading.Thread(target=lambda: result.update(got=asyncio.run(
        foxglove_messages(port, list(names.values()), 2, timeout_s=30.0))))
    client.start()
    end = time.monotonic() + 30
    while client.is_alive() and time.monotonic() < end:         # new frames for the subscribed client
        probe.call(Trigger, SIM.service("step").resolved, Trigger.Request())
        probe.spin_for(0.3)
    client.join(5)
    got, channels = result["got"]
    for key, name in names.items():
        ch = channels[name]
        assert ch["schemaName"] == SIM.topic(key).type and ch["schemaEncoding"] == "ros2msg", ch
        assert ch["schema"] == full_definition(SIM.topic(key).type)
        assert len(got[name]) >= 2, (name, viewer.output()[-2000:])
    log_time, odom = got[names["odom"]][-1]
    assert isinstance(odom, Odometry) and odom.header.frame_id == "odom"
    assert log_time == odom.header.stamp.sec * 10 ** 9 + odom.header.stamp.nanosec      # sim time
    assert odom.pose.pose.position.y > 1.0 and len(got[names["thruster_state"]][-1][1].effort) == 4
