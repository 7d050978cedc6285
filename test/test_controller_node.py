"""aerostat_controller across processes: it holds station in a steady wind in the sim through ROS (the allocator in
the loop, controller lock-step, sim time); fed by this test in place of the sim: requests stamped like the
odometry they answer, stale odometry -> zero requests and ERROR, bad setpoints and odometry rejected, counted,
the last good setpoint kept; idle publishes nothing."""

import math
import time

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped, TwistStamped, WrenchStamped
from nav_msgs.msg import Odometry, Path
from std_srvs.srv import Trigger

from aerostat_ros import contract
from ros_helpers import NodeProcess, Probe, diagnostic_level, diagnostic_values, wait_status

C = contract.load("aerostat_controller")
T = {k: t.resolved for k, t in C.topics.items()}
S = {k: s.resolved for k, s in C.services.items()}
SIM = contract.load("aerostat_sim")

pytestmark = [pytest.mark.integration, pytest.mark.usefixtures("ros")]


def stamp(t_s):
    sec = math.floor(t_s)
    return Time(sec=int(sec), nanosec=int(round((t_s - sec) * 1e9)))


def odometry(t_s, east=0.0, north=0.0):
    m = Odometry()
    m.header.stamp, m.header.frame_id = stamp(t_s), "odom"
    m.pose.pose.position.x, m.pose.pose.position.y = east, north
    m.pose.pose.orientation.w, m.pose.pose.orientation.z = math.cos(math.pi / 4), math.sin(math.pi / 4)  # north
    return m


def pose(east, north, up=0.0, frame="odom", q=(0.0, 0.0, 0.0, 0.0)):
    m = PoseStamped()
    m.header.frame_id = frame
    m.pose.position.x, m.pose.position.y, m.pose.position.z = east, north, up
    m.pose.orientation.w, m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z = q
    return m


def diag(probe):
    return diagnostic_values(probe, "aerostat_controller")


def status_now(probe):
    """The controller's counters as of now: its first status published after this call (it is on the system
    clock), not the latest the probe happens to have, which an earlier test's input may not have reached."""
    return wait_status(probe, "aerostat_controller", after_s=time.time(), timeout=5)


@pytest.fixture(scope="module")
def lone(ros, tmp_path_factory, request):
    """The controller alone on wall time, fed by this test."""
    log = tmp_path_factory.mktemp("controller") / "controller.log"
    node = NodeProcess("aerostat_ros.nodes.controller_node", ["-p", "state_source:=truth"], log)
    request.addfinalizer(node.stop)
    probe = Probe("controller_probe")
    probe.listen(WrenchStamped, T["wrench_request"])
    probe.listen(DiagnosticArray, "/diagnostics")
    pubs = {"odom": probe.node.create_publisher(Odometry, T["odom"], 10),
            "position": probe.node.create_publisher(PoseStamped, T["position_setpoint"], 10),
            "velocity": probe.node.create_publisher(TwistStamped, T["velocity_setpoint"], 10),
            "path": probe.node.create_publisher(Path, T["path"], 1)}
    assert probe.wait_for(lambda: all(p.get_subscription_count() > 0 for p in pubs.values()), 30), node.output()
    yield node, probe, pubs
    probe.destroy()
    node.stop()


def test_idle_publishes_nothing_then_a_setpoint_gets_requests_stamped_like_the_odometry(lone):
    node, probe, pubs = lone
    for k in range(5):
        pubs["odom"].publish(odometry(10.0 + 0.02 * k))
        probe.spin_for(0.05)
    assert not probe.messages[T["wrench_request"]]
    pubs["position"].publish(pose(0.0, 30.0))                  # 30 m north
    assert probe.wait_for(lambda: diag(probe).get("setpoints_accepted") == "1", 5)
    pubs["odom"].publish(odometry(11.0))

    def answer():         # the request answering that odometry (a stale-odometry zero request may come too)
        got = [m for _, m in probe.messages[T["wrench_request"]] if (m.header.stamp.sec, m.header.stamp.nanosec)
               == (11, 0)]
        return got[-1] if got else None
    assert probe.wait_for(lambda: answer() is not None, 5)
    req = answer()
    assert req.header.frame_id == "base_link"
    assert req.wrench.force.x > 1.0                           # north is ahead (FLU x): it pushes forward


def test_bad_setpoints_and_odometry_are_rejected_counted_and_the_last_good_kept(lone):
    node, probe, pubs = lone
    before = int(status_now(probe).get("setpoints_rejected", 0))
    bad = [pose(math.nan, 0.0), pose(0.0, math.inf), pose(1e9, 0.0), pose(0.0, 10.0, frame="base_link"),
           pose(0.0, 10.0, q=(math.nan, 0.0, 0.0, 0.0)), pose(0.0, 10.0, q=(5.0, 0.0, 0.0, 0.0))]
    for m in bad:
        pubs["position"].publish(m)
    tw = TwistStamped()
    tw.header.frame_id = "odom"
    tw.twist.linear.x = math.nan
    pubs["velocity"].publish(tw)
    empty = Path()
    empty.header.frame_id = "odom"
    pubs["path"].publish(empty)
    assert probe.wait_for(lambda: int(diag(probe).get("setpoints_rejected", 0)) == before + len(bad) + 2, 10), \
        diag(probe)
    bad_odom = odometry(12.0)
    bad_odom.twist.twist.linear.x = math.nan
    pubs["odom"].publish(bad_odom)
    assert probe.wait_for(lambda: int(diag(probe).get("odometry_rejected", 0)) >= 1, 5)
    pubs["odom"].publish(odometry(12.5))

    def answer():
        got = [m for _, m in probe.messages[T["wrench_request"]] if m.header.stamp.sec == 12]
        return got[-1] if got else None
    assert probe.wait_for(lambda: answer() is not None, 5)
    assert answer().wrench.force.x > 1.0                      # still flying to the good setpoint
    assert diag(probe)["mode"] == "position_hold" and node.alive()


def test_a_path_too_large_for_its_topic_is_refused_unread_and_one_too_long_by_its_count(lone):
    node, probe, pubs = lone
    pubs["odom"].publish(odometry(20.0))        # a path starts from where the vehicle is
    before = int(status_now(probe).get("setpoints_rejected", 0))
    for count in (1001, 100_000):               # 80 kB, within the topic's 256 kB; 8 MB, beyond it
        path = Path()
        path.header.frame_id = "odom"
        path.poses = [pose(float(k), 0.0) for k in range(count)]
        pubs["path"].publish(path)
        assert probe.wait_for(lambda: int(diag(probe).get("setpoints_rejected", 0)) >= before + 1, 20), diag(probe)
        before += 1
        probe.spin_for(1.1)                     # past the log's throttle, so that each refusal is in the log
    log = node.output()
    assert "a path has at most 1000 poses, got 1001" in log
    # the failing case: built first, 100 000 poses would be refused by their count after seconds of building
    assert "bytes serialized, more than the 262144 the topic takes" in log and "got 100000" not in log
    assert diag(probe)["mode"] != "path" and node.alive()


def test_a_path_again_with_its_stamp_is_a_resend_and_with_a_new_one_a_new_leg(lone):
    """The bridge resends its go-to and mission legs every second with their first stamp: the controller flies on
    (path_resends counted); the same waypoints with another stamp are a new path, flown from the start."""
    node, probe, pubs = lone
    pubs["odom"].publish(odometry(20.0))
    before = status_now(probe)
    accepted, resends = int(before.get("setpoints_accepted", 0)), int(before.get("path_resends", 0))

    def path(sec):
        m = Path()
        m.header.frame_id, m.header.stamp = "odom", Time(sec=sec, nanosec=5)
        m.poses = [pose(0.0, 20.0), pose(20.0, 20.0)]
        return m

    for _ in range(3):
        pubs["path"].publish(path(20))
        probe.spin_for(0.3)
    assert probe.wait_for(lambda: int(diag(probe).get("path_resends", 0)) == resends + 2, 5), diag(probe)
    assert int(diag(probe)["setpoints_accepted"]) == accepted + 1 and diag(probe)["mode"] == "path"
    pubs["path"].publish(path(21))                             # a new stamp: a new path
    assert probe.wait_for(lambda: int(diag(probe).get("setpoints_accepted", 0)) == accepted + 2, 5), diag(probe)
    assert int(diag(probe)["path_resends"]) == resends + 2


def test_stale_odometry_gives_zero_requests_and_an_error(lone):
    node, probe, pubs = lone
    pubs["odom"].publish(odometry(13.0))
    probe.spin_for(1.5)                                       # no more odometry: stale after 0.5 s
    assert probe.wait_for(lambda: diagnostic_level(probe, "aerostat_controller") == DiagnosticStatus.ERROR, 5)

    def last_is_zero():                                       # another topic than the status: it may come after
        f, m = probe.last(T["wrench_request"]).wrench.force, probe.last(T["wrench_request"]).wrench.torque
        return (f.x, f.y, f.z, m.x, m.y, m.z) == (0.0,) * 6
    assert probe.wait_for(last_is_zero, 5), probe.last(T["wrench_request"])
    assert int(diag(probe)["stale_zero_requests"]) >= 1
    res = probe.call(Trigger, S["idle"], Trigger.Request())
    assert res.success
    probe.messages[T["wrench_request"]].clear()
    probe.spin_for(0.5)
    assert not probe.messages[T["wrench_request"]]          # idle: silent, even with stale odometry


def test_it_holds_station_in_a_steady_wind_in_the_sim_through_ros(tmp_path):
    """sim (controller lock-step, as fast as it can, 1.5 m/s from the east) + allocator + controller on sim time."""
    procs = [NodeProcess("aerostat_ros.nodes.sim_node",
                         ["-p", "start_armed:=true", "-p", "controller_lockstep:=true", "-p", "real_time_factor:=0.0",
                          "-p", "wind_speed_mps:=1.5", "-p", "wind_from_deg:=90.0"], tmp_path / "sim.log"),
             NodeProcess("aerostat_ros.nodes.allocator_node", ["-p", "use_sim_time:=true"], tmp_path / "alloc.log"),
             NodeProcess("aerostat_ros.nodes.controller_node",
                         ["-p", "use_sim_time:=true", "-p", "state_source:=truth"], tmp_path / "ctl.log")]
    probe = Probe("controller_sim_probe")
    try:
        probe.listen(Odometry, SIM.topic("odom").resolved)
        hold = None
        for _ in range(60):                                   # the controller's services come up
            probe.spin_for(0.5)
            if probe.node.count_subscribers(SIM.topic("odom").resolved) >= 1:
                hold = probe.call(Trigger, S["hold"], Trigger.Request(), timeout=5.0)
                if hold is not None and hold.success:
                    break
        assert hold is not None and hold.success, procs[2].output()

        def sim_time():
            m = probe.last(SIM.topic("odom").resolved)
            return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 if m else 0.0
        start = sim_time()
        assert probe.wait_for(lambda: sim_time() > start + 120.0, 120), procs[0].output()[-2000:]
        track = [(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec, m.pose.pose.position.x, m.pose.pose.position.y)
                 for _, m in probe.messages[SIM.topic("odom").resolved]]
        late = np.array([(e, n) for t, e, n in track if t > start + 60.0])
        origin = np.array([track[0][1], track[0][2]])
        assert len(late) > 100 and np.max(np.linalg.norm(late - origin, axis=1)) < 2.0
        assert all(p.alive() for p in procs)
    finally:
        probe.destroy()
        for p in reversed(procs):
            p.stop()


def test_parameter_sets_are_checked_against_the_table(lone):
    from rcl_interfaces.msg import Parameter
    from rcl_interfaces.srv import SetParameters

    from ros_helpers import parameter_value

    node, probe, pubs = lone

    def set_param(name, value):
        req = SetParameters.Request(parameters=[Parameter(name=name, value=parameter_value(value))])
        return probe.call(SetParameters, "/aerostat/aerostat_controller/set_parameters", req).results[0]

    for name, value in (("max_speed_mps", math.nan), ("max_speed_mps", math.inf), ("leash_m", -1.0),
                        ("position_gain_per_s", 1e9), ("max_speed_mps", "fast")):
        res = set_param(name, value)
        assert not res.successful, (name, value)
    assert set_param("max_speed_mps", 1.0).successful
    assert node.alive()
