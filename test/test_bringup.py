"""aerostat-bringup (what `make run` starts): sim, allocator and MAVLink bridge together, from the shipped
parameter files; a ground station sees the vehicle; everything stops, by PID, when the stack ends."""

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from aerostat_ros.stack import STACK
from mavlink_helpers import GroundStation, free_udp_ports
from ros_helpers import ROOT

pytestmark = pytest.mark.integration


def node_pids(log_text):
    return [int(pid) for pid in re.findall(r"\[bringup\] started \S+ \(pid (\d+)\)", log_text)]


def alive(pid):
    """A process of that PID exists and is not a zombie."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (FileNotFoundError, IndexError):
        return False


def diagnostics_stamps(names, timeout=20.0):
    """{status name: its /diagnostics header stamp in s}, once each name has been seen (an rclpy probe)."""
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray

    from ros_helpers import Probe

    rclpy.init()
    probe = Probe("bringup_probe")
    try:
        probe.listen(DiagnosticArray, "/diagnostics")
        stamps = {}

        def seen():
            for _, msg in probe.messages["/diagnostics"]:
                for st in msg.status:
                    if st.name in names:
                        stamps[st.name] = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
            return len(stamps) == len(names)

        probe.wait_for(seen, timeout)
        return stamps
    finally:
        probe.destroy()
        rclpy.shutdown()


def stack_config(tmp_path):
    """A copy of the stack's parameter files whose bridge sends to a free port of its own: (folder, port)."""
    config = tmp_path / "config"
    config.mkdir()
    for node in STACK:
        (config / node.params_file).write_text((ROOT / "config" / node.params_file).read_text())
    (port,) = free_udp_ports(1)
    bridge_file = config / "aerostat_mavlink_bridge.yaml"
    data = yaml.safe_load(bridge_file.read_text())
    data["/**/aerostat_mavlink_bridge"]["ros__parameters"]["endpoints"] = [f"udpout:127.0.0.1:{port}"]
    bridge_file.write_text(yaml.safe_dump(data))
    return config, port


def test_bringup_runs_the_whole_stack_and_a_ground_station_sees_it(tmp_path):
    config, port = stack_config(tmp_path)
    viewer_file = config / "aerostat_viewer.yaml"
    view = yaml.safe_load(viewer_file.read_text())
    view["/**/aerostat_viewer"]["ros__parameters"]["foxglove_port"] = 0       # a free port: 8765 may be in use
    viewer_file.write_text(yaml.safe_dump(view))
    gcs = GroundStation(port)
    log = open(tmp_path / "bringup.log", "w")
    proc = subprocess.Popen([sys.executable, "-m", "aerostat_ros.nodes.bringup", "--duration", "20",
                             "--config-dir", str(config)], stdout=log, stderr=subprocess.STDOUT)
    try:
        hb = gcs.wait_heartbeat(40)
        assert hb is not None
        assert hb.base_mode & 128 == 0                              # the stack starts disarmed
        # the bridge beats from its start; telemetry follows once the sim's odometry reaches it
        assert gcs.wait("ATTITUDE", 15) is not None and gcs.wait("GLOBAL_POSITION_INT", 5) is not None
        # sim time end to end: the allocator and the bridge stamp with the sim's /clock, not the wall clock
        stamps = diagnostics_stamps(("aerostat_allocator", "aerostat_mavlink_bridge", "aerostat_sim"))
        assert set(stamps) == {"aerostat_allocator", "aerostat_mavlink_bridge", "aerostat_sim"}, stamps
        assert all(0.0 < t < 1e5 for t in stamps.values()), stamps         # seconds of sim time, not since 1970
        assert proc.wait(timeout=60) == 0
    finally:
        gcs.close()
        if proc.poll() is None:                 # a failed check: stop it as an operator would (it stops the nodes)
            proc.terminate()
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:   # should it hang: it, then its nodes, by the PIDs it logged
                proc.kill()
                proc.wait()
                for pid in node_pids((tmp_path / "bringup.log").read_text()):
                    if alive(pid):
                        os.kill(pid, signal.SIGKILL)
        log.close()
    out = (tmp_path / "bringup.log").read_text()
    assert len(node_pids(out)) == len(STACK) and not any(alive(pid) for pid in node_pids(out))
    for node in STACK:
        assert f"[bringup] started {node.name}" in out and f"[bringup] {node.name} (pid" in out
    assert "exited with" not in out


def test_a_killed_bringup_orphans_nothing(tmp_path):
    """SIGKILL leaves bringup no chance to stop its nodes; PR_SET_PDEATHSIG makes the kernel do it."""
    import time

    log_path = tmp_path / "bringup.log"
    log = open(log_path, "w")
    proc = subprocess.Popen([sys.executable, "-m", "aerostat_ros.nodes.bringup", "--duration", "60"],
                            stdout=log, stderr=subprocess.STDOUT)
    try:
        end = time.monotonic() + 30
        while len(node_pids(log_path.read_text())) < len(STACK) and time.monotonic() < end:
            time.sleep(0.1)
        pids = node_pids(log_path.read_text())
        assert len(pids) == len(STACK)
        proc.kill()
        proc.wait()
        end = time.monotonic() + 15
        while any(alive(pid) for pid in pids) and time.monotonic() < end:
            time.sleep(0.1)
        orphans = [pid for pid in pids if alive(pid)]
    finally:
        for pid in node_pids(log_path.read_text()):
            if alive(pid):
                os.kill(pid, signal.SIGKILL)
        log.close()
    assert not orphans


def test_the_ready_banner_says_where_to_connect_from_the_files_and_the_plan(tmp_path):
    from aerostat_ros.stack import plan, ready_banner

    text = ready_banner(plan(1), ROOT / "config", Path("layout.json"))
    assert "MAVLink system 1 (/aerostat): QGroundControl, or mavproxy.py --master=udpin:127.0.0.1:14550" in text
    assert "MAVSDK on udpin://127.0.0.1:14540" in text
    assert "ws://127.0.0.1:8765" in text and "layout.json" in text
    assert "disarmed: arm from your ground station" in text and "Ctrl-C" in text
    fleet = ready_banner(plan(3, view=False), ROOT / "config", Path("layout.json"))
    assert "MAVLink system 3 (/aerostat3)" in fleet and "udpin://127.0.0.1:14542" in fleet and "ws://" not in fleet
    (tmp_path / "aerostat_mavlink_bridge.yaml").write_text(       # a file of its own: its links are the banner's
        "/**/aerostat_mavlink_bridge:\n  ros__parameters:\n    endpoints: ['udpin:127.0.0.1:15000']\n")
    assert "a ground station sending to udp 127.0.0.1:15000" in ready_banner(plan(1, view=False), tmp_path,
                                                                            Path("layout.json"))


def test_the_fleet_port_rule_collides_nowhere():
    from aerostat_ros.stack import GCS_PORT, offboard_port

    ports = [offboard_port(k) for k in range(1, 65)]
    assert ports[0] == 14540 and len(set(ports)) == 64 and GCS_PORT not in ports
    assert ports[9:11] == [14549, 14551]               # past the ground stations' port


def test_bringup_follows_spawned_vehicles_up_to_its_limit_and_says_why_not_beyond(capsys):
    import argparse

    from aerostat_ros.nodes.bringup import Fleet, default_follow_limit

    args = argparse.Namespace(vehicles=1, namespace="/aerostat", use_sim_time=True, view=False,
                              allocator_in_sim=False)
    procs = [("aerostat_sim", None), ("aerostat_allocator", None)]
    started = []

    def start(planned):
        started.append(planned.label)
        return planned.label, None

    fleet = Fleet(args, procs, follow_limit=2)
    own = {"aerostat": ("aerostat", "preset://demo_15m")}
    spawned = {f"b{k}": (f"b{k}", "preset://demo_15m") for k in range(1, 4)}
    fleet.follow({**own, **spawned}, start)
    assert sorted(fleet.vehicles) == ["aerostat", "b1", "b2"] and all("[b3]" not in s for s in started)
    out = capsys.readouterr().out
    assert "b3 spawned: not followed" in out and "--follow-limit 2" in out
    fleet.follow({**own, **spawned}, start)                        # said once
    assert "not followed" not in capsys.readouterr().out
    # the failing case: one followed vehicle deleted frees its place, and the one waiting longest takes it
    del spawned["b1"]
    spawned["b4"] = ("b4", "preset://demo_15m")
    fleet.follow({**own, **spawned}, start)
    assert sorted(fleet.vehicles) == ["aerostat", "b2", "b3"] and any("[b3]" in s for s in started)
    assert "b4 spawned: not followed" in capsys.readouterr().out
    assert default_follow_limit() >= 1


def test_the_stack_plan_for_one_vehicle_and_for_a_fleet():
    from aerostat_ros.stack import plan, ros_arguments

    one = plan(1)
    assert [p.node.name for p in one] == [n.name for n in STACK] and {p.namespace for p in one} == {"/aerostat"}
    assert [p.parameters["use_sim_time"] for p in one] == [False] + [True] * 5      # the sim owns the clock
    assert [p.node.name for p in plan(1, view=False)] == [n.name for n in STACK if n.name != "aerostat_viewer"]
    fleet = plan(3, preset="stratospheric")
    assert len(fleet) == 1 + 5 * 3                                   # apart, in a row to the east
    assert fleet[0].parameters["vehicles"] == ["aerostat1@0,0", "aerostat2@50,0", "aerostat3@100,0"]
    assert plan(2, spacing_m=0.0)[0].parameters["vehicles"] == ["aerostat1@0,0", "aerostat2@0,0"]
    bridges = [p for p in fleet if p.node.name == "aerostat_mavlink_bridge"]
    assert [b.parameters["system_id"] for b in bridges] == [1, 2, 3]
    assert bridges[2].parameters["endpoints"] == ["udpout:127.0.0.1:14550", "udpout:127.0.0.1:14542"]
    assert all(p.parameters["model_preset"] == "stratospheric" for p in fleet)
    assert [p.parameters["foxglove_port"] for p in fleet if p.node.name == "aerostat_viewer"] == [8765, 8766, 8767]
    estimators = [p for p in fleet if p.node.name == "aerostat_estimator"]
    assert [(e.namespace, e.parameters["frame_prefix"]) for e in estimators] == [
        (f"/aerostat{k}", f"aerostat{k}/") for k in (1, 2, 3)]
    args = ros_arguments(bridges[1], ROOT / "config")
    assert args[:2] == ["--ros-args", "--params-file"] and "__ns:=/aerostat2" in args
    assert "frame_prefix:=aerostat2/" in args
    assert "endpoints:=['udpout:127.0.0.1:14550','udpout:127.0.0.1:14541']" in args
    hosted = plan(2, allocator_in_sim=True)              # the allocators in the sim's process: no process of theirs
    assert "aerostat_allocator" not in [p.node.name for p in hosted] and len(hosted) == 1 + 4 * 2
    assert hosted[0].parameters["allocator_in_process"] is True
    assert f"allocator_params_file:={ROOT / 'config' / 'aerostat_allocator.yaml'}" in ros_arguments(hosted[0],
                                                                                                  ROOT / "config")
    assert [p.node.name for p in plan(1, allocator_in_sim=True)] == [n.name for n in STACK
                                                                     if n.name != "aerostat_allocator"]


def test_bringup_follows_a_spawn_and_a_delete(tmp_path):
    """A vehicle spawned through the standard interface gets its processes (a MAVLink bridge as system 2, on the
    next offboard port); deleted, they stop; the stack goes on."""
    import rclpy
    from simulation_interfaces.srv import DeleteEntity, SpawnEntity

    from aerostat_ros.stack import offboard_port
    from ros_helpers import Probe

    config, port = stack_config(tmp_path)
    gcs, second = GroundStation(port), GroundStation(offboard_port(2))
    log = open(tmp_path / "bringup.log", "w")
    proc = subprocess.Popen([sys.executable, "-m", "aerostat_ros.nodes.bringup", "--no-view", "--duration", "120",
                             "--config-dir", str(config)], stdout=log, stderr=subprocess.STDOUT)
    rclpy.init()
    probe = Probe("bringup_spawn_probe")
    try:
        assert gcs.wait_heartbeat(40) is not None
        req = SpawnEntity.Request(name="b2", uri="preset://demo_15m")
        req.initial_pose.pose.position.x = 60.0
        res = probe.call(SpawnEntity, "/aerostat/spawn_entity", req, timeout=30)
        assert res.result.result == res.result.RESULT_OK, res.result.error_message
        hb = second.wait_heartbeat(60)
        assert hb is not None and hb.get_srcSystem() == 2
        assert second.wait("ATTITUDE", 30, lambda m: m.get_srcSystem() == 2) is not None
        out = (tmp_path / "bringup.log").read_text()
        assert "[bringup] ready" in out and f"127.0.0.1:{port}" in out.split("[bringup] ready", 1)[1]
        assert "[bringup] b2 spawned: starting its processes (MAVLink system 2)" in out
        spawned = [int(pid) for pid in re.findall(r"\[bringup\] started \S+\[b2\] \(pid (\d+)\)", out)]
        assert len(spawned) == 4                                   # allocator, estimator, bridge, controller
        res = probe.call(DeleteEntity, "/aerostat/delete_entity", DeleteEntity.Request(entity="b2"), timeout=30)
        assert res.result.result == res.result.RESULT_OK, res.result.error_message

        def stopped():
            return "[bringup] b2 deleted: stopping its processes" in (tmp_path / "bringup.log").read_text() and \
                not any(alive(pid) for pid in spawned)
        end = time.monotonic() + 30
        while not stopped() and time.monotonic() < end:
            time.sleep(0.2)
        assert stopped()
        assert proc.poll() is None and gcs.wait_heartbeat(10) is not None      # the stack flies on
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=60) == 0
    finally:
        probe.destroy()
        rclpy.shutdown()
        gcs.close()
        second.close()
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        log.close()
        for pid in node_pids((tmp_path / "bringup.log").read_text()):
            if alive(pid):
                os.kill(pid, signal.SIGKILL)
    out = (tmp_path / "bringup.log").read_text()
    assert not any(alive(pid) for pid in node_pids(out)) and "exited with" not in out


@pytest.mark.parametrize("args, fix", [
    (["--preset", "demo_16m"], "use one of demo_15m, stratospheric"),
    (["--namespace", "aerostat"], "--namespace /aerostat"),
    (["--namespace", "/9lives"], "no ROS namespace"),
    (["--config-dir", "/nope"], "the folder of the parameter files"),
    (["--duration", "-5"], "0 (until Ctrl-C) or more"),
    (["--duration", "nan"], "0 (until Ctrl-C) or more"),
    (["--vehicles", "0"], "1 to 64"),
    (["--vehicles", "3", "--spacing", "-10"], "0 or more"),
    (["--follow-limit", "-1"], "0 to 63"),
])
def test_a_mistaken_argument_is_one_line_with_its_fix_and_nothing_starts(args, fix):
    run = subprocess.run([sys.executable, "-m", "aerostat_ros.nodes.bringup", *args], capture_output=True,
                         text=True, timeout=60)
    assert run.returncode == 2
    assert run.stdout == "" and len(run.stderr.strip().splitlines()) == 1 and fix in run.stderr, run.stderr


def test_a_config_folder_without_the_files_is_named_with_what_it_lacks(tmp_path):
    run = subprocess.run([sys.executable, "-m", "aerostat_ros.nodes.bringup", "--config-dir", str(tmp_path)],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and "lacks aerostat_sim.yaml" in run.stderr and run.stdout == ""


def test_nodes_stopped_during_their_start_print_no_traceback(tmp_path):
    """Stopped a second in, while the nodes still import numba: each ends quietly, by PID."""
    run = subprocess.run([sys.executable, "-m", "aerostat_ros.nodes.bringup", "--no-view", "--duration", "1"],
                         capture_output=True, text=True, timeout=120)
    out = run.stdout + run.stderr
    assert run.returncode == 0, out[-3000:]
    assert "Traceback" not in out and "KeyboardInterrupt" not in out, out[-3000:]
    assert not any(alive(pid) for pid in node_pids(out))


STOPPED_AT_START = """
import sys
import rclpy
from rclpy.node import Node
import aerostat_ros.nodes.runner as runner

made = runner.SimTime


def sim_time_then_stopped(node):
    t = made(node)
    rclpy.shutdown()       # what a SIGTERM's handler does, landing after the sim time and before the executor
    return t


runner.SimTime = sim_time_then_stopped
sys.exit(runner.run_node("stopped_at_start", lambda: Node("stopped_at_start")))
"""


def test_a_stop_that_lands_before_the_executor_is_made_ends_the_node_quietly(tmp_path):
    """The window the loaded run found: the context shut down after the node's sim time, before its executor (the
    executor's making failed with an RCLError, and its half-made object's collection printed a second traceback)."""
    run = subprocess.run([sys.executable, "-c", STOPPED_AT_START], capture_output=True, text=True, timeout=60,
                         cwd=tmp_path)
    assert run.returncode == 0, run.stderr[-3000:]
    assert "Traceback" not in run.stderr and "Exception ignored" not in run.stderr, run.stderr[-3000:]
