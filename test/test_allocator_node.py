"""aerostat_allocator across processes: requests to commands like the library, rejections, saturation and
failures in /diagnostics, and end to end with the sim: the hull accelerates as the model predicts for the
allocated wrench."""

import math

import numpy as np
import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from aerostat_ros import contract, frames
from aerostat_ros.model.allocation import ConstrainedAllocator
from aerostat_ros.model.dynamics import Model
from aerostat_ros.model.params import load_params, preset
from aerostat_ros.model.state import RATES, VELOCITY, zero_state
from aerostat_ros.model.thrusters import thrust_matrix
from ros_helpers import Probe, diagnostic_level, diagnostic_values

A = contract.load("aerostat_allocator")
SIM = contract.load("aerostat_sim")
T = {k: t.resolved for k, t in A.topics.items()}
ALLOCATOR = "aerostat_ros.nodes.allocator_node"
REQUEST_FLU = ([20.0, -10.0, 15.0], [5.0, -8.0, 30.0])
DEMO = preset("demo_15m")                     # the allocator node's default parameters
ARM_M = DEMO.derived.thruster_arm_m
F_MAX_N = DEMO.thrust_max_n


pytestmark = [pytest.mark.integration, pytest.mark.usefixtures("ros")]     # rclpy for this module (conftest)


@pytest.fixture
def probe():
    p = Probe()
    p.listen(JointState, T["thruster_command"])
    p.listen(WrenchStamped, T["achieved"])
    p.listen(DiagnosticArray, T["diagnostics"])
    p.listen(Odometry, SIM.topic("odom").resolved)
    p.listen(WrenchStamped, SIM.topic("thrust_wrench").resolved)
    p.request_pub = p.node.create_publisher(WrenchStamped, T["wrench_request"], 10)
    yield p
    p.destroy()


def request(probe, force, torque, frame="base_link"):
    msg = WrenchStamped()
    msg.header.frame_id = frame
    msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z = map(float, force)
    msg.wrench.torque.x, msg.wrench.torque.y, msg.wrench.torque.z = map(float, torque)
    probe.request_pub.publish(msg)


def allocator_diag(probe):
    return (diagnostic_level(probe, "aerostat_allocator", T["diagnostics"]),
            diagnostic_values(probe, "aerostat_allocator", T["diagnostics"]))


def wait_connected(probe, timeout=20.0):
    assert probe.wait_for(lambda: probe.request_pub.get_subscription_count() > 0
                          and allocator_diag(probe)[0] is not None, timeout)


def wrench_of(msg):
    f, m = msg.wrench.force, msg.wrench.torque
    return frames.wrench_flu_to_frd([f.x, f.y, f.z], [m.x, m.y, m.z])


def test_a_request_becomes_the_library_allocation(probe, start_node):
    start_node(ALLOCATOR)
    wait_connected(probe)
    request(probe, *REQUEST_FLU)
    assert probe.wait_for(lambda: None not in (probe.last(T["achieved"]), probe.last(T["thruster_command"])), 10)
    cmd = probe.last(T["thruster_command"])
    assert list(cmd.name) == list(A.topic("thruster_command").joints)
    expected = ConstrainedAllocator(preset("demo_15m")).allocate(frames.wrench_flu_to_frd(*REQUEST_FLU))
    assert np.allclose(cmd.effort, expected.thrust_n, atol=1e-12)
    assert np.allclose(cmd.position, expected.tilt_rad, atol=1e-12)
    tau = frames.wrench_flu_to_frd(*REQUEST_FLU)
    assert np.allclose(wrench_of(probe.last(T["achieved"])), tau, atol=1e-9)
    assert np.allclose(thrust_matrix(np.array(cmd.position), ARM_M) @ np.array(cmd.effort), tau, atol=1e-9)


def test_bad_requests_are_rejected_logged_and_the_node_keeps_going(probe, start_node):
    node = start_node(ALLOCATOR)
    wait_connected(probe)
    request(probe, [1.0, 0, 0], [0, 0, 0], frame="odom")
    request(probe, [1.0, 0, 0], [0, 0, 0], frame="")
    request(probe, [math.nan, 0, 0], [0, 0, 0])
    request(probe, [0, 0, 0], [0, math.inf, 0])
    assert probe.wait_for(lambda: allocator_diag(probe)[1].get("requests_rejected") == "4", 10), allocator_diag(probe)
    assert probe.last(T["thruster_command"]) is None          # nothing was sent for them
    request(probe, *REQUEST_FLU)
    assert probe.wait_for(lambda: probe.last(T["thruster_command"]) is not None, 10)
    assert node.alive()
    log = node.output()
    assert "frame_id must be 'base_link'" in log and "rejected" in log


def test_a_huge_finite_request_never_poisons_the_allocator(probe, start_node):
    """Before: a component of 1e307 published NaN thrusts and left NaN in the allocator for good."""
    node = start_node(ALLOCATOR)
    wait_connected(probe)
    for big in (1e167, 1e307, 1.7e308, -1.7e308):
        n = len(probe.messages[T["thruster_command"]])
        request(probe, [big, 0.0, 0.0], [0.0, big, 0.0])
        assert probe.wait_for(lambda: len(probe.messages[T["thruster_command"]]) > n, 10)
        cmd = probe.last(T["thruster_command"])
        assert np.all(np.isfinite(cmd.effort)) and np.all(np.isfinite(cmd.position))
        assert all(0.0 <= f <= F_MAX_N for f in cmd.effort)

    def served():                                                 # ordinary requests afterwards: served exactly
        request(probe, *REQUEST_FLU)                              # once the tilts have slewed at their rate limit
        probe.spin_for(0.05)
        got = probe.last(T["achieved"])
        f = got.wrench.force
        return np.allclose([f.x, f.y, f.z], REQUEST_FLU[0], atol=1e-6)

    assert probe.wait_for(served, 20)
    assert probe.wait_for(lambda: allocator_diag(probe)[1].get("feasible") == "true", 5)
    assert all(np.isfinite(float(v)) for k, v in allocator_diag(probe)[1].items() if k.startswith("residual"))
    assert node.alive()


def test_saturation_and_failures_show_in_diagnostics(probe, start_node):
    start_node(ALLOCATOR, thruster_failed=[False, True, False, False])
    wait_connected(probe)
    request(probe, [0.0, 0.0, 500.0], [0.0, 0.0, 0.0])      # 500 N up: three thrusters lift 300 N
    assert probe.wait_for(lambda: None not in (probe.last(T["achieved"]), probe.last(T["thruster_command"])), 10)
    cmd = probe.last(T["thruster_command"])
    assert cmd.effort[1] == 0.0
    achieved = probe.last(T["achieved"]).wrench.force.z
    assert achieved == pytest.approx(300.0, abs=1e-6)
    assert probe.wait_for(lambda: allocator_diag(probe)[1].get("feasible") == "false", 5)
    level, values = allocator_diag(probe)
    assert level == DiagnosticStatus.WARN
    assert float(values["residual_force_n"]) == pytest.approx(200.0, abs=1e-6)
    assert values["failed_thrusters"] == "thruster_2"
    assert set(values["thrust_saturated"].split(",")) == {"thruster_1", "thruster_3", "thruster_4"}


def test_end_to_end_the_hull_accelerates_as_the_model_predicts(probe, start_node, tmp_path):
    """Request -> allocator -> sim, in lock-step with immediate actuators: the hull's acceleration over the first
    steps equals the model's derivative for the wrench the allocator says it achieved."""
    params_file = tmp_path / "fast_actuators.yaml"
    params_file.write_text(yaml.safe_dump({"preset": "demo_15m", "thrust_time_constant_s": 0.0,
                                           "tilt_rate_limit_radps": 1000.0}))
    start_node("aerostat_ros.nodes.sim_node", lockstep=True, lockstep_steps=1, command_timeout_s=1000.0,
               model_params_file=str(params_file), start_armed=True)
    start_node(ALLOCATOR, model_params_file=str(params_file))
    wait_connected(probe)

    def sim_commands_accepted():
        """From the sim's 1 Hz status (in lock-step it publishes odometry only when stepped)."""
        return next((int(kv.value) for _, m in reversed(probe.messages[T["diagnostics"]])
                     for st in m.status if st.name == "aerostat_sim"
                     for kv in st.values if kv.key == "commands_accepted"), None)

    assert probe.wait_for(lambda: sim_commands_accepted() is not None, 20)       # the sim is up
    request(probe, *REQUEST_FLU)
    assert probe.wait_for(lambda: probe.last(T["achieved"]) is not None, 10)
    achieved = wrench_of(probe.last(T["achieved"]))
    # the sim must hold the command before it steps
    assert probe.wait_for(lambda: sim_commands_accepted() >= 1, 10)

    dt = 1.0 / 200.0
    odom = SIM.topic("odom").resolved
    for k in range(2):
        n = len(probe.messages[odom])
        res = probe.call(Trigger, SIM.service("step").resolved, Trigger.Request())
        assert res.success, res.message
        assert probe.wait_for(lambda: len(probe.messages[odom]) > n, 10)
    msg = probe.last(odom)
    assert msg.header.stamp.nanosec == pytest.approx(2 * dt * 1e9, abs=1)
    v = frames.flu_to_frd([msg.twist.twist.linear.x, msg.twist.twist.linear.y, msg.twist.twist.linear.z])
    w = frames.flu_to_frd([msg.twist.twist.angular.x, msg.twist.twist.angular.y, msg.twist.twist.angular.z])
    measured = np.concatenate([v, w]) / (2 * dt)

    # the sim applied exactly the allocated wrench
    assert probe.wait_for(lambda: probe.last(SIM.topic("thrust_wrench").resolved) is not None, 5)
    assert np.allclose(wrench_of(probe.last(SIM.topic("thrust_wrench").resolved)), achieved, atol=1e-9)
    xdot = Model(load_params(params_file)).derivative(zero_state(), achieved)
    predicted = np.concatenate([xdot[VELOCITY], xdot[RATES]])
    assert np.linalg.norm(predicted) > 1e-3
    assert np.allclose(measured, predicted, rtol=0.02, atol=0.02 * np.abs(predicted).max())


def test_pseudo_inverse_mode_clips_thrust_at_the_limit_and_says_so(probe, start_node):
    start_node(ALLOCATOR, mode="pseudo_inverse")
    wait_connected(probe)
    within = 4 * ARM_M * 2.0 / 3.0 * F_MAX_N               # yaw needing 2/3 of f_max on each thruster
    request(probe, [0.0, 0.0, 0.0], [0.0, 0.0, within])
    assert probe.wait_for(lambda: None not in (probe.last(T["achieved"]), probe.last(T["thruster_command"])), 10)
    assert np.allclose(probe.last(T["thruster_command"]).effort, within / (4 * ARM_M), atol=1e-9)
    before = {k: len(probe.messages[T[k]]) for k in ("thruster_command", "achieved")}
    request(probe, [0.0, 0.0, 0.0], [0.0, 0.0, 3 * within])    # 2 f_max each by §9.2: clipped at f_max
    assert probe.wait_for(lambda: all(len(probe.messages[T[k]]) > n for k, n in before.items()), 10)
    assert np.allclose(probe.last(T["thruster_command"]).effort, F_MAX_N)
    assert probe.last(T["achieved"]).wrench.torque.z == pytest.approx(4 * F_MAX_N * ARM_M)
    assert probe.wait_for(lambda: allocator_diag(probe)[1].get("feasible") == "false", 5)


@pytest.mark.parametrize("name, value", [("force_weight", -1.0), ("force_weight", 1e300),
                                         ("max_rate_limit_interval_s", "soon")])
def test_a_start_value_out_of_range_or_of_the_wrong_type_stops_it_with_a_reason(start_node, name, value):
    node = start_node(ALLOCATOR, **{name: value})
    assert node.proc.wait(timeout=30) == 2, node.output()
    assert f"cannot start: parameter '{name}'" in node.output()


def flow_message(cap, labels=None):
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension

    from aerostat_ros.nodes.sim_power import FLOW

    labels = list(labels or FLOW)
    data = [0.0] * len(labels)
    if "thrust_cap_n" in labels:
        data[labels.index("thrust_cap_n")] = cap
    m = Float64MultiArray(data=data)
    m.layout.dim = [MultiArrayDimension(label=",".join(labels), size=len(labels), stride=len(labels))]
    return m


def test_the_power_budgets_cap_bounds_every_thrust_and_a_bad_one_is_refused(probe, start_node):
    """power/flow's thrust_cap_n (the sim's, docs/energy.md §6) caps every thrust: a request the thrusters could
    meet at 100 N is shared out within 20 N, the shortfall said; a cap that is not a number is refused, counted,
    and the last one kept."""
    from std_msgs.msg import Float64MultiArray

    proc = start_node(ALLOCATOR)
    flow_pub = probe.node.create_publisher(Float64MultiArray, T["power_flow"], 10)
    wait_connected(probe)
    assert probe.wait_for(lambda: flow_pub.get_subscription_count() > 0, 10)
    big = ([0.0, 0.0, 240.0], [0.0, 0.0, 0.0])                   # 60 N a thruster straight up
    request(probe, *big)
    assert probe.wait_for(lambda: probe.last(T["thruster_command"]) is not None, 10)
    assert max(probe.last(T["thruster_command"]).effort) == pytest.approx(60.0, abs=0.5)   # uncapped: met
    for bad in (math.nan, -5.0, math.inf):
        flow_pub.publish(flow_message(bad))
    flow_pub.publish(flow_message(20.0, labels=["solar_w"]))
    flow_pub.publish(flow_message(20.0))
    probe.spin_for(0.5)
    probe.messages[T["thruster_command"]].clear()
    request(probe, *big)
    assert probe.wait_for(lambda: probe.last(T["thruster_command"]) is not None, 10)
    assert max(probe.last(T["thruster_command"]).effort) <= 20.0 + 1e-6
    assert probe.wait_for(lambda: allocator_diag(probe)[1].get("power_limited") == "true", 5)
    level, values = allocator_diag(probe)
    assert level == DiagnosticStatus.WARN and values["thrust_cap_n"] == "20.000"
    assert values["power_flow_rejected"] == "4"
    proc.stop()
    assert "the power budget caps every thrust at 20.0 N" in proc.output()
