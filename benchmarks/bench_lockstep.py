"""Benchmark of the controller lock-step (a benchmark, not a test): sim (controller_lockstep, 200 Hz physics,
50 Hz frames), allocator and the example controller (examples/cruise_controller.py), each its own process, all on
sim time.  Prints the closed-loop real-time factor (sim seconds per wall second) over SIM_SECONDS, the frames and
the time-outs; goal >= 20.  Ends with one JSON line."""

import json
import subprocess
import sys
import time

from ros_bench_env import ROOT, cpu_seconds  # noqa: E402  (first: the environment and the test helpers)

import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402

from aerostat_ros import contract  # noqa: E402
from ros_helpers import NodeProcess, Probe, diagnostic_values  # noqa: E402

SIM_SECONDS = 120.0
ODOM = contract.load("aerostat_sim").topic("odom").resolved


def sim_time(m):
    return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9


def main():
    log_dir = ROOT / "log" / "bench_lockstep"
    log_dir.mkdir(parents=True, exist_ok=True)
    rclpy.init()
    probe = Probe("bench_lockstep_probe")
    probe.listen(Odometry, ODOM, qos=100)
    probe.listen(DiagnosticArray, "/diagnostics")
    procs = [NodeProcess("aerostat_ros.nodes.sim_node", ["-p", "controller_lockstep:=true", "-p", "start_armed:=true"],
                         log_dir / "sim.log"),
             NodeProcess("aerostat_ros.nodes.allocator_node", ["-p", "use_sim_time:=true"], log_dir / "allocator.log")]
    ctl = subprocess.Popen([sys.executable, str(ROOT / "examples" / "cruise_controller.py"), "--ros-args",
                            "-p", "use_sim_time:=true"], stdout=open(log_dir / "controller.log", "w"),
                           stderr=subprocess.STDOUT)
    try:
        if not probe.wait_for(lambda: probe.messages[ODOM] and sim_time(probe.messages[ODOM][-1][1]) > 2.0, 60):
            raise SystemExit("the closed loop did not start: " + procs[0].output()[-2000:])
        pids = {"sim": procs[0].proc.pid, "allocator": procs[1].proc.pid, "controller": ctl.pid}
        c0 = {k: cpu_seconds(pid) for k, pid in pids.items()}
        t0, w0 = sim_time(probe.messages[ODOM][-1][1]), time.monotonic()
        probe.wait_for(lambda: sim_time(probe.messages[ODOM][-1][1]) >= t0 + SIM_SECONDS, 600)
        t1, w1 = sim_time(probe.messages[ODOM][-1][1]), time.monotonic()
        cpu_ms = {k: 1000 * (cpu_seconds(pid) - c0[k]) / ((t1 - t0) * 50) for k, pid in pids.items()}
        probe.spin_for(1.2)
        values = diagnostic_values(probe, "aerostat_sim")
    finally:
        ctl.terminate()
        ctl.wait(10)
        for p in reversed(procs):
            p.stop()
        probe.destroy()
        rclpy.shutdown()
    rtf = (t1 - t0) / (w1 - w0)
    frames = (t1 - t0) * 50
    print(f"controller lock-step, 3 processes (sim, allocator, controller): {t1 - t0:.1f} s of sim time in "
          f"{w1 - w0:.2f} s: real-time factor {rtf:.1f} (goal >= 20), {frames / (w1 - w0):.0f} frames/s, "
          f"time-outs {values.get('controller_timeouts')}")
    print("CPU per frame: " + ", ".join(f"{k} {v:.2f} ms" for k, v in cpu_ms.items()))
    print(json.dumps({"closed_loop_real_time_factor": round(rtf, 2), "frames_per_s": round(frames / (w1 - w0), 1),
                      "sim_seconds": round(t1 - t0, 3), "controller_timeouts": values.get("controller_timeouts"),
                      "cpu_ms_per_frame": {k: round(v, 3) for k, v in cpu_ms.items()}}))


if __name__ == "__main__":
    main()
