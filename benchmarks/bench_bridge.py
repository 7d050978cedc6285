"""Benchmark of aerostat_mavlink_bridge (a benchmark, not a test): with the sim and two ground stations
connected (two raw pymavlink clients on their own ports), the achieved rate of each stream against its setting,
the command-to-ACK latency (COMMAND_LONG SET_MESSAGE_INTERVAL, sent one at a time), and how long MAVProxy takes
from detecting the vehicle to holding every parameter (its FTP attempt first, then the parameter protocol; goal
< 2 s).  Ends with one JSON line."""

import json
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from ros_bench_env import ROOT, cpu_seconds  # noqa: E402  (first: the environment and the test helpers)

from mavlink_helpers import GroundStation, free_udp_ports  # noqa: E402
from ros_helpers import NodeProcess  # noqa: E402

from aerostat_ros.mavlink import mavlink2 as mav  # noqa: E402
from aerostat_ros.mavlink.streams import STREAMS  # noqa: E402

NAMES = {mid: name for name, (mid, _) in STREAMS.items()}
MEASURE_S = 10.0
COMMANDS = 300


def mavproxy_param_fetch_s(port, count):
    """Seconds from MAVProxy's "Detected vehicle" to its "Received <count> parameters" (polling its output)."""
    exe = shutil.which("mavproxy.py", path=str(Path(sys.executable).parent))
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "mavproxy.log"
        proc = subprocess.Popen([sys.executable, exe, f"--master=udpin:127.0.0.1:{port}", "--source-system=255",
                                 "--nowait", f"--state-basedir={tmp}"], stdin=subprocess.PIPE,
                                stdout=open(log, "w"), stderr=subprocess.STDOUT, text=True, cwd=tmp)
        detected = done = None
        end = time.monotonic() + 60
        try:
            while time.monotonic() < end and done is None:
                text = log.read_text()
                now = time.monotonic()
                if detected is None and "Detected vehicle" in text:
                    detected = now
                if detected is not None and f"Received {count} parameters" in text:
                    done = now
                time.sleep(0.01)
        finally:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
    return None if done is None else done - detected


def main():
    ports = free_udp_ports(3)
    log_dir = ROOT / "log" / "bench_bridge"
    log_dir.mkdir(parents=True, exist_ok=True)
    endpoints = "[" + ",".join(f"'udpout:127.0.0.1:{p}'" for p in ports) + "]"
    proxy_port, ports = ports[2], ports[:2]
    procs = [NodeProcess("aerostat_ros.nodes.sim_node", ["-p", "start_armed:=false"], log_dir / "sim.log"),
             NodeProcess("aerostat_ros.nodes.mavlink_bridge_node", ["-p", f"endpoints:={endpoints}"],
                         log_dir / "bridge.log")]
    stations = [GroundStation(p) for p in ports]
    try:
        for s in stations:
            if s.wait_heartbeat(60) is None:
                raise SystemExit("no heartbeat from the bridge: " + procs[1].output()[-2000:])
        time.sleep(2.0)                        # past start-up: the sim's odometry is flowing
        counts = [dict() for _ in stations]

        for s in stations:
            s.drain()                          # what queued during the pause is not part of the window

        def listen(i):
            got = stations[i].collect(MEASURE_S)
            counts[i].update({k: len(v) for k, v in got.items()})

        threads = [threading.Thread(target=listen, args=(i,)) for i in range(len(stations))]
        cpu0, wall0 = cpu_seconds(procs[1].proc.pid), time.monotonic()
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        bridge_cpu = (cpu_seconds(procs[1].proc.pid) - cpu0) / (time.monotonic() - wall0)

        latencies = []
        gcs = stations[0]
        gcs.drain()
        for _ in range(COMMANDS):
            t0 = time.perf_counter()
            ack = gcs.command(mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAVLINK_MSG_ID_VFR_HUD, 0, timeout=2.0)
            if ack is not None:
                latencies.append(1000 * (time.perf_counter() - t0))
        from aerostat_ros.parameters.bridge import mavlink_table
        count = len(mavlink_table())
        fetch_s = mavproxy_param_fetch_s(proxy_port, count)
    finally:
        for s in stations:
            s.close()
        for p in reversed(procs):
            p.stop()

    rates = {}
    for name, (mid, setting) in STREAMS.items():
        kind = mav.mavlink_map[mid].msgname
        achieved = [c.get(kind, 0) / MEASURE_S for c in counts]
        rates[name] = {"setting_hz": setting, "gcs1_hz": round(achieved[0], 2), "gcs2_hz": round(achieved[1], 2)}
        print(f"{name:22s} setting {setting:5.1f} Hz   achieved {achieved[0]:6.2f} Hz and {achieved[1]:6.2f} Hz")
    latencies.sort()
    median = statistics.median(latencies)
    p95 = latencies[int(0.95 * (len(latencies) - 1))]
    print(f"command -> ACK: {len(latencies)} of {COMMANDS} acknowledged, median {median:.2f} ms, p95 {p95:.2f} ms")
    print(f"bridge process: {100 * bridge_cpu:.0f} % of a core while streaming to both")
    print(f"MAVProxy param fetch: {count} parameters "
          + (f"in {fetch_s:.2f} s after detecting the vehicle (goal < 2 s)" if fetch_s is not None else "FAILED"))
    print(json.dumps({"streams": rates, "ack_latency_ms": {"median": round(median, 3), "p95": round(p95, 3),
                                                            "acked": len(latencies), "sent": COMMANDS},
                      "bridge_cpu_fraction": round(bridge_cpu, 3), "ground_stations": len(stations),
                      "mavproxy_param_fetch_s": None if fetch_s is None else round(fetch_s, 3),
                      "window_s": MEASURE_S}))


if __name__ == "__main__":
    main()
