"""Controller lock-step: the sim waits, after each published frame, for a thruster command stamped at or after
it (here from the example controller through the allocator), so a closed-loop run is deterministic and as fast
as the round trip allows.  Two runs give bit-identical odometry, whatever their /clock rate: between frames the
sim steps in chunks up to each /clock instant (clock_rate_hz), and that changes nothing of the physics."""

import math
import re
import sys

import pytest
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from rosgraph_msgs.msg import Clock

from aerostat_ros import contract
from ros_helpers import ROOT, NodeProcess, Probe, wait_status

SIM = contract.load("aerostat_sim")
ODOM = SIM.topic("odom").resolved
SIM_SECONDS = 10.0

pytestmark = [pytest.mark.integration, pytest.mark.usefixtures("ros")]


def closed_loop_run(tmp_path, tag, clock_rate_hz, in_process=False, allocator_file=None):
    """Odometry (sim time -> pose and twist) over SIM_SECONDS of a lock-step closed loop, the sim's diagnostics
    and the /clock stamps (ns).  ``in_process``: the allocator in the sim's process (allocator_in_process), with
    ``allocator_file`` its parameter file; the probe also keeps the thruster commands and diagnostics."""
    probe = Probe(f"lockstep_probe_{tag}")
    probe.listen(Odometry, ODOM, qos=1000)
    # the reader's history holds the whole run's /clock (up to 200 a sim second): a probe that takes them later than
    # they come (a loaded machine) loses none (a 1000-deep one lost 33 in a row beside two busy processes)
    probe.listen(Clock, "/clock", qos=int(SIM_SECONDS * 200 * 2))
    probe.listen(JointState, SIM.topic("thruster_command").resolved, qos=1000)
    from diagnostic_msgs.msg import DiagnosticArray
    probe.listen(DiagnosticArray, "/diagnostics")
    sim_args = ["-p", "controller_lockstep:=true", "-p", "start_armed:=true", "-p", "controller_timeout_s:=30.0",
                "-p", f"clock_rate_hz:={clock_rate_hz}"]
    if in_process:
        sim_args += ["-p", "allocator_in_process:=true"]
        sim_args += ["-p", f"allocator_params_file:={allocator_file}"] if allocator_file else []
        sim_args += ["-p", "mode:=pseudo_inverse"]     # the sim's own arguments do not reach its allocator
        procs = [NodeProcess("aerostat_ros.nodes.sim_node", sim_args, tmp_path / f"sim{tag}.log")]
    else:
        procs = [NodeProcess("aerostat_ros.nodes.sim_node", sim_args, tmp_path / f"sim{tag}.log"),
                 NodeProcess("aerostat_ros.nodes.allocator_node", ["-p", "use_sim_time:=true"],
                             tmp_path / f"alloc{tag}.log")]
    controller = None
    try:
        # the loop starts once everyone is there: the sim's first frame waits for the first command
        assert probe.wait_for(lambda: probe.messages[ODOM], 20), procs[0].output()
        import subprocess
        controller = subprocess.Popen([sys.executable, str(ROOT / "examples" / "cruise_controller.py"), "--ros-args",
                                       "-p", "use_sim_time:=true"], stdout=open(tmp_path / f"ctl{tag}.log", "w"),
                                      stderr=subprocess.STDOUT)

        def sim_t(m):
            return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9

        assert probe.wait_for(lambda: sim_t(probe.messages[ODOM][-1][1]) >= SIM_SECONDS, 90), procs[0].output()
        # the statuses of the whole run: published after its last frame (both nodes on sim time)
        values = wait_status(probe, "aerostat_sim", SIM_SECONDS)
        values["allocator"] = wait_status(probe, "aerostat_allocator", SIM_SECONDS)
        if in_process:                                       # its parameters, through its own services
            from rcl_interfaces.srv import GetParameters
            names = ["max_rate_limit_interval_s", "mode", "use_sim_time"]
            got = probe.call(GetParameters, "/aerostat/aerostat_allocator/get_parameters",
                             GetParameters.Request(names=names))
            values["allocator_parameters"] = {n: [v.double_value, v.string_value, v.bool_value][k]
                                              for k, (n, v) in enumerate(zip(names, got.values))}
    finally:
        if controller is not None:
            controller.terminate()
            controller.wait(10)
        for p in reversed(procs):
            p.stop()
        probe.destroy()
    frames = {}
    for _, m in probe.messages[ODOM]:
        t = round(sim_t(m), 6)
        if t <= SIM_SECONDS:
            p, tw = m.pose.pose, m.twist.twist
            frames[t] = (p.position.x, p.position.y, p.position.z, p.orientation.w, p.orientation.z,
                         tw.linear.x, tw.linear.z, tw.angular.y, tw.angular.z)
    clocks = [m.clock.sec * 1_000_000_000 + m.clock.nanosec for _, m in probe.messages["/clock"]]
    values["commands"] = len(probe.messages[SIM.topic("thruster_command").resolved])
    return frames, values, clocks


def test_two_closed_loop_runs_in_lockstep_give_bit_identical_odometry_and_clock_at_its_rate(tmp_path):
    first, diag1, clocks1 = closed_loop_run(tmp_path, "a", 100.0)
    second, diag2, clocks2 = closed_loop_run(tmp_path, "b", 200.0)     # the physics rate: every step
    common = sorted(set(first) & set(second))
    assert len(common) >= 0.9 * SIM_SECONDS * 50          # nearly every 50 Hz frame seen in both runs
    assert all(first[t] == second[t] for t in common)      # bit for bit
    assert diag1["controller_timeouts"] == diag2["controller_timeouts"] == "0"
    late = first[common[-1]]
    assert late[5] > 0.3                                    # the controller did fly it forward
    assert all(math.isfinite(v) for v in late)
    # /clock: never backwards; at clock_rate_hz (100 Hz: every 10 ms, a frame every 20 ms among them) ...
    assert clocks1 == sorted(clocks1) and clocks2 == sorted(clocks2)
    steps1, steps2 = ({c // 5_000_000 for c in clocks if c % 5_000_000 == 0} for clocks in (clocks1, clocks2))
    assert steps1 and all(k % 2 == 0 for k in steps1)              # every /clock on the 100 Hz grid
    # each frame has its /clock (the last may be in flight).  The sim's /clock writer keeps 1000 samples: a probe
    # starved of the CPU (one core, beside the sim, allocator and controller) can miss a block of them, so these
    # count what arrived: a 100 Hz clock has no odd 5 ms step at all
    frames = {4 * round(t / 0.02) for t in common[:-5]}
    assert len(frames & steps1) >= 0.9 * len(frames)
    # ... and at 200 Hz (the physics rate) every step, the odd 5 ms ones too (767 of 1000 came, pinned to one core)
    assert sum(1 for k in steps2 if k % 2) >= 0.5 * SIM_SECONDS * 100



def test_the_allocator_in_the_sims_process_flies_the_same_loop_bit_for_bit(tmp_path):
    """allocator_in_process: the same closed loop, the command handed to the vehicle in-process; still published
    for observers, the allocator's own parameter file applied and the sim's arguments kept from it."""
    separate, _, _ = closed_loop_run(tmp_path, "s", 100.0)
    params = tmp_path / "allocator.yaml"
    params.write_text("/**/aerostat_allocator:\n  ros__parameters:\n    max_rate_limit_interval_s: 2.5\n")
    hosted, diag, _ = closed_loop_run(tmp_path, "h", 100.0, in_process=True, allocator_file=params)
    common = sorted(set(separate) & set(hosted))
    assert len(common) >= 0.9 * SIM_SECONDS * 50
    assert all(separate[t] == hosted[t] for t in common)       # the same physics, bit for bit
    assert diag["controller_timeouts"] == "0"
    assert diag["allocator"]["mode"] == "constrained"            # not the sim's mode:=pseudo_inverse
    assert diag["allocator_parameters"] == {"max_rate_limit_interval_s": 2.5, "mode": "constrained",
                                            "use_sim_time": True}
    assert int(diag["allocator"]["requests_accepted"]) >= 0.9 * SIM_SECONDS * 50
    assert diag["commands"] >= 0.9 * SIM_SECONDS * 50            # observers still see every command


@pytest.mark.parametrize("content, reason", [
    (None, "'allocator_params_file': .* cannot be read"),
    ("a: [\n", "'allocator_params_file': .*Couldn't parse params file"),
    ("/**/aerostat_allocator:\n  ros__parameters:\n    mode: bogus\n",
     "'mode': one of 'constrained', 'pseudo_inverse'; got 'bogus'"),
    ("/**/aerostat_allocator:\n  ros__parameters:\n    force_weight: .nan\n", "'force_weight': .*out of range"),
])
def test_a_bad_allocator_parameter_file_stops_the_sim_with_a_reason(tmp_path, content, reason):
    path = tmp_path / "allocator.yaml"
    if content is not None:
        path.write_text(content)
    sim = NodeProcess("aerostat_ros.nodes.sim_node", ["-p", "allocator_in_process:=true",
                                                     "-p", f"allocator_params_file:={path}"], tmp_path / "sim_bad.log")
    try:
        assert sim.proc.wait(timeout=30) == 2, sim.output()
    finally:
        sim.stop()
    assert re.search("cannot start: parameter " + reason, sim.output()), sim.output()


EST_ODOM = contract.load("aerostat_estimator").topic("odom_estimate").resolved


def run_on_the_estimate(tmp_path, tag):
    """The reference controller holding station on the estimator's estimate, in the controller lock-step, over
    SIM_SECONDS: the truth's and the estimate's frames by stamp, and the sim's diagnostics.  The controller holds
    before the sim starts; the sim's first frame carries no IMU sample yet and waits out controller_timeout_s once,
    which also lets every subscription match; before the estimator aligns, its no-state odometry is answered with
    zero requests.  What keeps it repeatable: the estimate depends on the readings alone (the fusion horizon), the
    sim sends a frame's sensors after the rest of it and the allocator the achieved wrench before the command, so
    the controller has the frame's swing and the last achieved wrench when the estimate comes."""
    from geometry_msgs.msg import PoseStamped
    from diagnostic_msgs.msg import DiagnosticArray

    ctl_topic = contract.load("aerostat_controller").topic("position_setpoint").resolved
    probe = Probe(f"lockstep_estimate_probe_{tag}")
    probe.listen(Odometry, ODOM, qos=1000)
    probe.listen(Odometry, EST_ODOM, qos=1000)
    probe.listen(DiagnosticArray, "/diagnostics")
    sim_time = ["-p", "use_sim_time:=true"]
    procs = [NodeProcess("aerostat_ros.nodes.allocator_node", sim_time, tmp_path / f"alloc{tag}.log"),
             NodeProcess("aerostat_ros.nodes.estimator_node", sim_time, tmp_path / f"est{tag}.log"),
             NodeProcess("aerostat_ros.nodes.controller_node", sim_time, tmp_path / f"ctl{tag}.log")]
    try:
        pub = probe.node.create_publisher(PoseStamped, ctl_topic, 10)
        assert probe.wait_for(lambda: pub.get_subscription_count() >= 1, 30), procs[2].output()
        sp = PoseStamped()
        sp.header.frame_id = "odom"
        sp.pose.orientation.w = 1.0
        pub.publish(sp)
        assert probe.wait_for(lambda: "holding position" in procs[2].output(), 10), procs[2].output()
        procs.append(NodeProcess("aerostat_ros.nodes.sim_node",
                                 ["-p", "controller_lockstep:=true", "-p", "start_armed:=true",
                                  "-p", "controller_timeout_s:=3.0", "-p", "wind_speed_mps:=1.5",
                                  "-p", "wind_from_deg:=90.0"], tmp_path / f"sim{tag}.log"))

        def sim_t(m):
            return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9

        assert probe.wait_for(lambda: probe.messages[ODOM] and sim_t(probe.messages[ODOM][-1][1]) >= SIM_SECONDS,
                              120), procs[-1].output()[-3000:]
        values = wait_status(probe, "aerostat_sim", SIM_SECONDS)              # after the last frame
        values["controller"] = wait_status(probe, "aerostat_controller", SIM_SECONDS)
    finally:
        for p in reversed(procs):
            p.stop()
        probe.destroy()

    def frames_of(topic):
        out = {}
        for _, m in probe.messages[topic]:
            t = round(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, 6)
            p, tw = m.pose.pose, m.twist.twist
            if t <= SIM_SECONDS:
                out[t] = (p.position.x, p.position.y, p.position.z, p.orientation.w, p.orientation.z,
                          tw.linear.x, tw.angular.z, m.pose.covariance[0])
        return out

    return frames_of(ODOM), frames_of(EST_ODOM), values


def test_with_the_estimator_in_the_loop_two_lockstep_runs_are_bit_identical(tmp_path):
    truth1, est1, diag1 = run_on_the_estimate(tmp_path, "e1")
    truth2, est2, diag2 = run_on_the_estimate(tmp_path, "e2")
    common = sorted(set(truth1) & set(truth2))
    assert len(common) >= 0.9 * SIM_SECONDS * 50
    assert all(truth1[t] == truth2[t] for t in common)               # the physics, bit for bit
    shared = sorted(set(est1) & set(est2))
    assert len(shared) >= 0.9 * SIM_SECONDS * 50
    assert all(est1[t] == est2[t] for t in shared)                   # and the estimate it flew on
    assert diag1["controller_timeouts"] == diag2["controller_timeouts"] == "1"     # the first frame alone
    aligned = [t for t in shared if est1[t][-1] > 0.0]
    assert aligned and aligned[0] < 0.5
    assert int(diag1["controller"]["odometry_without_state"]) >= 5   # answered before alignment
    late = [t for t in common if t > 5.0]
    assert max(math.hypot(truth1[t][0], truth1[t][1]) for t in late) < 6.0       # it held station on the estimate
