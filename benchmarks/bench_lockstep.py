"""Benchmark of the controller lock-step (a benchmark, not a test): sim (controller_lockstep, 200 Hz physics,
50 Hz frames, /clock at its default 100 Hz of sim time), allocator (use_sim_time) and the example controller
(examples/cruise_controller.py), each its own process, or the allocator in the sim's process
(allocator_in_process: the controller's wrench then takes one hop to the physics, not two).  Prints the
closed-loop real-time factor (sim seconds per wall second) over SIM_SECONDS, the frames per second, the time-outs
and each process's CPU time per frame; goal >= 20.

Four runs: each layout with the example controller on use_sim_time:=true (as bringup starts a node: rclpy then
takes every /clock as a callback) and without (it needs none: it stamps each request with the odometry it
answers).  The real-time factor comes from the sim's own /diagnostics (sim time in the stamp, about once a wall
second), so the benchmark adds no subscriber to the loop's topics.  Ends with one JSON line."""

import json
import subprocess
import sys

from ros_bench_env import ROOT, cpu_seconds  # noqa: E402  (first: the environment and the test helpers)

import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402

from ros_helpers import NodeProcess, Probe, diagnostic_values  # noqa: E402

SIM_SECONDS = 120.0
FRAME_HZ = 50.0
DIAG = "/diagnostics"


def sim_report(probe):
    """(wall time received, sim time) of the sim's latest /diagnostics, or None."""
    for wall, msg in reversed(probe.messages[DIAG]):
        if msg.status and msg.status[0].name == "aerostat_sim":
            return wall, msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
    return None


def closed_loop(probe, log_dir, controller_sim_time: bool, in_process: bool) -> dict:
    tag = ("sim_time" if controller_sim_time else "stamps") + ("_in_process" if in_process else "")
    probe.messages[DIAG] = []
    sim_args = ["-p", "controller_lockstep:=true", "-p", "start_armed:=true"]
    if in_process:
        procs = [NodeProcess("aerostat_ros.nodes.sim_node", sim_args + ["-p", "allocator_in_process:=true"],
                             log_dir / f"sim_{tag}.log")] * 2
    else:
        procs = [NodeProcess("aerostat_ros.nodes.sim_node", sim_args, log_dir / f"sim_{tag}.log"),
                 NodeProcess("aerostat_ros.nodes.allocator_node", ["-p", "use_sim_time:=true"],
                             log_dir / f"allocator_{tag}.log")]
    ctl = subprocess.Popen([sys.executable, str(ROOT / "examples" / "cruise_controller.py"), "--ros-args",
                            "-p", f"use_sim_time:={str(controller_sim_time).lower()}"],
                           stdout=open(log_dir / f"controller_{tag}.log", "w"), stderr=subprocess.STDOUT)
    try:
        if not probe.wait_for(lambda: (sim_report(probe) or (0, 0))[1] > 2.0, 60):
            raise SystemExit("the closed loop did not start: " + procs[0].output()[-2000:])
        pids = {"sim": procs[0].proc.pid, "allocator": procs[1].proc.pid, "controller": ctl.pid}
        c0 = {k: cpu_seconds(pid) for k, pid in pids.items()}
        w0, t0 = sim_report(probe)
        probe.wait_for(lambda: sim_report(probe)[1] >= t0 + SIM_SECONDS, 600)
        w1, t1 = sim_report(probe)
        frames = (t1 - t0) * FRAME_HZ
        cpu_ms = {k: 1000 * (cpu_seconds(pid) - c0[k]) / frames for k, pid in pids.items()}
        values = diagnostic_values(probe, "aerostat_sim")
    finally:
        ctl.terminate()
        ctl.wait(10)
        for p in reversed(procs):
            p.stop()
    if in_process:
        cpu_ms.pop("allocator")                 # the sim's process: counted there
    return {"controller_use_sim_time": controller_sim_time, "allocator_in_process": in_process,
            "closed_loop_real_time_factor": round((t1 - t0) / (w1 - w0), 2),
            "frames_per_s": round(frames / (w1 - w0), 1), "sim_seconds": round(t1 - t0, 3),
            "controller_timeouts": values.get("controller_timeouts"),
            "cpu_ms_per_frame": {k: round(v, 3) for k, v in cpu_ms.items()}}


def main():
    log_dir = ROOT / "log" / "bench_lockstep"
    log_dir.mkdir(parents=True, exist_ok=True)
    rclpy.init()
    probe = Probe("bench_lockstep_probe")
    probe.listen(DiagnosticArray, DIAG)
    runs = []
    try:
        for controller_sim_time, in_process in ((True, False), (False, False), (True, True), (False, True)):
            r = closed_loop(probe, log_dir, controller_sim_time, in_process)
            runs.append(r)
            print(f"controller lock-step, {'sim+allocator, controller: 2' if in_process else '3'} processes, the "
                  f"controller {'with' if controller_sim_time else 'without'}"
                  f" use_sim_time: {r['sim_seconds']:.1f} s of sim time: real-time factor "
                  f"{r['closed_loop_real_time_factor']:.1f} (goal >= 20), {r['frames_per_s']:.0f} frames/s, "
                  f"time-outs {r['controller_timeouts']}; CPU per frame: "
                  + ", ".join(f"{k} {v:.2f} ms" for k, v in r["cpu_ms_per_frame"].items()))
    finally:
        probe.destroy()
        rclpy.shutdown()
    print(json.dumps({"runs": runs}))


if __name__ == "__main__":
    main()
