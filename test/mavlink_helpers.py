"""Helpers for the MAVLink bridge tests and benchmark: free UDP ports, a raw pymavlink ground station."""

import socket
import time

from aerostat_ros.mavlink import mavlink2  # noqa: F401 - sets MAVLINK20 before pymavlink's mavutil loads
from aerostat_ros.mavlink.links import RECEIVE_BUFFER_BYTES      # a ground station's buffer as the bridge's
from pymavlink import mavutil


def free_udp_ports(n):
    socks = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(n)]
    for s in socks:
        s.bind(("127.0.0.1", 0))
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


class GroundStation:
    """A raw pymavlink ground station listening on 127.0.0.1:port (system 255, component 190)."""

    def __init__(self, port, signing_key=None):
        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255, source_component=190,
                                               dialect="all")
        self.conn.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER_BYTES)
        if signing_key is not None:
            self.conn.setup_signing(signing_key, sign_outgoing=True)
        self.mav = self.conn.mav

    def wait_heartbeat(self, timeout=30.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            m = self.conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
            if m is not None and m.get_srcComponent() == 1:
                return m
        return None

    def drain(self):
        while self.conn.recv_match(blocking=False) is not None:
            pass

    def wait(self, kind, timeout=5.0, predicate=lambda m: True):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            m = self.conn.recv_match(type=kind, blocking=True, timeout=0.2)
            if m is not None and predicate(m):
                return m
        return None

    def collect(self, seconds):
        """{type: [message, ...]} received over a period; each message's `received_s` is when (time.monotonic)."""
        out = {}
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            m = self.conn.recv_match(blocking=True, timeout=0.1)
            if m is not None:
                m.received_s = time.monotonic()
                out.setdefault(m.get_type(), []).append(m)
        return out

    def command(self, command, *params, target_system=1, target_component=1, timeout=3.0):
        """COMMAND_LONG; the matching COMMAND_ACK or None."""
        p = list(params) + [0.0] * (7 - len(params))
        self.mav.command_long_send(target_system, target_component, command, 0, *p)
        return self.wait("COMMAND_ACK", timeout, lambda m: m.command == command)

    @property
    def vehicle_address(self):
        """Where the vehicle's datagrams come from (pymavlink's udpin keeps its peers in `clients`)."""
        return next(iter(self.conn.clients))

    def close(self):
        self.conn.close()


class MavProxy:
    """MAVProxy headless, listening on 127.0.0.1:port, its output in workdir/mavproxy.log; stopped by its PID."""

    def __init__(self, port, workdir):
        import shutil
        import subprocess
        import sys
        from pathlib import Path

        exe = shutil.which("mavproxy.py", path=str(Path(sys.executable).parent))
        assert exe, "MAVProxy is not installed in the venv (requirements-nodeps.txt)"
        self.log = Path(workdir) / "mavproxy.log"
        self.proc = subprocess.Popen([sys.executable, exe, f"--master=udpin:127.0.0.1:{port}", "--source-system=255",
                                      "--nowait", f"--state-basedir={workdir}"], stdin=subprocess.PIPE,
                                     stdout=open(self.log, "w"), stderr=subprocess.STDOUT, text=True, cwd=workdir)

    def text(self):
        return self.log.read_text()

    def wait_log(self, text, timeout=30.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if text in self.text():
                return True
            time.sleep(0.2)
        return False

    def send(self, cmd):
        self.proc.stdin.write(cmd + "\n")
        self.proc.stdin.flush()

    def stop(self):
        import os
        import signal
        import subprocess

        if self.proc.poll() is None:
            os.kill(self.proc.pid, signal.SIGINT)
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                os.kill(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
