"""Benchmark of the aerostat_sim node across processes (not a test): prints figures, ends with one JSON line.

  physics rate and CPU share of the node process in real time at 200 Hz and 1 kHz physics;
  the factor achieved when paced at real_time_factor 2, and the largest in as-fast-as-possible mode
  (real_time_factor 0), 200 Hz physics, 50 Hz publishing in sim time, from the odometry stamps against wall time;
  the latency from a thrust command to the first odometry that reflects it (median, p95), in real time.
"""

import json
import os
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", "142")
os.environ.setdefault("ROS_LOG_DIR", str(Path(__file__).resolve().parents[1] / "log" / "ros"))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "test"))

import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_srvs.srv import Trigger  # noqa: E402

from ros_helpers import NodeProcess, Probe  # noqa: E402

TICKS = os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid):
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS


def stamp(m):
    return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9


def start(**params):
    params = {"start_armed": True, **params}       # the node starts disarmed; the benchmark flies
    args = []
    for k, v in params.items():
        args += ["-p", f"{k}:={str(v).lower() if isinstance(v, bool) else v}"]
    return NodeProcess("aerostat_ros.nodes.sim_node", args)


def cpu_share(probe, seconds=8.0, **params) -> float:
    """The sim's CPU share (of a core) over ``seconds`` at real time, started with ``params``, once its
    /diagnostics has come twice (the start's compile and the first publications behind it)."""
    sim = start(**params)
    try:
        probe.messages[DIAG] = []
        assert probe.wait_for(lambda: len(probe.messages[DIAG]) >= 2, 30)
        c0, w0 = cpu_seconds(sim.proc.pid), time.monotonic()
        probe.spin_for(seconds)
        return (cpu_seconds(sim.proc.pid) - c0) / (time.monotonic() - w0)
    finally:
        sim.stop()


def real_time_rate(probe, physics_hz, seconds=6.0):
    sim = start(physics_rate_hz=float(physics_hz))
    try:
        probe.messages[DIAG] = []
        assert probe.wait_for(lambda: len(probe.messages[DIAG]) >= 2, 30)
        c0, w0 = cpu_seconds(sim.proc.pid), time.monotonic()
        probe.spin_for(seconds)
        c1, w1 = cpu_seconds(sim.proc.pid), time.monotonic()
        values = {kv.key: kv.value for kv in probe.last(DIAG).status[0].values}
        return float(values["physics_rate_hz"]), (c1 - c0) / (w1 - w0), int(values["step_overruns"])
    finally:
        sim.stop()


def achieved_factor(probe, real_time_factor=0.0, seconds=6.0):
    """Sim seconds per wall second from the odometry stamps (real_time_factor 0: as fast as possible)."""
    sim = start(real_time_factor=real_time_factor, publish_rate_hz=50.0)
    try:
        probe.messages[ODOM] = []
        assert probe.wait_for(lambda: len(probe.messages[ODOM]) >= 50, 30)
        probe.spin_for(1.0)
        (w0, m0), n0 = probe.messages[ODOM][-1], len(probe.messages[ODOM])
        probe.spin_for(seconds)
        w1, m1 = probe.messages[ODOM][-1]
        received = len(probe.messages[ODOM]) - n0
        return (stamp(m1) - stamp(m0)) / (w1 - w0), received / (w1 - w0)
    finally:
        sim.stop()


def command_latency(probe, trials=30):
    sim = start(command_timeout_s=1000.0)
    pub = probe.node.create_publisher(JointState, "/aerostat/thrusters/command", 10)
    names = [f"thruster_{i}" for i in range(1, 5)]
    latencies = []
    try:
        assert probe.wait_for(lambda: probe.last(ODOM) is not None, 30)
        for _ in range(trials):
            pub.publish(JointState(name=names, position=[0.0] * 4, effort=[0.0] * 4))
            probe.call(Trigger, "/aerostat/sim/reset", Trigger.Request())
            probe.spin_for(0.3)
            n0 = len(probe.messages[ODOM])
            t0 = time.monotonic()
            pub.publish(JointState(name=names, position=[0.0, -1.0, 0.0, 1.0], effort=[0.0, 50.0, 0.0, 50.0]))

            def moved():
                return any(m.twist.twist.linear.x != 0.0 for _, m in probe.messages[ODOM][n0:])
            if probe.wait_for(moved, 5):
                t_first = next(t for t, m in probe.messages[ODOM][n0:] if m.twist.twist.linear.x != 0.0)
                latencies.append(t_first - t0)
    finally:
        sim.stop()
    latencies.sort()
    return statistics.median(latencies), latencies[int(0.95 * (len(latencies) - 1))], len(latencies)


ODOM, DIAG = "/aerostat/odom", "/diagnostics"


def main():
    rclpy.init()
    probe = Probe("bench_probe")
    probe.listen(Odometry, ODOM)
    probe.listen(DiagnosticArray, DIAG)
    try:
        r200, cpu200, over200 = real_time_rate(probe, 200)
        print(f"real time, 200 Hz physics: achieved {r200:.1f} Hz, CPU {100 * cpu200:.1f} % of a core, "
              f"{over200} overruns")
        r1k, cpu1k, over1k = real_time_rate(probe, 1000)
        print(f"real time, 1 kHz physics:  achieved {r1k:.1f} Hz, CPU {100 * cpu1k:.1f} % of a core, "
              f"{over1k} overruns")
        paced, _ = achieved_factor(probe, 2.0)
        print(f"paced at real_time_factor 2 (200 Hz physics): achieved {paced:.2f}")
        rtf, odom_hz = achieved_factor(probe)
        print(f"as fast as possible (200 Hz physics, 50 Hz sim-time publishing): real-time factor {rtf:.1f} "
              f"(odometry received at {odom_hz:.0f} msg/s wall)")
        med, p95, n = command_latency(probe)
        print(f"command -> first odometry reflecting it: median {1000 * med:.1f} ms, p95 {1000 * p95:.1f} ms "
              f"({n} trials)")
    finally:
        probe.destroy()
        rclpy.shutdown()
    print(json.dumps({
        "physics_rate_hz_at_200": round(r200, 1), "cpu_share_at_200": round(cpu200, 3),
        "physics_rate_hz_at_1000": round(r1k, 1), "cpu_share_at_1000": round(cpu1k, 3),
        "paced_factor_at_2": round(paced, 2), "max_real_time_factor": round(rtf, 1),
        "command_to_odom_latency_ms_median": round(1000 * med, 2),
        "command_to_odom_latency_ms_p95": round(1000 * p95, 2),
    }))


if __name__ == "__main__":
    main()
