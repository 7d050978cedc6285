"""Benchmark of `aerostat-study envelope` over 50 mass ratios (0.05 to 2.5, with the time-domain confirmation
runs): the whole command's wall time (interpreter start included) with the process pool and with one process.
Prints figures, ends with one JSON line."""

import json
import os
import re
import subprocess
import sys
import tempfile
import time


def timed(executor, out):
    cmd = [sys.executable, "-m", "aerostat_ros.cli.study", "envelope", "--points", "50", "--ratio-min", "0.05",
           "--ratio-max", "2.5", "--out", out, "--executor", executor, "--no-progress"]
    t0 = time.perf_counter()
    done = subprocess.run(cmd, check=True, capture_output=True, text=True)
    whole = time.perf_counter() - t0
    inner = float(re.search(r"\(envelope: ([0-9.]+) s wall", done.stdout).group(1))   # the sweep, pool start included
    return whole, inner


def main():
    with tempfile.TemporaryDirectory() as out:
        timed("serial", out)             # warm the numba cache
        serial = min(timed("serial", out) for _ in range(3))
        process = min(timed("process", out) for _ in range(3))
    print(f"cores: {os.cpu_count()}")
    print(f"aerostat-study envelope, 50 mass ratios, whole command: process pool {process[0]:.2f} s, one process "
          f"{serial[0]:.2f} s (target < 20 s)")
    print(f"  the sweep itself (after imports): pool {process[1]:.2f} s, one process {serial[1]:.2f} s: "
          f"x{serial[1] / process[1]:.2f}")
    print(json.dumps({"envelope_50_process_s": round(process[0], 3), "envelope_50_serial_s": round(serial[0], 3),
                      "sweep_process_s": process[1], "sweep_serial_s": serial[1],
                      "sweep_speedup": round(serial[1] / process[1], 3), "cores": os.cpu_count()}))


if __name__ == "__main__":
    main()
