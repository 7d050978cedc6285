"""aerostat-record and aerostat-plot: a 60 s sim-time run recorded to MCAP and read back with an independent reader
(mcap + mcap-ros2-support's own CDR decoder, not rclpy): every topic the sim publishes is there with its count,
stamps monotonic, values equal to what a subscriber received; the plots come from the file; bad files are clear
errors."""

import signal

import numpy as np
import pytest
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from aerostat_ros import contract
from aerostat_ros.cli import plot
from aerostat_ros.recording.msgdefs import field_types, full_definition
from aerostat_ros.parameters.sensors import PARAMS as SENSOR_PARAMS
from ros_helpers import NodeProcess, Probe

SIM = contract.load("aerostat_sim")
SENSOR_RATES = {p.name: p.default for p in SENSOR_PARAMS if p.name.endswith("_rate_hz")}
STEPS = 200                                 # physics steps per step call: 1 s of sim time, one published frame
CALLS = 60

pytestmark = [pytest.mark.integration, pytest.mark.usefixtures("ros")]


def test_message_definitions_carry_every_dependency_once():
    text = full_definition("nav_msgs/msg/Odometry")
    deps = [line[5:] for line in text.splitlines() if line.startswith("MSG: ")]
    assert len(deps) == len(set(deps))
    assert {"std_msgs/Header", "geometry_msgs/PoseWithCovariance", "geometry_msgs/Vector3",
            "builtin_interfaces/Time"} <= set(deps)
    assert field_types("int32 A=1\nfloat64[36] c\nHeader h\nstring<=5 s\n", "std_msgs") == ["std_msgs/Header"]
    with pytest.raises(FileNotFoundError, match="no definition"):
        full_definition("nope_msgs/msg/Nothing")


@pytest.fixture(scope="module")
def recorded(ros, tmp_path_factory, request):
    """A 60 s lock-step run of the sim with the recorder on; (path, what the probe got)."""
    d = tmp_path_factory.mktemp("record")
    path = d / "run.mcap"
    recorder = NodeProcess("aerostat_ros.nodes.recorder_node", ["-p", f"output:={path}"],
                           d / "recorder.log")
    sim = NodeProcess("aerostat_ros.nodes.sim_node", ["-p", "lockstep:=true", "-p", f"lockstep_steps:={STEPS}",
                                                      "-p", "start_armed:=true", "-p", "command_timeout_s:=1000.0"],
                      d / "sim.log")
    request.addfinalizer(sim.stop)
    request.addfinalizer(recorder.stop)
    probe = Probe("record_probe")
    odom = SIM.topic("odom").resolved
    probe.listen(Odometry, odom, qos=1000)
    published = [t.resolved for t in SIM.topics.values() if t.direction == "publish"]
    assert probe.wait_for(lambda: probe.node.count_publishers(odom) >= 1 and probe.node.count_subscribers(odom) >= 2
                          and all(probe.node.count_subscribers(n) >= 1 for n in published), 30), recorder.output()
    probe.spin_for(1.0)                     # matched both ways (the sim's writers see the recorder's readers)
    cmd = probe.node.create_publisher(JointState, SIM.topic("thruster_command").resolved, 10)
    probe.wait_for(lambda: cmd.get_subscription_count() >= 1, 10)
    cmd.publish(JointState(name=list(SIM.topic("thruster_command").joints), position=[0.0, -1.5708, 0.0, 1.5708],
                           effort=[0.0, 25.0, 0.0, 25.0]))          # 50 N forward: the run has something to show
    probe.spin_for(0.5)
    for _ in range(CALLS):      # paced: each call bursts 200 /clock messages (the recorder's speed: the benchmark)
        assert probe.call(Trigger, SIM.service("step").resolved, Trigger.Request()).success
        probe.spin_for(0.1)
    assert probe.wait_for(lambda: sum(1 for _, m in probe.messages[odom] if m.header.stamp.sec >= CALLS) >= 1, 20)
    probe.spin_for(1.0)
    recorder.proc.send_signal(signal.SIGINT)
    recorder.proc.wait(timeout=20)
    got = [m for _, m in probe.messages[odom]]
    probe.destroy()
    sim.stop()
    return path, got, recorder.output()


def read_all(path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        qos = {c.topic: c.metadata.get("offered_qos_profiles", "") for c in summary.channels.values()}
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            out.setdefault(channel.topic, []).append((message.log_time, decoded))
        profile = reader.get_header().profile
    return out, qos, profile


def stamp_s(m):
    """A message's stamp, s (a TFMessage's: its first transform's)."""
    header = m.transforms[0].header if hasattr(m, "transforms") else m.header
    return header.stamp.sec + 1e-9 * header.stamp.nanosec


def test_every_sim_topic_is_recorded_with_its_count_in_order_and_equal_to_what_was_published(recorded):
    path, got, log = recorded
    assert "lost 0" in log, log[-1500:]
    messages, qos, profile = read_all(path)
    assert profile == "ros2"
    frames = CALLS                                           # a lock-step call publishes its last frame
    for key, t in SIM.topics.items():
        if t.direction != "publish" or key in ("armed", "fault", "diagnostics", "sensor_status"):   # wall clock
            continue
        name = t.resolved
        assert name in messages, (name, sorted(messages))
        if key == "clock":
            times = [m.clock.sec + 1e-9 * m.clock.nanosec for _, m in messages[name]]
            assert sum(1 for s in times if s > 0) == CALLS * STEPS          # every physics step in lock-step
            assert all(b > a for a, b in zip(times, times[1:]))
            continue
        if key == "tf_static":                               # latched, once: a replay has it
            assert [len(m.transforms) for _, m in messages[name]] == [8]        # 4 thrusters, 4 sensors
            continue
        times = [stamp_s(m) if hasattr(m, "header") or hasattr(m, "transforms") else 1e-9 * log_time
                 for log_time, m in messages[name]]            # an unstamped one (power/flow): its log time
        if t.rate in SENSOR_RATES:                           # a sensor: every sample, at its own rate
            rate = SENSOR_RATES[t.rate]
            assert np.allclose(np.diff(times), 1.0 / rate), name
            assert sum(1 for s in times if s > 0) == pytest.approx(CALLS * STEPS / 200.0 * rate, abs=1), name
            assert "reliability" in qos[name]
            continue
        assert sum(1 for s in times if s > 0) == frames, (name, len(times))
        assert all(b >= a for a, b in zip(times, times[1:]))
        assert "reliability" in qos[name]
    log_times = [lt for lt, _ in messages[SIM.topic("odom").resolved]]
    assert all(b >= a for a, b in zip(log_times, log_times[1:]))
    assert max(log_times) <= (CALLS + 1) * 1e9                              # log times are sim time
    # the file spans sim time alone: every message of every topic; the recorder's own status (about the recording,
    # published from before the sim's clock) is not in it
    assert not [m for _, m in messages["/diagnostics"] if any(s.name == "aerostat_recorder" for s in m.status)]
    assert max(lt for topic in messages.values() for lt, _ in topic) <= (CALLS + 1) * 1e9
    recorded_odom = {stamp_s(m): m for _, m in messages[SIM.topic("odom").resolved]}
    compared = 0
    for m in got:
        r = recorded_odom.get(stamp_s(m))
        if r is None:
            continue
        a, b = m.pose.pose.position, r.pose.pose.position
        assert (a.x, a.y, a.z) == (b.x, b.y, b.z)
        assert m.twist.twist.linear.x == r.twist.twist.linear.x
        compared += 1
    assert compared >= frames
    assert got[-1].twist.twist.linear.x > 0.05                              # it flew forward
    assert messages[SIM.topic("armed").resolved][0][1].data is True        # the latched status, too


def test_aerostat_plot_draws_the_run_and_refuses_bad_files(recorded, tmp_path, capsys):
    path, _, _ = recorded
    assert plot.main([str(path), "--out", str(tmp_path / "plots")]) == 0
    for name in ("longitudinal.png", "lateral.png", "thrust_tension.png", "track.png"):
        assert (tmp_path / "plots" / name).stat().st_size > 10_000
    assert "odometry samples" in capsys.readouterr().out
    text = tmp_path / "notes.mcap"
    text.write_text("this is not a recording\n")
    truncated = tmp_path / "cut.mcap"
    truncated.write_bytes(path.read_bytes()[: len(path.read_bytes()) // 3])
    for bad in (text, truncated, tmp_path / "missing.mcap"):
        assert plot.main([str(bad), "--out", str(tmp_path / "x")]) == 2
        err = capsys.readouterr().err
        assert "aerostat-plot: error:" in err and "Traceback" not in err
    assert plot.main([str(path), "--namespace", "/other", "--out", str(tmp_path / "y")]) == 2
    assert "no odometry" in capsys.readouterr().err
    for bad in ("nan", "-5", "0"):
        assert plot.main([str(path), "--thrust-max-n", bad, "--out", str(tmp_path / "z")]) == 2
        assert "--thrust-max-n must be a positive number" in capsys.readouterr().err


def test_a_study_writes_its_runs_as_mcap_that_reads_back_as_it_ran(tmp_path, capsys):
    from aerostat_ros.cli import study
    from aerostat_ros.model.integrate import simulate
    from aerostat_ros.model.params import preset
    from aerostat_ros.studies.responses import DT_S, OUTPUT_DT_S

    assert study.main(["responses", "--case", "zero-state", "--duration", "20", "--mcap", "--executor", "serial",
                       "--no-progress", "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    path = tmp_path / "zero_state.mcap"
    run = plot.read_run(path, "/run_2")                       # X_T = 100 N
    t, u = run["u"]
    expected = simulate(preset("demo_15m"), None, [100.0, 0, 0, 0, 0, 0], duration_s=20.0, dt=DT_S,
                        output_dt=OUTPUT_DT_S)
    assert len(t) == len(expected.t)
    assert max(abs(a - b) for a, b in zip(u, expected["u"])) < 1e-12
    assert "tension_n" in run and "swing_deg" in run
    messages, _, profile = read_all(path)
    assert profile == "ros2" and {"/run_1/odom", "/run_2/odom", "/run_1/wind"} <= set(messages)


def test_a_message_s_own_stamp_is_read_from_its_cdr_and_nonsense_is_none():
    from builtin_interfaces.msg import Time
    from nav_msgs.msg import Odometry
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import Bool

    from aerostat_ros.nodes.cdr import stamp_ns
    from aerostat_ros.nodes.recorder_node import leading_stamp

    odom = Odometry()
    odom.header.stamp.sec, odom.header.stamp.nanosec = 12, 345
    assert stamp_ns(serialize_message(odom)) == 12_000_000_345
    assert stamp_ns(serialize_message(Clock(clock=Time(sec=3, nanosec=7)))) == 3_000_000_007
    assert leading_stamp(Odometry) and leading_stamp(Clock) and not leading_stamp(Bool)
    data = bytearray(serialize_message(odom))
    assert stamp_ns(bytes(data[:10])) is None                      # too short
    data[1] = 0                                                   # big-endian encapsulation
    assert stamp_ns(bytes(data)) is None
    odom.header.stamp.sec = -5
    assert stamp_ns(serialize_message(odom)) is None


def test_help_prints_the_parameters_and_records_nothing_and_an_existing_file_is_kept(tmp_path):
    import subprocess
    import sys

    run = subprocess.run([sys.executable, "-m", "aerostat_ros.nodes.recorder_node", "--help"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0 and "usage: aerostat-record" in run.stdout and "overwrite" in run.stdout
    assert not (tmp_path / "runs").exists()                      # --help started no recording
    existing = tmp_path / "flight.mcap"
    existing.write_bytes(b"an earlier recording")
    run = subprocess.run([sys.executable, "-m", "aerostat_ros.nodes.recorder_node", "--ros-args", "-p",
                          f"output:={existing}"], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and "exists" in run.stderr and "overwrite:=true" in run.stderr, run.stderr
    assert existing.read_bytes() == b"an earlier recording"


def test_a_full_disk_is_reported_counted_and_the_recorder_ends_cleanly(ros, tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray

    from ros_helpers import diagnostic_values

    recorder = NodeProcess("aerostat_ros.nodes.recorder_node", ["-p", "output:=/dev/full", "-p", "overwrite:=true"],
                           tmp_path / "recorder.log")          # /dev/full: every write fails with ENOSPC
    sim = NodeProcess("aerostat_ros.nodes.sim_node", ["-p", "lockstep:=true", "-p", f"lockstep_steps:={STEPS}"],
                      tmp_path / "sim.log")
    probe = Probe("full_disk_probe")
    try:
        probe.listen(DiagnosticArray, "/diagnostics", 100)
        odom = SIM.topic("odom").resolved
        assert probe.wait_for(lambda: probe.node.count_subscribers(odom) >= 1, 30), recorder.output()
        def refused():
            values = diagnostic_values(probe, "aerostat_recorder")
            return values and "No space left" in values.get("write_error", "") and int(values["not_written"]) > 0

        # step until the writer's first chunk has met the full disk: a few MB, once the recorder has matched the
        # sim's topics (on a loaded machine discovery takes longer, so the count of steps is not fixed)
        for _ in range(400):
            probe.call(Trigger, SIM.service("step").resolved, Trigger.Request())
            probe.spin_for(0.05)
            if refused():
                break
        assert probe.wait_for(refused, 30), recorder.output()
        recorder.proc.send_signal(signal.SIGINT)
        recorder.proc.wait(timeout=20)
        out = recorder.output()
        assert recorder.proc.returncode == 0 and "Traceback" not in out, out
        assert "cannot write /dev/full" in out and "is not whole" in out
    finally:
        probe.destroy()
        sim.stop()
        recorder.stop()
