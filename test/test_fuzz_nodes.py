"""The fuzz harness, across processes: the running stack (sim, allocator, bridge) fed hypothesis-generated input
on every topic a node subscribes to, MAVLink frames on the bridge's port and parameter sets on every node.
After each example every node is alive; at the end, what they published is finite and within limits and their
counters add up.  `make test` runs a bounded number of examples; `make fuzz` ten times more."""

import math
import socket

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import TwistWithCovarianceStamped, Vector3Stamped, WrenchStamped
from hypothesis import given
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import Parameter
from rcl_interfaces.srv import SetParameters
from sensor_msgs.msg import FluidPressure, Imu, JointState, MagneticField, NavSatFix, Temperature
from std_msgs.msg import Bool, String

from aerostat_ros import contract
from aerostat_ros.mavlink import mavlink2 as mav
from aerostat_ros.nodes.topics import qos_of
from fuzz_strategies import fuzz_settings, mavlink_messages, numbers, odd_sizes, ros_message_of
from mavlink_helpers import GroundStation, free_udp_ports
from ros_helpers import NodeProcess, Probe, diagnostic_values, goal_result, parameter_value

SIM, ALLOC, BRIDGE = (contract.load(n) for n in ("aerostat_sim", "aerostat_allocator", "aerostat_mavlink_bridge"))
F_MAX = 100.0
GCS_SENDER = mav.MAVLink(None, 255, 190)

pytestmark = [pytest.mark.integration, pytest.mark.usefixtures("ros")]


@pytest.fixture(scope="module")
def stack(ros, tmp_path_factory, request):
    logs = tmp_path_factory.mktemp("fuzz_nodes")
    gcs_port, bridge_port = free_udp_ports(2)
    procs = [NodeProcess("aerostat_ros.nodes.sim_node", ["-p", "start_armed:=true", "-p", "real_time_factor:=5.0"],
                         logs / "sim.log"),
             NodeProcess("aerostat_ros.nodes.allocator_node", [], logs / "allocator.log"),
             NodeProcess("aerostat_ros.nodes.mavlink_bridge_node",
                         ["-p", f"endpoints:=['udpout:127.0.0.1:{gcs_port}','udpin:127.0.0.1:{bridge_port}']",
                          "-p", "state_source:=truth"],
                         logs / "bridge.log")]
    for p in procs:
        request.addfinalizer(p.stop)          # stopped by PID even when the set-up below fails
    probe = Probe("fuzz_probe")
    probe.listen(DiagnosticArray, "/diagnostics")
    probe.listen(JointState, SIM.topic("thruster_command").resolved)
    probe.listen(Odometry, SIM.topic("odom").resolved)
    probe.listen(Vector3Stamped, SIM.topic("wind").resolved)
    pubs = {"wrench": probe.node.create_publisher(WrenchStamped, ALLOC.topic("wrench_request").resolved, 10),
            "command": probe.node.create_publisher(JointState, SIM.topic("thruster_command").resolved, 10),
            "odom": probe.node.create_publisher(Odometry, SIM.topic("odom").resolved, 10),
            "thrusters": probe.node.create_publisher(JointState, SIM.topic("thruster_state").resolved, 10),
            "swing": probe.node.create_publisher(JointState, SIM.topic("nacelle_joint_states").resolved, 10),
            "sling": probe.node.create_publisher(WrenchStamped, SIM.topic("sling_wrench").resolved, 10),
            "armed": probe.node.create_publisher(Bool, SIM.topic("armed").resolved, qos_of(SIM.topic("armed"))),
            "fault": probe.node.create_publisher(String, SIM.topic("fault").resolved, qos_of(SIM.topic("fault"))),
            "wind_input": probe.node.create_publisher(Vector3Stamped, SIM.topic("wind_input").resolved, 10),
            "wind": probe.node.create_publisher(Vector3Stamped, SIM.topic("wind").resolved, 10),
            "diagnostics": probe.node.create_publisher(DiagnosticArray, "/diagnostics", 10),
            "sensor_status": probe.node.create_publisher(DiagnosticStatus, SIM.topic("sensor_status").resolved, 10)}
    for key, cls in SENSOR_TYPES.items():
        pubs[key] = probe.node.create_publisher(cls, SIM.topic(key).resolved, 10)
        probe.listen(cls, SIM.topic(key).resolved)
    gcs = GroundStation(gcs_port)
    assert gcs.wait_heartbeat(30) is not None, procs[2].output()
    assert probe.wait_for(lambda: all(p.get_subscription_count() > 0 for p in pubs.values()), 20)
    udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sent = {"wrench": 0}
    yield {"procs": procs, "probe": probe, "pubs": pubs, "gcs": gcs, "udp": udp, "port": bridge_port, "sent": sent}
    udp.close()
    gcs.close()
    probe.destroy()
    for p in reversed(procs):
        p.stop()


def all_alive(stack):
    return [p.output()[-2000:] for p in stack["procs"] if not p.alive()]


def stamp(t):
    if not math.isfinite(t) or abs(t) > 2e9:
        t = -1.0 if t < 0 else 0.0
    sec = math.floor(t)
    return Time(sec=int(sec), nanosec=min(int((t - sec) * 1e9), 999_999_999))


def wrench_msg(values, frame, t):
    m = WrenchStamped()
    m.header.frame_id, m.header.stamp = frame, stamp(t)
    m.wrench.force.x, m.wrench.force.y, m.wrench.force.z, m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z = \
        (float(v) for v in values)
    return m


FUZZ_FRAME = "fuzz"     # marks what this test published on topics the nodes also publish on


def vector_msg(values, frame, t):
    m = Vector3Stamped()
    m.header.stamp, m.header.frame_id = stamp(t), frame
    m.vector.x, m.vector.y, m.vector.z = (float(v) for v in values)
    return m


def joint_msg(names, position, effort, t):
    m = JointState()
    m.header.stamp, m.header.frame_id = stamp(t), FUZZ_FRAME
    m.name, m.position, m.effort = list(names), [float(v) for v in position], [float(v) for v in effort]
    return m


SENSOR_TYPES = {"imu": Imu, "gnss_fix": NavSatFix, "gnss_velocity": TwistWithCovarianceStamped,
                "baro_pressure": FluidPressure, "baro_temperature": Temperature, "mag_field": MagneticField}


def sensor_msgs(values, t):
    """One message of each sensor topic, its numbers from ``values`` (13 of them), as if from the sim."""
    v = [float(x) for x in values]
    imu = Imu()
    imu.linear_acceleration.x, imu.linear_acceleration.y, imu.linear_acceleration.z = v[0:3]
    imu.angular_velocity.x, imu.angular_velocity.y, imu.angular_velocity.z = v[3:6]
    fix = NavSatFix(latitude=v[6], longitude=v[7], altitude=v[8])
    fix.position_covariance[0], fix.position_covariance[4], fix.position_covariance[8] = v[9:12]
    vel = TwistWithCovarianceStamped()
    vel.twist.twist.linear.x, vel.twist.twist.linear.y, vel.twist.twist.linear.z = v[0:3]
    vel.twist.covariance[0] = v[12]
    mag = MagneticField()
    mag.magnetic_field.x, mag.magnetic_field.y, mag.magnetic_field.z = v[3:6]
    out = {"imu": imu, "gnss_fix": fix, "gnss_velocity": vel, "baro_pressure": FluidPressure(fluid_pressure=v[12]),
           "baro_temperature": Temperature(temperature=v[11]), "mag_field": mag}
    for m in out.values():
        m.header.stamp, m.header.frame_id = stamp(t), FUZZ_FRAME
    return out


def sensor_status_msg(texts):
    """An 'aerostat_sim/sensors' status for the bridge's vehicle, its values any text."""
    keys = ("gnss_satellites", "gnss_hdop", "gnss_vdop", "gnss_fault", "imu_fault")
    return DiagnosticStatus(name="aerostat_sim/sensors", hardware_id="aerostat",
                            values=[KeyValue(key=k, value=v) for k, v in zip(keys, texts)])


def odom_msg(values, t):
    m = Odometry()
    m.header.stamp, m.header.frame_id = stamp(t), FUZZ_FRAME
    p, o, lin, ang = m.pose.pose.position, m.pose.pose.orientation, m.twist.twist.linear, m.twist.twist.angular
    p.x, p.y, p.z, o.w, o.x, o.y, o.z, lin.x, lin.y, lin.z, ang.x, ang.y, ang.z = (float(v) for v in values)
    return m


joint_names = st.one_of(st.just([f"thruster_{i}" for i in range(1, 5)]),
                        st.lists(st.sampled_from(["thruster_1", "thruster_2", "thruster_3", "thruster_4", "x"]),
                                 max_size=5))
frames_ = st.sampled_from(["base_link", "base_link", "odom", ""])


@fuzz_settings(25)
@given(wrench=st.tuples(st.lists(numbers, min_size=6, max_size=6), frames_, numbers),
       command=st.tuples(joint_names, odd_sizes, odd_sizes, numbers),
       odom=st.tuples(st.lists(numbers, min_size=13, max_size=13), numbers),
       thrusters=st.tuples(odd_sizes, odd_sizes, numbers), swing=st.tuples(odd_sizes, numbers),
       sling=st.tuples(st.lists(numbers, min_size=6, max_size=6), numbers),
       status=st.tuples(st.booleans(), st.text(max_size=80)),
       wind=st.tuples(st.lists(numbers, min_size=3, max_size=3), frames_, numbers),
       sensors=st.tuples(st.lists(numbers, min_size=13, max_size=13), numbers),
       sensor_status=st.lists(st.one_of(st.text(max_size=6), numbers.map(str)), min_size=5, max_size=5),
       frames=st.lists(mavlink_messages, max_size=4))
def test_every_input_surface_under_fuzz_leaves_every_node_alive(stack, wrench, command, odom, thrusters, swing, sling,
                                                                status, wind, sensors, sensor_status, frames):
    pubs, probe = stack["pubs"], stack["probe"]
    pubs["wrench"].publish(wrench_msg(*wrench))
    stack["sent"]["wrench"] += 1
    pubs["command"].publish(joint_msg(command[0], command[1], command[2], command[3]))
    pubs["odom"].publish(odom_msg(*odom))
    pubs["thrusters"].publish(joint_msg([], thrusters[1], thrusters[0], thrusters[2]))
    pubs["swing"].publish(joint_msg([], swing[0], [], swing[1]))
    pubs["sling"].publish(wrench_msg(sling[0], "base_link", sling[1]))
    pubs["armed"].publish(Bool(data=status[0]))
    pubs["fault"].publish(String(data=status[1]))
    pubs["wind_input"].publish(vector_msg(*wind))              # to the sim
    pubs["wind"].publish(vector_msg(wind[0], FUZZ_FRAME, wind[2]))   # to the bridge, as if from the sim
    for key, msg in sensor_msgs(*sensors).items():                     # to the bridge, as if from the sim
        pubs[key].publish(msg)
    pubs["diagnostics"].publish(DiagnosticArray(status=[sensor_status_msg(sensor_status)]))   # not read for it
    pubs["sensor_status"].publish(sensor_status_msg(sensor_status))   # a second publisher there: refused
    for msg in frames:
        stack["udp"].sendto(msg.pack(GCS_SENDER), ("127.0.0.1", stack["port"]))
    probe.spin_for(0.1)         # each example sends 18 messages: the nodes take them before the next burst
    assert not all_alive(stack)


PARAM_TARGETS = {"aerostat_sim": ["real_time_factor", "publish_rate_hz", "command_timeout_s", "lockstep_steps",
                                  "max_request_age_s", "wind_speed_mps", "wind_from_deg", "wind_turbulence_level",
                                  "wind_turbulence_intensity_mps", "wind_seed", "wind_file", "wind_gust_length_m",
                                  "wind_input_timeout_s", "sensor_seed", "home_lat_deg", "imu_rate_hz",
                                  "imu_gyro_noise_density", "imu_position_m", "gnss_rate_hz", "gnss_latency_s",
                                  "gnss_satellites", "gnss_fault", "gnss_fault_duration_s", "gnss_fault_offset",
                                  "baro_noise_sigma_pa", "baro_fault", "mag_enabled", "mag_hard_iron_t"],
                 "aerostat_allocator": ["force_weight", "moment_weight", "max_rate_limit_interval_s"],
                 "aerostat_mavlink_bridge": ["manual_max_force_n", "manual_timeout_s", "manual_z_center",
                                             "rate_attitude_hz", "nav_cruise_speed_mps", "nav_wp_radius_m",
                                             "fence_enable", "fence_action", "fence_radius_m", "fs_gcs_enable",
                                             "fs_gcs_timeout_s"]}


@fuzz_settings(25)
@given(node=st.sampled_from(sorted(PARAM_TARGETS)), data=st.data(),
       value=st.one_of(numbers, st.integers(-2 ** 63, 2 ** 63 - 1), st.booleans(), st.text(max_size=4)))
def test_parameter_sets_of_any_value_are_answered_and_leave_every_node_alive(stack, node, data, value):
    name = data.draw(st.sampled_from(PARAM_TARGETS[node]))
    req = SetParameters.Request(parameters=[Parameter(name=name, value=parameter_value(value))])
    res = stack["probe"].call(SetParameters, f"/aerostat/{node}/set_parameters", req)
    assert len(res.results) == 1
    if isinstance(value, float) and not math.isfinite(value):
        assert not res.results[0].successful
    assert not all_alive(stack)


def test_after_the_fuzz_outputs_are_finite_and_counters_add_up(stack):
    probe, gcs = stack["probe"], stack["gcs"]
    assert not all_alive(stack)
    commands = [c for _, c in probe.messages[SIM.topic("thruster_command").resolved] if c.header.frame_id != FUZZ_FRAME]
    assert commands                                               # the allocator's answers to the fuzzed requests
    for cmd in commands:
        assert np.all(np.isfinite(cmd.effort)) and np.all(np.isfinite(cmd.position))
        assert all(0.0 <= f <= F_MAX for f in cmd.effort)
    sim_odom = [m for _, m in probe.messages[SIM.topic("odom").resolved] if m.header.frame_id != FUZZ_FRAME]
    for odom in sim_odom[-20:]:
        p = odom.pose.pose.position
        assert all(math.isfinite(v) for v in (p.x, p.y, p.z))
    for key in SENSOR_TYPES:                                      # the sim's sensors: never a non-finite value
        readings = [m for _, m in probe.messages[SIM.topic(key).resolved] if m.header.frame_id != FUZZ_FRAME]
        for m in readings:
            numbers_of = [getattr(m, f) for f in ("latitude", "longitude", "altitude", "fluid_pressure", "temperature")
                          if hasattr(m, f)]
            for part in ("linear_acceleration", "angular_velocity", "magnetic_field"):
                if hasattr(m, part):
                    vec = getattr(m, part)
                    numbers_of += [vec.x, vec.y, vec.z]
            assert all(math.isfinite(x) for x in numbers_of), (key, m)
    sim_wind = [m for _, m in probe.messages[SIM.topic("wind").resolved] if m.header.frame_id != FUZZ_FRAME]
    assert sim_wind
    for w in sim_wind:
        assert all(math.isfinite(v) and abs(v) <= 200.0 for v in (w.vector.x, w.vector.y, w.vector.z))
    assert probe.wait_for(lambda: diagnostic_values(probe, "aerostat_allocator").get("requests_accepted") is not None,
                          5)

    def allocator_counts_add_up():
        v = diagnostic_values(probe, "aerostat_allocator")
        return int(v.get("requests_accepted", 0)) + int(v.get("requests_rejected", 0)) >= stack["sent"]["wrench"]

    assert probe.wait_for(allocator_counts_add_up, 5), diagnostic_values(probe, "aerostat_allocator")
    gcs.drain()
    for _ in range(20):
        m = gcs.wait("GLOBAL_POSITION_INT", 2)
        assert m is not None
    hb = gcs.wait_heartbeat(5)
    assert hb is not None


# --- the standard simulator interface (simulation_interfaces), on a sim of its own -------------------------------
STANDARD = sorted(k for k, s in SIM.services.items() if s.type.startswith("simulation_interfaces/"))
STANDARD_NS = "/fuzz_standard"
# strings that reach past the first checks (names that exist, models that load, frames that are known), and any text
standard_strings = st.one_of(st.sampled_from(["", "fuzz_standard", "b1", "world", "map", "preset://demo_15m",
                                              "preset://nope", "file:///nope.yaml", "file:///etc/hosts.yaml",
                                              "sling_length_m: 2.0", "sling_length_m: .nan", "^b", "([",
                                              "/fuzz_standard", "x" * 300]),
                             st.text(max_size=12))
RESULT_CODES = set(range(0, 5)) | set(range(101, 110)) | {150}


@pytest.fixture(scope="module")
def standard_sim(ros, tmp_path_factory, request):
    logs = tmp_path_factory.mktemp("fuzz_standard")
    proc = NodeProcess("aerostat_ros.nodes.sim_node", ["-r", f"__ns:={STANDARD_NS}", "-p", "command_timeout_s:=1000.0"],
                       logs / "sim.log")
    request.addfinalizer(proc.stop)
    probe = Probe("fuzz_standard_probe")
    request.addfinalizer(probe.destroy)
    probe.listen(Odometry, f"{STANDARD_NS}/odom")
    probe.listen(DiagnosticArray, "/diagnostics")
    assert probe.wait_for(lambda: probe.last(f"{STANDARD_NS}/odom") is not None, 60), proc.output()
    return {"proc": proc, "probe": probe}


@fuzz_settings(60)
@given(key=st.sampled_from(STANDARD + ["simulate_steps"]), data=st.data())
def test_standard_simulator_requests_of_any_value_are_answered_and_leave_the_sim_alive(standard_sim, key, data):
    from simulation_interfaces.msg import SimulationState

    probe, proc = standard_sim["probe"], standard_sim["proc"]
    if key == "simulate_steps":
        goal_class = SIM.actions[key].srv_class
        goal = data.draw(ros_message_of(goal_class.Goal))
        status = send_and_cancel(probe, goal_class, f"{STANDARD_NS}/{SIM.actions[key].name}", goal)
        assert status in (4, 5, 6), status                   # SUCCEEDED, CANCELED or ABORTED: answered
    else:
        cls = SIM.services[key].srv_class
        req = data.draw(ros_message_of(cls.Request, standard_strings))
        if key == "set_simulation_state" and req.state.state == SimulationState.STATE_QUITTING:
            req.state.state = SimulationState.STATE_PAUSED        # the one request that is meant to end the sim
        res = probe.call(cls, contract.resolve(SIM.services[key].name, STANDARD_NS), req, timeout=60)
        if key != "get_simulator_features":
            assert res.result.result in RESULT_CODES, res
            assert res.result.result == 1 or res.result.error_message, res
    assert proc.alive(), proc.output()[-2000:]


def send_and_cancel(probe, goal_class, name, goal):
    """Send a SimulateSteps goal, cancel it at once, and return its final status."""
    from rclpy.action import ActionClient

    client = ActionClient(probe.node, goal_class, name)
    try:
        assert client.wait_for_server(timeout_sec=10)
        sent = client.send_goal_async(goal)
        assert probe.wait_for(sent.done, 10) and sent.result().accepted
        sent.result().cancel_goal_async()
        return goal_result(probe, sent.result(), 60).status
    finally:
        client.destroy()


def test_after_the_standard_fuzz_the_states_are_finite_and_the_refusals_counted(standard_sim):
    from simulation_interfaces.srv import GetEntitiesStates

    probe = standard_sim["probe"]
    res = probe.call(GetEntitiesStates, f"{STANDARD_NS}/get_entities_states", GetEntitiesStates.Request())
    assert res.result.result == 1 and res.states
    for s in res.states:
        p, v = s.pose.position, s.twist.linear
        assert all(math.isfinite(x) for x in (p.x, p.y, p.z, v.x, v.y, v.z)), s
    n = len(probe.messages[f"{STANDARD_NS}/odom"])
    assert probe.wait_for(lambda: len(probe.messages[f"{STANDARD_NS}/odom"]) > n, 10)    # still publishing
    for _, odom in probe.messages[f"{STANDARD_NS}/odom"][-20:]:
        q = odom.pose.pose.position
        assert all(math.isfinite(x) for x in (q.x, q.y, q.z))
    assert probe.wait_for(lambda: int(diagnostic_values(probe, "aerostat_sim").get("standard_requests_refused", 0)) > 0,
                          10)
