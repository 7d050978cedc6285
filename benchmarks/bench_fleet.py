"""Benchmark of a fleet in one sim (a benchmark, not a test): 1, 4 and 16 vehicles at 200 Hz physics with full
publishing (50 Hz of sim time, every topic of every vehicle), as fast as possible: the real-time factor and the
CPU per vehicle; then 4 vehicles in real time: the CPU in all (goal < 1 core).  Ends with one JSON line."""

import json
import time

from ros_bench_env import ROOT, cpu_seconds  # noqa: E402  (first: the environment and the test helpers)

import rclpy  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402

from ros_helpers import NodeProcess, Probe  # noqa: E402

MEASURE_S = 10.0


def clock_s(probe):
    c = probe.last("/clock").clock
    return c.sec + c.nanosec * 1e-9


def run(n, rtf, log_dir):
    vehicles = "[" + ",".join(f"'v{k}@{100.0 * k},0.0'" for k in range(n)) + "]"
    sim = NodeProcess("aerostat_ros.nodes.sim_node", ["-r", "__ns:=/", "-p", f"vehicles:={vehicles}",
                                                     "-p", f"real_time_factor:={rtf}", "-p", "start_armed:=true"],
                      log_dir / f"sim{n}_{rtf}.log")
    probe = Probe(f"bench_fleet_probe_{n}_{int(rtf)}")        # a fresh subscription: no clock of the last run
    probe.listen(Clock, "/clock", qos=10)
    try:
        if not probe.wait_for(lambda: probe.last("/clock") is not None and clock_s(probe) > 1.0, 60):
            raise SystemExit(sim.output()[-2000:])
        t0, c0, w0 = clock_s(probe), cpu_seconds(sim.proc.pid), time.monotonic()
        probe.spin_for(MEASURE_S)
        t1, c1, w1 = clock_s(probe), cpu_seconds(sim.proc.pid), time.monotonic()
    finally:
        sim.stop()
        probe.destroy()
    return (t1 - t0) / (w1 - w0), (c1 - c0) / (w1 - w0)


def main():
    log_dir = ROOT / "log" / "bench_fleet"
    log_dir.mkdir(parents=True, exist_ok=True)
    rclpy.init()
    out = {}
    try:
        for n in (1, 4, 16):
            rtf, cpu = run(n, 0.0, log_dir)
            out[f"fast_{n}"] = {"real_time_factor": round(rtf, 2), "cpu_cores": round(cpu, 3),
                                "cpu_per_vehicle": round(cpu / n, 3)}
            print(f"{n:2d} vehicles, as fast as possible: real-time factor {rtf:6.1f}, {cpu:.2f} cores "
                  f"({rtf * n:.0f} vehicle-seconds of sim time per wall second)")
        rtf, cpu = run(4, 1.0, log_dir)
        out["realtime_4"] = {"real_time_factor": round(rtf, 3), "cpu_cores": round(cpu, 3)}
        print(f" 4 vehicles in real time: real-time factor {rtf:.3f}, {cpu:.2f} cores (goal < 1)")
    finally:
        rclpy.shutdown()
    print(json.dumps(out))


if __name__ == "__main__":
    main()
