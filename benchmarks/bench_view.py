"""Benchmark of the live view and the recorder (a benchmark, not a test): the sim in real time (200 Hz physics,
50 Hz publishing) alone, then with aerostat_viewer (its Foxglove server up, no client connected, so it draws
nothing; its cost is what it takes in) and aerostat-record on, in the same run: the CPU of each process and the sim's
achieved real-time factor (goal: <= 15 % of a core
extra at real time); then as fast as possible with the recorder on: the real-time factor and what the recorder
lost (goal: none).  Ends with one JSON line."""

import json
import re
import signal
import tempfile
import time
from pathlib import Path

from ros_bench_env import ROOT, cpu_seconds  # noqa: E402  (first: the environment and the test helpers)

import rclpy  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402

from ros_helpers import NodeProcess, Probe  # noqa: E402

MEASURE_S = 15.0


def clock_s(probe):
    c = probe.last("/clock").clock
    return c.sec + c.nanosec * 1e-9


def run(label, rtf, view, record, log_dir, out_dir):
    procs = {"sim": NodeProcess("aerostat_ros.nodes.sim_node",
                                ["-p", f"real_time_factor:={rtf}", "-p", "start_armed:=true"],
                                log_dir / f"sim_{label}.log")}
    if view:
        procs["viewer"] = NodeProcess("aerostat_ros.nodes.viewer_node", ["-p", "foxglove_port:=0"],
                                      log_dir / f"viewer_{label}.log")
    if record:
        procs["recorder"] = NodeProcess("aerostat_ros.nodes.recorder_node",
                                        ["-p", f"output:={out_dir / (label + '.mcap')}"],
                                        log_dir / f"recorder_{label}.log")
    probe = Probe(f"bench_view_{label}")
    probe.listen(Clock, "/clock", qos=10)
    try:
        if not probe.wait_for(lambda: probe.last("/clock") is not None and clock_s(probe) > 2.0, 60):
            raise SystemExit(procs["sim"].output()[-2000:])
        probe.spin_for(2.0)                               # the others matched and running; no backlog
        t0, w0 = clock_s(probe), time.monotonic()
        c0 = {k: cpu_seconds(p.proc.pid) for k, p in procs.items()}
        probe.spin_for(MEASURE_S)
        t1, w1 = clock_s(probe), time.monotonic()
        c1 = {k: cpu_seconds(p.proc.pid) for k, p in procs.items()}
        lost = None
        if record:
            procs["recorder"].proc.send_signal(signal.SIGINT)
            procs["recorder"].proc.wait(timeout=30)
            found = re.search(r"lost (\d+)", procs["recorder"].output())
            lost = int(found.group(1)) if found else None
    finally:
        for p in procs.values():
            p.stop()
        probe.destroy()
    wall = w1 - w0
    return {"real_time_factor": round((t1 - t0) / wall, 3), "lost": lost,
            **{f"cpu_{k}": round((c1[k] - c0[k]) / wall, 3) for k in procs}}


def main():
    log_dir = ROOT / "log" / "bench_view"
    log_dir.mkdir(parents=True, exist_ok=True)
    rclpy.init()
    out = {}
    try:
        with tempfile.TemporaryDirectory() as tmp:
            tmp = Path(tmp)
            out["real_time_off"] = run("off", 1.0, False, False, log_dir, tmp)
            out["real_time_on"] = run("on", 1.0, True, True, log_dir, tmp)
            out["fast_record"] = run("fast", 0.0, False, True, log_dir, tmp)
    finally:
        rclpy.shutdown()
    off, on, fast = out["real_time_off"], out["real_time_on"], out["fast_record"]
    extra = on["cpu_sim"] + on["cpu_viewer"] + on["cpu_recorder"] - off["cpu_sim"]
    print(f"real time, view and recorder off: sim {off['cpu_sim']:.2f} cores, "
          f"real-time factor {off['real_time_factor']:.3f}")
    print(f"real time, view and recorder on:  sim {on['cpu_sim']:.2f}, viewer {on['cpu_viewer']:.2f}, recorder "
          f"{on['cpu_recorder']:.2f} cores, real-time factor {on['real_time_factor']:.3f}; "
          f"extra {extra:.2f} cores (goal <= 0.15); recorder lost {on['lost']}")
    print(f"as fast as possible with the recorder: real-time factor {fast['real_time_factor']:.1f}, sim "
          f"{fast['cpu_sim']:.2f} and recorder {fast['cpu_recorder']:.2f} cores; lost {fast['lost']} (goal 0)")
    out["extra_cores_at_real_time"] = round(extra, 3)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
