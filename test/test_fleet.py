"""A fleet in one sim: two vehicles stepped together on one clock, each with its own topics, services and frames;
commands to one move only that one; a MAVLink bridge per vehicle (system ids 1 and 2) that one MAVSDK instance
sees both of; bad `vehicles` entries refused at start."""

import asyncio
import math
import time

import pytest
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool

from aerostat_ros import contract
from mavlink_helpers import free_udp_ports
from ros_helpers import NodeProcess, Probe, diagnostic_status

SIM = contract.load("aerostat_sim")
FLEET = ("aerostat1", "aerostat2")
FORWARD = dict(position=[0.0, -math.pi / 2, 0.0, math.pi / 2], effort=[0.0, 25.0, 0.0, 25.0])

pytestmark = [pytest.mark.integration, pytest.mark.usefixtures("ros")]


def name(vehicle, key):
    return contract.resolve(SIM.topic(key).name, f"/{vehicle}")


def service(vehicle, key):
    return contract.resolve(SIM.service(key).name, f"/{vehicle}")


@pytest.fixture(scope="module")
def fleet(ros, tmp_path_factory, request):
    logs = tmp_path_factory.mktemp("fleet")
    (gcs_port,) = free_udp_ports(1)
    vehicles = "['aerostat1','aerostat2@100.0,0.0']"
    procs = [NodeProcess("aerostat_ros.nodes.sim_node",
                         ["-r", "__ns:=/", "-p", f"vehicles:={vehicles}", "-p", "real_time_factor:=4.0",
                          "-p", "command_timeout_s:=1000.0"], logs / "sim.log")]
    for k, v in enumerate(FLEET, start=1):
        procs.append(NodeProcess("aerostat_ros.nodes.mavlink_bridge_node",
                                 ["-r", f"__ns:=/{v}", "-p", f"system_id:={k}", "-p", "sim_node:=/aerostat_sim",
                                  "-p", f"frame_prefix:={v}/", "-p", f"endpoints:=['udpout:127.0.0.1:{gcs_port}']",
                                  "-p", "use_sim_time:=true", "-p", "state_source:=truth"], logs / f"bridge{k}.log"))
    for p in procs:
        request.addfinalizer(p.stop)          # stopped by PID even when the set-up below fails
    probe = Probe("fleet_probe")
    for v in FLEET:
        probe.listen(Odometry, name(v, "odom"))
    probe.listen(Clock, "/clock")
    from diagnostic_msgs.msg import DiagnosticArray
    probe.listen(DiagnosticArray, "/diagnostics")
    probe.cmd = {v: probe.node.create_publisher(JointState, name(v, "thruster_command"), 10) for v in FLEET}
    assert probe.wait_for(lambda: all(probe.last(name(v, "odom")) for v in FLEET), 30), procs[0].output()
    yield {"procs": procs, "probe": probe, "gcs_port": gcs_port}
    probe.destroy()
    for p in reversed(procs):
        p.stop()


def stamp_s(m):
    return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9


def test_each_vehicle_has_its_own_names_frames_and_start_and_one_clock_runs_them(fleet):
    probe = fleet["probe"]
    o1, o2 = (probe.last(name(v, "odom")) for v in FLEET)
    assert (o1.header.frame_id, o1.child_frame_id) == ("aerostat1/odom", "aerostat1/base_link")
    assert (o2.header.frame_id, o2.child_frame_id) == ("aerostat2/odom", "aerostat2/base_link")
    assert o2.pose.pose.position.x == pytest.approx(100.0) and o1.pose.pose.position.x == pytest.approx(0.0)
    assert probe.wait_for(lambda: probe.last("/clock") is not None, 10)
    clock = probe.last("/clock").clock
    assert abs(stamp_s(probe.last(name("aerostat1", "odom"))) - (clock.sec + clock.nanosec * 1e-9)) < 0.5

    def two_statuses():
        msg, _ = diagnostic_status(probe, "aerostat_sim")
        return msg is not None and {st.hardware_id for st in msg.status} == set(FLEET)

    assert probe.wait_for(two_statuses, 10)


def test_a_command_to_one_vehicle_moves_only_that_one(fleet):
    probe = fleet["probe"]
    assert probe.call(SetBool, service("aerostat1", "arm"), SetBool.Request(data=True)).success
    assert probe.call(SetBool, service("aerostat2", "arm"), SetBool.Request(data=True)).success
    msg = JointState(name=list(SIM.topic("thruster_command").joints), **FORWARD)
    end = time.monotonic() + 30
    while time.monotonic() < end:
        probe.cmd["aerostat1"].publish(msg)
        probe.spin_for(0.2)
        if probe.last(name("aerostat1", "odom")).pose.pose.position.y > 0.2:
            break
    moved = probe.last(name("aerostat1", "odom")).pose.pose.position
    still = probe.last(name("aerostat2", "odom")).pose.pose.position
    assert moved.y > 0.2                                   # thrust along its body x: north (ENU y) at zero yaw
    assert still.x == pytest.approx(100.0, abs=1e-9) and still.y == pytest.approx(0.0, abs=1e-9)
    for v in FLEET:
        probe.call(SetBool, service(v, "arm"), SetBool.Request(data=False))


def test_one_mavsdk_sees_both_vehicles_by_their_system_ids(fleet):
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk

    async def scenario():
        config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
        async with Mavsdk(config) as sdk:
            await sdk.add_any_connection(f"udpin://127.0.0.1:{fleet['gcs_port']}")
            ids = set()
            end = time.monotonic() + 30
            while ids != {1, 2} and time.monotonic() < end:
                ids = {await s.get_system_id() for s in await sdk.get_systems()}
                await asyncio.sleep(0.2)
            return ids

    assert asyncio.run(asyncio.wait_for(scenario(), 60)) == {1, 2}


@pytest.mark.parametrize("entry, reason", [("2bad", "unique name"), ("a@1,x", "EAST,NORTH"), ("a@nan,0", "finite"),
                                           ("a:nonesuch", "unknown preset"), ("a:/no/such.yaml", "No such file")])
def test_bad_vehicle_entries_stop_the_sim_with_a_reason(tmp_path, entry, reason):
    sim = NodeProcess("aerostat_ros.nodes.sim_node", ["-r", "__ns:=/", "-p", f"vehicles:=['{entry}']"],
                      tmp_path / "sim.log")
    sim.proc.wait(timeout=30)
    assert sim.proc.returncode == 2 and reason in sim.output(), sim.output()
    sim.stop()


def test_duplicate_vehicle_names_are_refused(tmp_path):
    sim = NodeProcess("aerostat_ros.nodes.sim_node", ["-r", "__ns:=/", "-p", "vehicles:=['a','a']"], tmp_path / "s.log")
    sim.proc.wait(timeout=30)
    assert sim.proc.returncode == 2 and "unique" in sim.output()
    sim.stop()


def test_a_fleet_with_its_allocators_in_the_sims_process_flies_each_vehicle_on_its_own(tmp_path):
    """allocator_in_process in a fleet: each vehicle's allocator under its namespace and frame prefix; a wrench
    request to one moves only that one, and its thruster commands go out on its own topic.  Names of its own: the
    module's fleet (aerostat1, aerostat2) still runs."""
    from geometry_msgs.msg import WrenchStamped

    sim = NodeProcess("aerostat_ros.nodes.sim_node", ["-r", "__ns:=/", "-p", "vehicles:=['hosted1','hosted2']",
                                                     "-p", "allocator_in_process:=true", "-p", "start_armed:=true",
                                                     "-p", "real_time_factor:=4.0", "-p", "command_timeout_s:=1000.0"],
                      tmp_path / "sim.log")
    probe = Probe("fleet_in_process_probe")
    try:
        hosted = ("hosted1", "hosted2")
        for v in hosted:
            probe.listen(Odometry, name(v, "odom"))
            probe.listen(JointState, name(v, "thruster_command"))
        request = probe.node.create_publisher(WrenchStamped, "/hosted2/wrench_request", 10)
        assert probe.wait_for(lambda: all(probe.last(name(v, "odom")) for v in hosted)
                              and request.get_subscription_count() >= 1, 30), sim.output()
        for _ in range(20):
            msg = WrenchStamped()
            msg.header.frame_id = "hosted2/base_link"
            msg.wrench.force.x = 60.0
            request.publish(msg)
            probe.spin_for(0.1)
        speed = lambda: {v: probe.last(name(v, "odom")).twist.twist.linear.x for v in hosted}  # noqa: E731
        assert probe.wait_for(lambda: speed()["hosted2"] > 0.05, 10), speed()
        assert abs(speed()["hosted1"]) < 1e-9, speed()
        assert probe.messages[name("hosted2", "thruster_command")] and not probe.messages[name("hosted1",
                                                                                             "thruster_command")]
        nodes = probe.node.get_node_names_and_namespaces()
        assert {("aerostat_allocator", "/hosted1"), ("aerostat_allocator", "/hosted2")} <= set(nodes)
    finally:
        probe.destroy()
        sim.stop()
