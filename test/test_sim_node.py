"""aerostat_sim across processes on loopback: rates, lock-step exactness, commands, watchdog, services,
/clock, faults, and the live graph against the contract in msg_schemas/."""

import math
import re

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger

from aerostat_ros import contract, frames
from aerostat_ros.model.actuators import ThrusterActuators
from aerostat_ros.model.dynamics import Model
from aerostat_ros.model.params import preset
from aerostat_ros.model.state import LX, LY, POSITION, VELOCITY, zero_state
from aerostat_ros.parameters.sensors import PARAMS as SENSOR_PARAMS
from ros_helpers import Probe, diagnostic_status, diagnostic_values, parameter_value, step_sim, wait_diagnostic

C = contract.load("aerostat_sim")
T = {k: t.resolved for k, t in C.topics.items()}
S = {k: s.resolved for k, s in C.services.items()}
JOINTS = list(C.topic("thruster_command").joints)
FORWARD_25N = dict(position=[0.0, -math.pi / 2, 0.0, math.pi / 2], effort=[0.0, 25.0, 0.0, 25.0])


pytestmark = [pytest.mark.integration, pytest.mark.usefixtures("ros")]     # rclpy for this module (conftest)


@pytest.fixture
def probe():
    p = Probe()
    p.listen(Odometry, T["odom"])
    p.listen(JointState, T["thruster_state"])
    p.listen(DiagnosticArray, T["diagnostics"])
    p.listen(Clock, T["clock"])
    p.listen(Vector3Stamped, T["nacelle_offset"])
    p.cmd_pub = p.node.create_publisher(JointState, T["thruster_command"], 10)
    yield p
    p.destroy()


@pytest.fixture
def start_sim(start_node):
    return lambda **params: start_node("aerostat_ros.nodes.sim_node", **{"start_armed": True, **params})


def command(probe, names=JOINTS, position=None, effort=None):
    msg = JointState(name=list(names), position=list(position), effort=list(effort))
    probe.cmd_pub.publish(msg)


def diag(probe):
    return diagnostic_values(probe, "aerostat_sim", T["diagnostics"])


def wait_diag(probe, key, predicate, timeout=10.0):
    wait_diagnostic(probe, "aerostat_sim", key, predicate, timeout, T["diagnostics"])


def step(probe, times=1):
    for _ in range(times):
        res = step_sim(probe, S["step"])
        assert res is None or res.success, res.message


def odom_state(msg):
    """(position NED, velocity FRD) from an Odometry message."""
    p = msg.pose.pose.position
    v = msg.twist.twist.linear
    return frames.enu_to_ned([p.x, p.y, p.z]), frames.flu_to_frd([v.x, v.y, v.z])


def sim_time(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def test_odometry_arrives_at_the_configured_rate_with_ros_conventions(probe, start_sim):
    start_sim(publish_rate_hz=50.0)
    assert probe.wait_for(lambda: len(probe.messages[T["odom"]]) > 5, 20)
    probe.spin_for(1.0)                       # past the initial burst of the reliable history
    n0 = len(probe.messages[T["odom"]])
    probe.spin_for(4.0)
    window = probe.messages[T["odom"]][n0:]
    stamps = np.array([sim_time(m) for _, m in window])
    assert np.median(np.diff(stamps)) == pytest.approx(1 / 50.0, rel=1e-3)        # 50 Hz of sim time
    assert np.all(np.diff(stamps) > 0)                                              # sim time goes forward
    msg = probe.last(T["odom"])
    assert (msg.header.frame_id, msg.child_frame_id) == ("odom", "base_link")
    cov = np.array(msg.pose.covariance).reshape(6, 6)
    assert np.all(np.diag(cov) > 0) and np.all(cov[~np.eye(6, dtype=bool)] == 0)
    # at rest, level, facing north: ENU yaw pi/2
    q = msg.pose.pose.orientation
    assert frames.euler_zyx_from_quat([q.w, q.x, q.y, q.z])[2] == pytest.approx(math.pi / 2, abs=1e-9)


def test_lockstep_matches_the_library_and_thrust_moves_the_hull(probe, start_sim):
    n = 300
    start_sim(lockstep=True, lockstep_steps=n, command_timeout_s=1000.0)
    assert probe.wait_for(lambda: probe.last(T["diagnostics"]) is not None, 20)
    command(probe, **FORWARD_25N)
    wait_diag(probe, "commands_accepted", lambda v: int(v) >= 1)
    step(probe)
    assert probe.wait_for(lambda: probe.last(T["odom"]) is not None
                          and sim_time(probe.last(T["odom"])) == pytest.approx(n / 200.0), 10)
    pos, vel = odom_state(probe.last(T["odom"]))

    params = preset("demo_15m")
    model, act, x = Model(params), ThrusterActuators(params), zero_state()
    for _ in range(n):
        act.step(np.array(FORWARD_25N["effort"]), np.array(FORWARD_25N["position"]), 1 / 200.0)
        x = model.step(x, act.wrench(), 1 / 200.0)
    assert np.max(np.abs(pos - x[POSITION])) < 1e-9 and np.max(np.abs(vel - x[VELOCITY])) < 1e-9
    assert vel[0] > 0.01          # the forward thrust moved the hull forward

    # the nacelle's offset from the hull centre, in base_link (FLU), for the same sim time
    assert probe.wait_for(lambda: probe.last(T["nacelle_offset"]) is not None
                          and sim_time(probe.last(T["nacelle_offset"])) == pytest.approx(n / 200.0), 10)
    off = probe.last(T["nacelle_offset"])
    assert off.header.frame_id == C.topic("nacelle_offset").frame
    lz = model.outputs(x)["lz"]
    expected = frames.frd_to_flu([x[LX], x[LY], params.derived.suspension_point_m[2] + lz])
    got = np.array([off.vector.x, off.vector.y, off.vector.z])
    assert np.max(np.abs(got - expected)) < 1e-9
    assert abs(x[LX]) > 1e-4 and got[2] < -params.derived.suspension_point_m[2]     # swung, and below the hull


def test_as_fast_as_possible_runs_on_without_a_pace_and_publishes_every_frame(probe, start_sim):
    """real_time_factor 0: no pace to keep (no overruns counted), and still every publishing instant of sim time
    goes out, in order.  How fast it runs is bench_sim_node's figure."""
    start_sim(real_time_factor=0.0, publish_rate_hz=1.0)
    assert probe.wait_for(lambda: probe.last(T["odom"]) is not None, 20)
    assert probe.wait_for(lambda: sim_time(probe.last(T["odom"])) > 60.0, 120)
    stamps = np.array([sim_time(m) for _, m in probe.messages[T["odom"]]])
    stamps = stamps[stamps > 1.0]                     # past the start (a reliable late joiner's first samples)
    assert np.diff(stamps) == pytest.approx(1.0, abs=1e-9)        # every 1 s of sim time, none lost
    wait_diag(probe, "step_overruns", lambda v: v == "0")


def test_watchdog_zeroes_thrust_and_holds_tilt(probe, start_sim):
    start_sim(lockstep=True, lockstep_steps=20, command_timeout_s=0.5)
    assert probe.wait_for(lambda: probe.last(T["diagnostics"]) is not None, 20)
    command(probe, **FORWARD_25N)
    wait_diag(probe, "commands_accepted", lambda v: int(v) >= 1)
    step(probe, 5)                                      # 0.5 s: fresh
    fresh = probe.last(T["thruster_state"]) if probe.wait_for(
        lambda: sim_time_state(probe) == pytest.approx(0.5), 5) else None
    assert fresh.effort[1] > 20.0
    step(probe, 15)                                     # 2.0 s: stale since 0.5 s
    assert probe.wait_for(lambda: sim_time_state(probe) == pytest.approx(2.0), 5)
    stale = probe.last(T["thruster_state"])
    assert max(stale.effort) < 25.0 * math.exp(-1.4 / 0.2) * 1.5
    assert stale.position[1] < fresh.position[1] - 0.5      # tilt kept moving to the held command
    wait_diag(probe, "command_stale", lambda v: v == "true")


def sim_time_state(probe):
    m = probe.last(T["thruster_state"])
    return sim_time(m) if m else -1.0


def test_bad_commands_are_rejected_and_the_state_is_intact(probe, start_sim):
    sim = start_sim(lockstep=True, lockstep_steps=10, command_timeout_s=1000.0)
    assert probe.wait_for(lambda: probe.last(T["diagnostics"]) is not None, 20)
    command(probe, **FORWARD_25N)
    wait_diag(probe, "commands_accepted", lambda v: int(v) == 1)
    bad = [
        dict(names=["t1", "t2", "t3", "t4"], **FORWARD_25N),                             # wrong names
        dict(position=[0.0, 0.0, 0.0], effort=[1.0, 1.0, 1.0]),                          # wrong sizes
        dict(position=[0.0, float("nan"), 0.0, 0.0], effort=[1.0] * 4),                  # non-finite
        dict(position=[0.0] * 4, effort=[1.0, 1.0, 1e6, 1.0]),                           # thrust out of range
        dict(position=[0.0, 4.0, 0.0, 0.0], effort=[1.0] * 4),                           # tilt out of range
        dict(position=[0.0] * 4, effort=[-1.0, 0.0, 0.0, 0.0]),                          # negative thrust
        dict(names=JOINTS * 250_000, position=[0.0] * 4, effort=[1.0] * 4),              # 1 M names: 16 MB
    ]
    for b in bad:
        command(probe, **b)
    wait_diag(probe, "commands_rejected", lambda v: int(v) == len(bad))
    step(probe, 10)                                   # 0.5 s under the last good command
    assert probe.wait_for(lambda: sim_time_state(probe) == pytest.approx(0.5), 5)
    state = probe.last(T["thruster_state"])
    assert state.effort[1] == pytest.approx(25.0 * (1 - math.exp(-0.5 / 0.2)), rel=1e-6)
    assert state.effort[0] == 0.0 and state.position[1] == pytest.approx(-0.5, abs=1e-9)
    assert sim.alive()
    assert "thruster command rejected" in sim.output()
    assert "command input refused: 16000100 bytes serialized" in sim.output()         # refused unread, not built


def test_services_reset_pause_arm_and_clock(probe, start_sim):
    start_sim(real_time_factor=2.0, command_timeout_s=1000.0)
    assert probe.wait_for(lambda: probe.last(T["clock"]) is not None, 20)
    # /clock advances with sim time (its pace against the wall clock: bench_sim_node)
    c0 = probe.last(T["clock"])
    probe.spin_for(2.0)
    c1 = probe.last(T["clock"])
    assert c1.clock.sec + c1.clock.nanosec * 1e-9 > c0.clock.sec + c0.clock.nanosec * 1e-9
    assert sim_time(probe.last(T["odom"])) == pytest.approx(c1.clock.sec + c1.clock.nanosec * 1e-9, abs=0.2)

    # disarmed: commands give no thrust
    assert probe.call(SetBool, S["arm"], SetBool.Request(data=False)).success
    command(probe, **FORWARD_25N)
    probe.spin_for(1.0)
    assert max(probe.last(T["thruster_state"]).effort) == 0.0
    assert probe.call(SetBool, S["arm"], SetBool.Request(data=True)).success
    command(probe, **FORWARD_25N)
    assert probe.wait_for(lambda: probe.last(T["thruster_state"]).effort[1] > 10.0, 5)

    # pause: time stops; resume: it goes on
    paused = probe.call(SetBool, S["pause"], SetBool.Request(data=True))
    assert paused.success
    t_paused = float(re.fullmatch(r"paused at t = (\S+) s", paused.message).group(1))      # its sim time held
    since = len(probe.messages[T["odom"]])
    probe.spin_for(1.0)                                # what comes meanwhile was published before the pause
    assert all(sim_time(m) <= t_paused for _, m in probe.messages[T["odom"]][since:])
    assert sim_time(probe.last(T["odom"])) <= t_paused
    assert probe.call(SetBool, S["pause"], SetBool.Request(data=False)).success
    assert probe.wait_for(lambda: sim_time(probe.last(T["odom"])) > t_paused + 0.5, 5)

    # step is refused outside lock-step; reset goes back to the initial state
    assert not probe.call(Trigger, S["step"], Trigger.Request(), resend_s=1.0).success  # refused: may go twice
    _, vel = odom_state(probe.last(T["odom"]))
    assert vel[0] > 0.0
    assert probe.call(Trigger, S["reset"], Trigger.Request()).success
    assert probe.wait_for(lambda: sim_time(probe.last(T["odom"])) < 0.3, 5)
    _, vel = odom_state(probe.last(T["odom"]))
    assert abs(vel[0]) < 1e-3


def test_model_fault_is_reported_and_reset_recovers(probe, start_sim, tmp_path):
    strong = tmp_path / "strong.yaml"
    strong.write_text("preset: demo_15m\nthrust_max_n: 100000.0\ntilt_rate_limit_radps: 1000.0\n"
                      "thrust_time_constant_s: 0.0\n")
    sim = start_sim(lockstep=True, lockstep_steps=50, command_timeout_s=1000.0, model_params_file=str(strong),
                    power_limits_thrust=False)             # 37 MW of propellers: no battery gives it
    assert probe.wait_for(lambda: probe.last(T["diagnostics"]) is not None, 20)
    # all four thrusters pushing down with 100 kN each: the hull outruns gravity, the sling goes slack
    command(probe, position=[math.pi] * 4, effort=[100000.0] * 4)
    wait_diag(probe, "commands_accepted", lambda v: int(v) >= 1)
    res = probe.call(Trigger, S["step"], Trigger.Request(), resend_s=1.0)     # faults: a second is refused
    assert not res.success and "SlackCable" in res.message
    wait_diag(probe, "fault", lambda v: "SlackCable" in v)
    n = len(probe.messages[T["odom"]])
    assert not probe.call(Trigger, S["step"], Trigger.Request(), resend_s=1.0).success  # holds, keeps serving
    assert probe.wait_for(lambda: len(probe.messages[T["odom"]]) > n, 5)    # the held state, flagged
    assert probe.last(T["odom"]).pose.covariance[0] == -1.0
    assert probe.call(Trigger, S["reset"], Trigger.Request()).success
    wait_diag(probe, "fault", lambda v: v == "")
    assert probe.wait_for(lambda: probe.last(T["odom"]).pose.covariance[0] > 0, 5)
    command(probe, position=[0.0] * 4, effort=[0.0] * 4)
    wait_diag(probe, "commands_accepted", lambda v: int(v) >= 2)
    res = step_sim(probe, S["step"])
    assert res is None or res.success
    assert sim.alive() and "model fault" in sim.output()


def test_after_a_fault_in_real_time_the_held_state_is_still_published(probe, start_sim, tmp_path):
    """Before: odometry stopped at a fault, and a ground station saw only "no simulator data"."""
    strong = tmp_path / "strong.yaml"
    strong.write_text("preset: demo_15m\nthrust_max_n: 100000.0\ntilt_rate_limit_radps: 1000.0\n"
                      "thrust_time_constant_s: 0.0\n")
    start_sim(command_timeout_s=1000.0, model_params_file=str(strong), publish_rate_hz=20.0)
    assert probe.wait_for(lambda: probe.last(T["odom"]) is not None, 20)
    command(probe, position=[math.pi] * 4, effort=[100000.0] * 4)
    wait_diag(probe, "fault", lambda v: "SlackCable" in v)
    assert probe.wait_for(lambda: probe.last(T["odom"]).pose.covariance[0] == -1.0, 5)   # the held state, flagged
    held_t = sim_time(probe.last(T["odom"]))
    n = len(probe.messages[T["odom"]])
    assert probe.wait_for(lambda: len(probe.messages[T["odom"]]) - n >= 3, 10)   # still published, held
    assert sim_time(probe.last(T["odom"])) == held_t                         # sim time stands still
    assert probe.last(T["odom"]).pose.covariance[0] == -1.0                  # and the state says it is held


def test_live_graph_matches_the_contract(probe, start_sim):
    start_sim()
    node = probe.node

    def graph():
        if ("aerostat_sim", contract.DEFAULT_NAMESPACE) not in node.get_node_names_and_namespaces():
            return {}, {}, {}
        topics = dict(node.get_publisher_names_and_types_by_node("aerostat_sim", contract.DEFAULT_NAMESPACE))
        subs = dict(node.get_subscriber_names_and_types_by_node("aerostat_sim", contract.DEFAULT_NAMESPACE))
        srvs = dict(node.get_service_names_and_types_by_node("aerostat_sim", contract.DEFAULT_NAMESPACE))
        return topics, subs, srvs

    def complete():
        pubs, subs, srvs = graph()
        return (all(t.resolved in (pubs if t.direction == "publish" else subs) for t in C.topics.values())
                and all(sv.resolved in srvs for sv in C.services.values())
                and all(f"{a.resolved}/_action/{part}" in srvs for a in C.actions.values()
                        for part in ("send_goal", "cancel_goal", "get_result")))

    assert probe.wait_for(complete, 20), graph()
    pubs, subs, srvs = graph()
    for key, topic in C.topics.items():
        live = pubs if topic.direction == "publish" else subs
        assert live.get(topic.resolved) == [topic.type], key
    for key, srv in C.services.items():
        assert srvs.get(srv.resolved) == [srv.type], key
    standard = {"/rosout", "/parameter_events"}
    standard |= {f"{a.resolved}/_action/{part}" for a in C.actions.values() for part in ("status", "feedback")}
    assert set(pubs) - standard <= {t.resolved for t in C.topics.values()}
    assert set(subs) - standard <= {t.resolved for t in C.topics.values()}
    own = {s for s in srvs if not s.startswith("/aerostat/aerostat_sim/")}   # parameter services are standard
    actions = {f"{a.resolved}/_action/{part}" for a in C.actions.values()
               for part in ("send_goal", "cancel_goal", "get_result")}                   # an action's own services
    assert own == {s.resolved for s in C.services.values()} | actions


def test_use_sim_time_does_not_stop_the_sim_that_owns_the_clock(probe, start_sim):
    """Before: with use_sim_time the sim's timers waited on its own /clock and nothing was ever published."""
    start_sim(use_sim_time=True, real_time_factor=5.0)
    assert probe.wait_for(lambda: probe.last(T["odom"]) is not None
                          and sim_time(probe.last(T["odom"])) > 3.0, 20)
    assert probe.wait_for(lambda: probe.last(T["clock"]) is not None, 10)    # (its reader may match later)
    wait_diag(probe, "sim_time_s", lambda v: float(v) > 3.0)


def test_a_real_time_factor_that_would_freeze_the_sim_is_refused_at_start(start_sim):
    sim = start_sim(real_time_factor=1e-300)
    sim.proc.wait(timeout=30)
    assert sim.proc.returncode == 2 and "real_time_factor" in sim.output()


def test_parameter_sets_are_checked(probe, start_sim):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    start_sim()

    def set_param(name, value):
        v = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
        req = SetParameters.Request(parameters=[Parameter(name=name, value=v)])
        return probe.call(SetParameters, "/aerostat/aerostat_sim/set_parameters", req).results[0]

    bad_range = set_param("real_time_factor", -1.0)
    assert not bad_range.successful and bad_range.reason
    frozen = set_param("real_time_factor", 1e-300)                   # would all but stop sim time
    assert not frozen.successful and "0 (as fast as possible) or 0.001..10000" in frozen.reason
    many = SetParameters.Request(parameters=[Parameter(name="lockstep_steps", value=ParameterValue(
        type=ParameterType.PARAMETER_INTEGER, integer_value=1_000_000))])
    assert not probe.call(SetParameters, "/aerostat/aerostat_sim/set_parameters", many).results[0].successful
    too_fast = set_param("publish_rate_hz", 900.0)                 # above the 200 Hz physics rate
    assert not too_fast.successful and "physics_rate_hz" in too_fast.reason
    read_only = set_param("physics_rate_hz", 500.0)
    assert not read_only.successful
    assert set_param("publish_rate_hz", 10.0).successful
    after = sim_time(probe.last(T["odom"])) + 0.5                     # past what was published before the set
    assert probe.wait_for(lambda: sum(sim_time(m) > after for _, m in probe.messages[T["odom"]]) >= 6, 20)
    stamps = np.array([sim_time(m) for _, m in probe.messages[T["odom"]] if sim_time(m) > after])
    assert np.diff(stamps) == pytest.approx(0.1, abs=1e-6)             # 10 Hz of sim time


def test_parameter_mistakes_are_named_and_an_integer_is_taken_for_a_float(probe, start_node):
    """A misspelt name given at start is warned about with the closest one; an integer for a float parameter is
    taken, at start and live; a live set of a name no parameter has, or of no name, is refused naming it."""
    from rcl_interfaces.msg import Parameter
    from rcl_interfaces.srv import GetParameters, SetParameters

    sim = start_node("aerostat_ros.nodes.sim_node", real_time_factr=10.0, real_time_factor=3)
    srv = "/aerostat/aerostat_sim"

    def value():
        return probe.call(GetParameters, f"{srv}/get_parameters",
                          GetParameters.Request(names=["real_time_factor"])).values[0]

    assert probe.wait_for(lambda: "did you mean 'real_time_factor'" in sim.output(), 60), sim.output()
    assert "parameter 'real_time_factr' given at start is not one of aerostat_sim's: ignored" in sim.output()
    assert value().double_value == 3.0                            # -p real_time_factor:=3 taken as 3.0

    def set_param(name, v):
        req = SetParameters.Request(parameters=[Parameter(name=name, value=parameter_value(v))])
        return probe.call(SetParameters, f"{srv}/set_parameters", req).results[0]

    typo = set_param("real_time_factr", 2.0)
    assert not typo.successful and "no parameter 'real_time_factr'" in typo.reason and "real_time_factor" in typo.reason
    empty = set_param("", 2.0)
    assert not empty.successful and "needs a name" in empty.reason
    assert set_param("real_time_factor", 4).successful and value().double_value == 4.0
    assert not set_param("real_time_factor", True).successful      # a bool is still no number
    assert sim.alive()


def test_a_namespace_remap_moves_every_name_and_the_frame_prefix_every_frame(probe, tmp_path):
    from ros_helpers import NodeProcess

    from tf2_msgs.msg import TFMessage

    other = "/aerostat2"
    probe.listen(Odometry, contract.resolve(C.topic("odom").name, other))
    probe.listen(TFMessage, "/tf")
    sim = NodeProcess("aerostat_ros.nodes.sim_node", ["-r", f"__ns:={other}", "-p", "frame_prefix:=aerostat2/"],
                      tmp_path / "sim2.log")
    try:
        topic = f"{other}/odom"
        assert probe.wait_for(lambda: probe.last(topic) is not None, 20), sim.output()
        odom = probe.last(topic)
        assert (odom.header.frame_id, odom.child_frame_id) == ("aerostat2/odom", "aerostat2/base_link")
        assert probe.last(T["odom"]) is None                     # nothing on the default namespace's names
        assert probe.wait_for(lambda: probe.last("/tf") is not None, 10)
        assert [(t.header.frame_id, t.child_frame_id) for t in probe.last("/tf").transforms] == [
            ("aerostat2/odom", "aerostat2/base_link"), ("aerostat2/base_link", "aerostat2/nacelle")]   # one tree
        def services():
            try:
                return dict(probe.node.get_service_names_and_types_by_node("aerostat_sim", other))
            except Exception:  # noqa: BLE001 - the graph may not list the node yet
                return {}

        assert probe.wait_for(lambda: f"{other}/sim/arm" in services()
                              and f"{other}/aerostat_sim/set_parameters" in services(), 10), services()
        wait_diagnostic(probe, "aerostat_sim", "sim_time_s", lambda v: float(v) > 0.5, topic=T["diagnostics"])
        _, st = diagnostic_status(probe, "aerostat_sim", T["diagnostics"])
        assert st.hardware_id == "aerostat2"
    finally:
        sim.stop()


def test_armed_and_fault_are_typed_latched_topics_a_late_subscriber_gets(probe, start_sim):
    from std_msgs.msg import Bool, String

    from aerostat_ros.nodes.topics import qos_of

    start_sim(start_armed=False)
    assert probe.wait_for(lambda: probe.last(T["odom"]) is not None, 20)
    probe.spin_for(0.5)
    late = Probe("late_status_probe")                       # joins after the sim has published them
    try:
        late.messages[T["armed"]], late.messages[T["fault"]] = [], []
        late.node.create_subscription(Bool, T["armed"], lambda m: late.messages[T["armed"]].append((0, m)),
                                      qos_of(C.topic("armed")))
        late.node.create_subscription(String, T["fault"], lambda m: late.messages[T["fault"]].append((0, m)),
                                      qos_of(C.topic("fault")))
        assert late.wait_for(lambda: late.last(T["armed"]) is not None and late.last(T["fault"]) is not None, 10)
        assert late.last(T["armed"]).data is False and late.last(T["fault"]).data == ""
        assert probe.call(SetBool, S["arm"], SetBool.Request(data=True)).success
        assert late.wait_for(lambda: late.last(T["armed"]).data is True, 5)
    finally:
        late.destroy()


def test_the_bridge_reads_the_sims_state_from_typed_topics_not_diagnostics():
    """Armed, fault, every reading and the sensors' status (satellites, dilutions, injected faults) come on the
    vehicle's own topics; /diagnostics only for the loop's pace, which decides no mode."""
    bridge = contract.load("aerostat_mavlink_bridge")
    subscribed = {key: t.resolved for key, t in bridge.topics.items() if t.direction == "subscribe"}
    for key in ("armed", "fault", "sensor_status"):
        assert C.topic(key).resolved in subscribed.values()
    assert [key for key, name in subscribed.items() if name == "/diagnostics"] == ["sim_diagnostics"]
    meaning = bridge.topics["sim_diagnostics"].fields["status"]["meaning"]
    assert "'aerostat_sim/sensors'" not in meaning and "keeping up" in meaning


def compose(a, b):
    """Transform a then b (each (translation, quaternion w x y z), parent <- child): the parent <- grandchild one."""
    (ta, qa), (tb, qb) = a, b
    return np.asarray(ta) + frames.quat_to_matrix(qa) @ np.asarray(tb), frames.quat_multiply(qa, qb)


def transform_of(t):
    tr, r = t.transform.translation, t.transform.rotation
    return (tr.x, tr.y, tr.z), (r.w, r.x, r.y, r.z)


def test_tf_carries_the_odometry_and_the_sling_and_tf_static_the_thruster_mounts(probe, start_sim):
    """The chain odom -> base_link -> nacelle composed from what a subscriber receives equals the odometry's pose
    and the nacelle's offset of the same stamp; /tf_static reaches a late subscriber with the four mounts."""
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from tf2_msgs.msg import TFMessage

    probe.listen(TFMessage, "/tf")
    n = 100
    start_sim(lockstep=True, lockstep_steps=n, command_timeout_s=1000.0)
    assert probe.wait_for(lambda: probe.last(T["diagnostics"]) is not None, 20)
    command(probe, **FORWARD_25N)
    wait_diag(probe, "commands_accepted", lambda v: int(v) >= 1)
    for _ in range(3):
        step(probe)                                   # 1.5 s: moving, and swinging
    at = 3 * n / 200.0

    def stamped_at(topic):
        return next((m for _, m in reversed(probe.messages[topic]) if sim_time(m) == pytest.approx(at)), None)

    def tf_at():
        return next((m for _, m in reversed(probe.messages["/tf"])
                     if sim_time(m.transforms[0]) == pytest.approx(at)), None)

    assert probe.wait_for(lambda: tf_at() is not None and stamped_at(T["odom"]) is not None
                          and stamped_at(T["nacelle_offset"]) is not None, 10)
    tf, odom, offset = tf_at(), stamped_at(T["odom"]), stamped_at(T["nacelle_offset"])
    (to_body, to_nacelle) = tf.transforms
    assert (to_body.header.frame_id, to_body.child_frame_id) == ("odom", "base_link")
    assert (to_nacelle.header.frame_id, to_nacelle.child_frame_id) == ("base_link", "nacelle")
    p, q = odom.pose.pose.position, odom.pose.pose.orientation
    assert np.allclose(transform_of(to_body)[0], (p.x, p.y, p.z), atol=1e-12)
    assert np.allclose(transform_of(to_body)[1], (q.w, q.x, q.y, q.z), atol=1e-12)
    assert np.allclose(transform_of(to_nacelle)[0], (offset.vector.x, offset.vector.y, offset.vector.z), atol=1e-12)
    # the nacelle in odom: the hull's position plus its offset turned by the attitude
    nacelle_odom, _ = compose(transform_of(to_body), transform_of(to_nacelle))
    v = offset.vector
    expected = np.array([p.x, p.y, p.z]) + frames.quat_to_matrix([q.w, q.x, q.y, q.z]) @ [v.x, v.y, v.z]
    assert np.allclose(nacelle_odom, expected, atol=1e-9) and p.y > 0.0     # flying forward (north)
    assert not np.allclose(nacelle_odom, (p.x, p.y, p.z), atol=0.5)            # the nacelle is not the hull

    late = []
    probe.node.create_subscription(TFMessage, "/tf_static", late.append,
                                   QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    assert probe.wait_for(lambda: late, 10)
    mounts = {t.child_frame_id: transform_of(t)[0] for t in late[-1].transforms}
    arm = preset("demo_15m").derived.thruster_arm_m
    sensors = ("imu_link", "gnss_link", "baro_link", "mag_link")
    assert set(mounts) == set(JOINTS) | set(sensors)
    assert all(t.header.frame_id == "base_link" for t in late[-1].transforms)
    defaults = {p.name: p.default for p in SENSOR_PARAMS}
    assert mounts["gnss_link"] == pytest.approx(tuple(defaults["gnss_position_m"]), abs=1e-12)   # the parameters
    assert mounts["mag_link"] == mounts["imu_link"] == pytest.approx(tuple(defaults["imu_position_m"]), abs=1e-12)
    assert mounts["thruster_1"] == pytest.approx((arm, 0.0, 0.0), abs=1e-12)          # front
    assert mounts["thruster_2"] == pytest.approx((0.0, -arm, 0.0), abs=1e-12)         # right: -y in FLU
