"""Benchmark of the pace the whole stack keeps (a benchmark, not a test): `aerostat-bringup --no-view` (sim,
allocator, estimator, MAVLink bridge, controller as processes) with the sim's real_time_factor set to each of
FACTORS in turn, armed and holding station at the origin (a position setpoint to the controller); prints the
real-time factor the sim
achieved (its own /diagnostics, sim time over wall time) and whether it reported falling behind.  What a machine
sustains is the largest factor it keeps.  Ends with one JSON line."""

import json
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ros_bench_env import ROOT  # noqa: E402  (first: the environment and the test helpers)

import rclpy  # noqa: E402
import yaml  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import PoseStamped  # noqa: E402

from ros_helpers import Probe, diagnostic_values  # noqa: E402

FACTORS = (1.0, 2.0, 3.0, 5.0)
SETTLE_S = 12.0          # wall seconds from start before measuring (the nodes start, the estimator aligns)
MEASURE_S = 15.0


def run(factor: float, work: Path, probe) -> dict:
    config = work / f"config_{factor:g}"
    shutil.copytree(ROOT / "config", config)
    sim_file = config / "aerostat_sim.yaml"
    data = yaml.safe_load(sim_file.read_text())
    section = next(v for k, v in data.items() if k.endswith("aerostat_sim"))
    section["ros__parameters"]["real_time_factor"] = float(factor)
    section["ros__parameters"]["start_armed"] = True
    sim_file.write_text(yaml.safe_dump(data))
    log = open(work / f"bringup_{factor:g}.log", "w")
    proc = subprocess.Popen([sys.executable, "-m", "aerostat_ros.nodes.bringup", "--no-view", "--config-dir",
                             str(config)], stdout=log, stderr=subprocess.STDOUT)
    try:
        probe.messages["/diagnostics"] = []
        probe.spin_for(SETTLE_S)
        hold = PoseStamped()
        hold.header.frame_id = "odom"
        for _ in range(3):
            probe.setpoint.publish(hold)
            probe.spin_for(0.2)

        def sim_time():
            for wall, msg in reversed(probe.messages["/diagnostics"]):
                if msg.status and msg.status[0].name == "aerostat_sim":
                    return wall, msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
            return None
        start = sim_time()
        probe.spin_for(MEASURE_S)
        end = sim_time()
        behind = diagnostic_values(probe, "aerostat_sim").get("falling_behind") == "true"
        achieved = (end[1] - start[1]) / (end[0] - start[0]) if start and end and end[0] > start[0] else 0.0
        return {"set": factor, "achieved": round(achieved, 2), "falling_behind": behind}
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
        log.close()


def main():
    rclpy.init()
    probe = Probe("bench_stack_pace")
    probe.listen(DiagnosticArray, "/diagnostics")
    probe.setpoint = probe.node.create_publisher(PoseStamped, "/aerostat/controller/position_setpoint", 10)
    work = Path(tempfile.mkdtemp(prefix="bench_stack_pace_"))
    results = []
    try:
        for factor in FACTORS:
            r = run(factor, work, probe)
            results.append(r)
            print(f"real_time_factor {r['set']:>4g}: achieved {r['achieved']:5.2f}"
                  f"{'  (the sim reports falling behind)' if r['falling_behind'] else ''}", flush=True)
            time.sleep(2.0)
    finally:
        probe.destroy()
        rclpy.shutdown()
    print(json.dumps({"bench_stack_pace": results}))


if __name__ == "__main__":
    main()
