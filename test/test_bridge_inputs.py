"""The MAVLink bridge against bad ROS input (issue: one bad message killed it, and the stack with it).

A bridge alone, fed by this test in place of the sim: after a good sample, every bad one (NaN effort, NaN
velocity, a negative stamp, 1e9 m up, wrong sizes, inf, huge values) is refused, counted in /diagnostics and
logged, the bridge keeps streaming, and the ground station keeps seeing the last good state."""

import math

import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from aerostat_ros import contract
from aerostat_ros.mavlink import mavlink2 as mav  # noqa: F401 - MAVLink 2 before pymavlink loads
from mavlink_helpers import GroundStation, free_udp_ports
from ros_helpers import NodeProcess, Probe, diagnostic_values

BRIDGE = contract.load("aerostat_mavlink_bridge")
TOPIC = {k: t.resolved for k, t in BRIDGE.topics.items()}
GOOD_UP_M = 100.0

pytestmark = [pytest.mark.integration, pytest.mark.usefixtures("ros")]


@pytest.fixture(scope="module")
def lone_bridge(ros, tmp_path_factory, request):
    log = tmp_path_factory.mktemp("bridge_inputs") / "bridge.log"
    (port,) = free_udp_ports(1)
    bridge = NodeProcess("aerostat_ros.nodes.mavlink_bridge_node",
                         ["-p", f"endpoints:=['udpout:127.0.0.1:{port}']", "-p", "state_source:=truth"], log)
    request.addfinalizer(bridge.stop)          # stopped by PID even when the set-up below fails
    probe = Probe("bridge_inputs_probe")
    probe.listen(DiagnosticArray, "/diagnostics")
    pubs = {key: probe.node.create_publisher(cls, TOPIC[key], 10)
            for key, cls in (("odom", Odometry), ("thruster_state", JointState),
                             ("nacelle_joint_states", JointState), ("sling_wrench", WrenchStamped),
                             ("wind", Vector3Stamped))}
    gcs = GroundStation(port)
    assert gcs.wait_heartbeat(30) is not None, bridge.output()
    assert probe.wait_for(lambda: all(p.get_subscription_count() > 0 for p in pubs.values()), 20)
    yield bridge, probe, pubs, gcs
    gcs.close()
    probe.destroy()
    bridge.stop()


def stamp(t_s):
    sec = math.floor(t_s)
    return Time(sec=int(sec), nanosec=int(round((t_s - sec) * 1e9)))


def odometry(t_s=10.0, up_m=GOOD_UP_M, vx=1.0, qw=1.0):
    m = Odometry()
    m.header.stamp = stamp(t_s)
    m.header.frame_id = "odom"
    m.pose.pose.position.z = up_m
    m.pose.pose.orientation.w = qw
    m.twist.twist.linear.x = vx
    return m


def joints(effort, position, t_s=10.0):
    m = JointState()
    m.header.stamp = stamp(t_s)
    m.effort, m.position = list(effort), list(position)
    return m


def rejected(probe, key):
    return int(diagnostic_values(probe, "aerostat_mavlink_bridge").get(f"rejected_{key}", 0))


BAD_ODOMETRY = [odometry(vx=math.nan), odometry(vx=math.inf), odometry(up_m=1e9), odometry(up_m=-1e300),
                odometry(t_s=-5.0), odometry(qw=0.0), odometry(vx=1e6)]
BAD_THRUSTERS = [joints([math.nan] * 4, [0.0] * 4), joints([1.0] * 4, [math.inf] * 4), joints([1.0] * 3, [0.0] * 4),
                 joints([1e300] * 4, [0.0] * 4), joints([], []), joints([1.0] * 4, [0.0] * 4, t_s=-1.0)]
BAD_SWING = [joints([], [math.nan, 0.0]), joints([], [0.0]), joints([], [10.0, 0.0])]


def wind(east, north, up, t_s=10.0):
    m = Vector3Stamped()
    m.header.stamp = stamp(t_s)
    m.header.frame_id = "odom"
    m.vector.x, m.vector.y, m.vector.z = east, north, up
    return m


BAD_WIND = [wind(math.nan, 0.0, 0.0), wind(0.0, math.inf, 0.0), wind(0.0, 0.0, 1e6), wind(1.0, 1.0, 0.0, t_s=-2.0)]


def bad_sling():
    m = WrenchStamped()
    m.header.stamp = stamp(10.0)
    m.wrench.force.z = math.inf
    return m


def test_bad_ros_input_is_refused_counted_and_the_last_good_state_streams_on(lone_bridge):
    bridge, probe, pubs, gcs = lone_bridge
    pubs["odom"].publish(odometry())
    pubs["thruster_state"].publish(joints([10.0, 20.0, 30.0, 40.0], [0.0] * 4))
    pubs["wind"].publish(wind(3.0, 0.0, 0.0))           # air moving east: from 270 deg
    good = gcs.wait("GLOBAL_POSITION_INT", 10, lambda m: m.relative_alt == int(GOOD_UP_M * 1000))
    assert good is not None, bridge.output()
    assert gcs.wait("WIND_COV", 10, lambda m: m.wind_y == pytest.approx(3.0)) is not None

    for m in BAD_ODOMETRY:
        pubs["odom"].publish(m)
    for m in BAD_THRUSTERS:
        pubs["thruster_state"].publish(m)
    for m in BAD_SWING:
        pubs["nacelle_joint_states"].publish(m)
    pubs["sling_wrench"].publish(bad_sling())
    for m in BAD_WIND:
        pubs["wind"].publish(m)

    def all_counted():
        return (rejected(probe, "odom") == len(BAD_ODOMETRY) and rejected(probe, "thruster_state") == len(BAD_THRUSTERS)
                and rejected(probe, "nacelle_joint_states") == len(BAD_SWING) and rejected(probe, "sling_wrench") == 1
                and rejected(probe, "wind") == len(BAD_WIND))

    assert probe.wait_for(all_counted, 15), diagnostic_values(probe, "aerostat_mavlink_bridge")
    assert bridge.alive()
    gcs.drain()
    pos = gcs.wait("GLOBAL_POSITION_INT", 5)
    hud = gcs.wait("VFR_HUD", 5)
    assert pos.relative_alt == int(GOOD_UP_M * 1000) and pos.vy == 100    # the last good odometry (FLU x = east)
    assert hud.throttle == round(100 * 100.0 / (4 * 100.0))                      # the last good thrusts
    cov, ardu = gcs.wait("WIND_COV", 5), gcs.wait("WIND", 5)
    assert (cov.wind_x, cov.wind_y, cov.wind_z) == pytest.approx((0.0, 3.0, 0.0))  # the last good wind
    assert (ardu.direction, ardu.speed) == pytest.approx((270.0, 3.0))
    assert gcs.wait("HEARTBEAT", 5) is not None
    values = diagnostic_values(probe, "aerostat_mavlink_bridge")
    assert int(values["telemetry_rejected"]) == (len(BAD_ODOMETRY) + len(BAD_THRUSTERS) + len(BAD_SWING) + 1
                                                 + len(BAD_WIND))
    assert "refused" in bridge.output() and "Traceback" not in bridge.output()


GOOD_STATUS = {"aligned": "true", "attitude_ok": "true", "velocity_ok": "true", "horizontal_position_ok": "true",
               "vertical_position_ok": "true", "position_ok": "true", "gnss_fresh": "true", "gnss_glitching": "false",
               "horizontal_sigma_m": "1.3", "vertical_sigma_m": "0.4", "velocity_sigma_mps": "0.05",
               "attitude_sigma_rad": "0.01", "velocity_test_ratio": "0.2", "horizontal_position_test_ratio": "0.3",
               "vertical_position_test_ratio": "0.1", "heading_test_ratio": "0.1"}
BAD_STATUS = [{**GOOD_STATUS, "position_ok": "maybe"}, {**GOOD_STATUS, "horizontal_sigma_m": "nan"},
              {**GOOD_STATUS, "vertical_sigma_m": "-3"}, {**GOOD_STATUS, "velocity_test_ratio": "1e300"},
              {k: v for k, v in GOOD_STATUS.items() if k != "aligned"}]


def estimator_status(values, vehicle="aerostat"):
    from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

    return DiagnosticStatus(name="aerostat_estimator", hardware_id=vehicle,
                            values=[KeyValue(key=k, value=v) for k, v in values.items()])


def test_on_the_estimate_bad_estimates_and_statuses_are_refused_and_counted(tmp_path):
    """A bridge flying on the estimate: odometry with no state is counted and not taken, a non-finite one refused;
    an estimator status with a bad value is refused and counted, and the ground station keeps the last good
    EKF flags.  Only the estimator's own topic counts: a status on /diagnostics is not read, one on
    estimator/status from a second publisher is refused, and one that says aligned while every estimate holds no
    state is refused (issue 38 item 6)."""
    from diagnostic_msgs.msg import DiagnosticStatus
    from rclpy.node import Node

    (port,) = free_udp_ports(1)
    bridge = NodeProcess("aerostat_ros.nodes.mavlink_bridge_node", ["-p", f"endpoints:=['udpout:127.0.0.1:{port}']"],
                         tmp_path / "bridge.log")
    probe = Probe("bridge_estimate_probe")
    estimator = Node("aerostat_estimator")           # this test plays the estimator, under its name
    intruder = Node("intruder")
    gcs = GroundStation(port)

    def bridge_values():
        """This bridge's latest status (the module's lone bridge publishes one by the same name: told by links)."""
        mine = f"udpout:127.0.0.1:{port}"
        for _, msg in reversed(probe.messages.get("/diagnostics", [])):
            for st in msg.status:
                values = {kv.key: kv.value for kv in st.values}
                if st.name == "aerostat_mavlink_bridge" and values.get("links") == mine:
                    return values
        return {}
    try:
        probe.listen(DiagnosticArray, "/diagnostics")
        est = estimator.create_publisher(Odometry, TOPIC["odom_estimate"], 10)
        status = estimator.create_publisher(DiagnosticStatus, TOPIC["estimator_status"], 10)
        diag = probe.node.create_publisher(DiagnosticArray, "/diagnostics", 10)
        assert gcs.wait_heartbeat(30) is not None, bridge.output()
        assert probe.wait_for(lambda: est.get_subscription_count() > 0 and status.get_subscription_count() > 0
                              and diag.get_subscription_count() > 1, 20)
        no_state = odometry()
        no_state.pose.covariance[0] = -1.0
        for _ in range(3):
            est.publish(no_state)
        est.publish(odometry(vx=math.nan))
        est.publish(odometry())
        status.publish(estimator_status(GOOD_STATUS))
        ekf = gcs.wait("EKF_STATUS_REPORT", 10, lambda m: m.flags & mav.EKF_POS_HORIZ_ABS)
        assert ekf is not None, bridge.output()
        assert gcs.wait("GLOBAL_POSITION_INT", 5, lambda m: m.relative_alt == int(GOOD_UP_M * 1000)) is not None
        for values in BAD_STATUS:
            status.publish(estimator_status(values))
        # a forged status on /diagnostics, the aggregation topic anyone publishes to: not read at all
        diag.publish(DiagnosticArray(status=[estimator_status({**GOOD_STATUS, "position_ok": "false"})]))

        def counted():
            v = bridge_values()
            return (v.get("odometry_without_state") == "3" and v.get("rejected_odom_estimate") == "1"
                    and v.get("rejected_estimator_status") == str(len(BAD_STATUS)))

        assert probe.wait_for(counted, 15), bridge_values()
        gcs.drain()
        kept = gcs.wait("EKF_STATUS_REPORT", 5)
        assert kept.flags & mav.EKF_POS_HORIZ_ABS and kept.pos_horiz_variance == pytest.approx(0.3)
        # a second publisher on the estimator's own topic: nothing on it is taken while it is there
        forged = intruder.create_publisher(DiagnosticStatus, TOPIC["estimator_status"], 10)
        assert probe.wait_for(lambda: forged.get_subscription_count() > 0, 20)
        probe.spin_for(1.1)                               # past the log's throttle: the refusal below is logged
        forged.publish(estimator_status({**GOOD_STATUS, "position_ok": "false"}))
        assert probe.wait_for(lambda: bridge_values().get("rejected_estimator_status") == str(len(BAD_STATUS) + 1),
                              15), bridge_values()
        assert "publishers other than aerostat_estimator: /intruder" in bridge.output()
        intruder.destroy_publisher(forged)
        assert probe.wait_for(lambda: status.get_subscription_count() > 0 and not any(
            i.node_name == "intruder" for i in probe.node.get_publishers_info_by_topic(TOPIC["estimator_status"])), 20)
        # estimates with no state for over a second, then a status that says aligned: not the estimator's
        for _ in range(8):
            est.publish(no_state)
            probe.spin_for(0.2)
        probe.spin_for(0.5)                               # past the log's throttle
        status.publish(estimator_status(GOOD_STATUS))
        assert probe.wait_for(lambda: bridge_values().get("rejected_estimator_status") == str(len(BAD_STATUS) + 2),
                              15), bridge_values()
        assert "says aligned, but every estimate of the last 1 s held no state" in bridge.output()
        # the failing case: with a state-bearing estimate beside it, the same status is taken
        est.publish(odometry())
        probe.spin_for(0.3)
        status.publish(estimator_status(GOOD_STATUS))
        gcs.drain()
        assert gcs.wait("EKF_STATUS_REPORT", 10, lambda m: m.flags & mav.EKF_POS_HORIZ_ABS) is not None
        assert bridge_values().get("rejected_estimator_status") == str(len(BAD_STATUS) + 2)
        assert bridge.alive() and "Traceback" not in bridge.output()
    finally:
        gcs.close()
        intruder.destroy_node()
        estimator.destroy_node()
        probe.destroy()
        bridge.stop()
