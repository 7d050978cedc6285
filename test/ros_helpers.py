"""Helpers for tests across processes: start a node by PID, listen to topics, call services."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import rclpy
from rclpy.node import Node

ROOT = Path(__file__).resolve().parents[1]


def ros_args(**params):
    """-p name:=value arguments (booleans lower case, lists as ['a','b'])."""
    args = []
    for k, v in params.items():
        if isinstance(v, bool):
            v = str(v).lower()
        elif isinstance(v, list):
            v = "[" + ",".join(f"'{x}'" for x in v) + "]"
        args += ["-p", f"{k}:={v}"]
    return args


class NodeProcess:
    """A node started as its own process; stopped by its PID (SIGINT, then SIGKILL)."""

    def __init__(self, module, ros_args=(), log_path=None):
        self.log_path = log_path
        self.log = open(log_path, "w") if log_path else subprocess.DEVNULL
        cmd = [sys.executable, "-m", module, "--ros-args", *ros_args]
        self.proc = subprocess.Popen(cmd, stdout=self.log, stderr=subprocess.STDOUT, env=dict(os.environ))

    def output(self):
        return Path(self.log_path).read_text() if self.log_path else ""

    def alive(self):
        return self.proc.poll() is None

    def stop(self):
        if self.proc.poll() is None:
            os.kill(self.proc.pid, signal.SIGINT)
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                os.kill(self.proc.pid, signal.SIGKILL)
                self.proc.wait(timeout=5)
        if self.log_path:
            self.log.close()


class Probe:
    """An rclpy node in the test process that records messages and calls services."""

    def __init__(self, name="test_probe"):
        self.node = Node(name)
        self.messages = {}

    def listen(self, msg_type, topic, qos=10):
        self.messages[topic] = []
        self.node.create_subscription(
            msg_type, topic, lambda m, t=topic: self.messages[t].append((time.monotonic(), m)), qos)

    def spin_for(self, seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            rclpy.spin_once(self.node, timeout_sec=0.01)

    def wait_for(self, predicate, timeout=10.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            rclpy.spin_once(self.node, timeout_sec=0.01)
        return predicate()

    def last(self, topic):
        return self.messages[topic][-1][1] if self.messages.get(topic) else None

    def call(self, srv_type, name, request, timeout=10.0):
        client = self.node.create_client(srv_type, name)
        try:
            if not client.wait_for_service(timeout_sec=timeout):
                raise TimeoutError(f"service {name} not available")
            future = client.call_async(request)
            end = time.monotonic() + timeout
            while not future.done() and time.monotonic() < end:
                rclpy.spin_once(self.node, timeout_sec=0.01)
            if not future.done():
                raise TimeoutError(f"service {name} did not answer")
            return future.result()
        finally:
            self.node.destroy_client(client)

    def destroy(self):
        self.node.destroy_node()


# --- /diagnostics, read the same way by every test ---------------------------------------------------------------
DIAGNOSTICS = "/diagnostics"


def diagnostic_status(probe, name, topic=DIAGNOSTICS):
    """(the latest DiagnosticArray the probe has that holds a status called ``name``, that status), or
    (None, None).  The probe must listen to ``topic``."""
    for _, msg in reversed(probe.messages.get(topic, [])):
        for st in msg.status:
            if st.name == name:
                return msg, st
    return None, None


def diagnostic_values(probe, name, topic=DIAGNOSTICS):
    """The key/values of the latest status called ``name`` ({} before the first)."""
    _, st = diagnostic_status(probe, name, topic)
    return {} if st is None else {kv.key: kv.value for kv in st.values}


def diagnostic_level(probe, name, topic=DIAGNOSTICS):
    _, st = diagnostic_status(probe, name, topic)
    return None if st is None else st.level


def wait_diagnostic(probe, name, key, predicate, timeout=10.0, topic=DIAGNOSTICS):
    """Wait until the status ``name`` has ``key`` with predicate(value) true; the assertion shows the values."""
    def holds():
        values = diagnostic_values(probe, name, topic)
        return key in values and predicate(values[key])
    assert probe.wait_for(holds, timeout), diagnostic_values(probe, name, topic)


def parameter_value(value):
    """An rcl_interfaces ParameterValue of the value's own type (bool, int, float, a list of floats or str)."""
    from rcl_interfaces.msg import ParameterType, ParameterValue

    if isinstance(value, bool):
        return ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=value)
    if isinstance(value, int):
        return ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=value)
    if isinstance(value, float):
        return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
    if isinstance(value, list):
        return ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=value)
    return ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)
