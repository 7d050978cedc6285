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


QUERIES = ("Get", "List", "Describe")      # the names of the service types that only read
LOST_AFTER_S = 2.0                          # a request's effect done this long with no answer: the answer was lost


class Probe:
    """An rclpy node in the test process that records messages and calls services.

    It keeps one client a service.  A Fast DDS server drops its answer when it has not yet matched a new client's
    reply reader (rmw_fastrtps' rmw_send_response waits 100 ms for it, then warns "failed to send response
    (timeout)"): on a loaded machine the first call of a new client can go unanswered.  So a client is made once
    and kept; until its first answer a query is sent again (``first_answer``) and a step is sent once, its lost
    answer told by the sim's clock (``step_sim``); both are counted (``resent``, ``lost``).  A client that has had
    an answer has its reply reader matched: later calls go once."""

    def __init__(self, name="test_probe"):
        self.node = Node(name)
        self.messages = {}
        self.clients = {}
        self.answered = set()               # the clients that have had an answer: (service type, name)
        self.resent = 0                     # requests sent again (their answers late or lost)
        self.lost = 0                       # answers lost of requests seen carried out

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

    def client(self, srv_type, name, timeout=10.0):
        """The probe's one client of the service, once the service is there."""
        client = self.clients.get((srv_type, name))
        if client is None:
            client = self.clients[(srv_type, name)] = self.node.create_client(srv_type, name)
        if not client.service_is_ready() and not client.wait_for_service(timeout_sec=timeout):
            raise TimeoutError(f"service {name} not available")
        return client

    def call(self, srv_type, name, request, timeout=10.0, resend_s=None, effect=None):
        """The answer to ``request``.  With ``resend_s`` the request goes again each ``resend_s`` seconds without
        an answer, for a request that may be taken twice: a query (a Get*, List* or Describe* service is one, and
        is sent again each second unless told) or one to be refused.  A request not to be taken twice whose effect
        shows is sent once, with ``effect`` (a function of what the probe has heard, the sim's clock for a step):
        when effect() has changed since the request went out, then stood still for LOST_AFTER_S with no answer,
        the request was carried out and its answer lost: None."""
        if (srv_type, name) in self.answered:
            resend_s = effect = None
        elif resend_s is None and effect is None and srv_type.__name__.startswith(QUERIES):
            resend_s = 1.0
        client = self.client(srv_type, name, timeout)
        answer = self.answer(lambda: client.call_async(request), timeout, resend_s, effect, f"service {name}")
        if answer is not None:
            self.answered.add((srv_type, name))
        return answer

    def answer(self, send, timeout, resend_s=None, effect=None, what="the request"):
        """The result of the first of the futures ``send()`` returns to be done, spinning meanwhile: ``send()``
        again each ``resend_s`` seconds, or with ``effect``, None for an answer lost (``call``)."""
        end = time.monotonic() + timeout
        last_effect, still_since = (effect() if effect else None), None
        futures = [send()]
        sent = time.monotonic()
        while time.monotonic() < end:
            done = [f for f in futures if f.done()]
            if done:
                return done[0].result()
            now = time.monotonic()
            if effect is not None:
                e = effect()
                if e != last_effect:
                    last_effect, still_since = e, now
                elif still_since is not None and now - still_since > LOST_AFTER_S:
                    self.lost += 1
                    return None
            if resend_s is not None and now - sent > resend_s:
                futures.append(send())
                sent = now
                self.resent += 1
            rclpy.spin_once(self.node, timeout_sec=0.01)
        raise TimeoutError(f"{what} did not answer in {timeout:g} s ({len(futures)} requests)")

    def first_answer(self, srv_type, name, request, timeout=30.0):
        """A query's answer, sent again each second until the first comes (the service is up and answers)."""
        return self.call(srv_type, name, request, timeout, resend_s=1.0)

    def destroy(self):
        self.node.destroy_node()


def step_sim(probe, name, timeout=30.0, clock_topic="/clock"):
    """One call of a lock-stepped sim's step service (std_srvs/Trigger), sent once: its answer, or None when the
    answer was lost and the sim's clock shows the step was taken.  The clock is heard only until the probe's
    client of the service has had an answer (a fast lock-step publishes thousands of clocks a second)."""
    from rosgraph_msgs.msg import Clock
    from std_srvs.srv import Trigger

    if (Trigger, name) in probe.answered:
        return probe.call(Trigger, name, Trigger.Request(), timeout)
    clocks = []
    sub = probe.node.create_subscription(Clock, clock_topic, lambda m: clocks.append(m.clock), 10)
    try:
        probe.client(Trigger, name, timeout)
        assert probe.wait_for(lambda: sub.get_publisher_count() > 0, timeout), f"no {clock_topic} to step by"
        return probe.call(Trigger, name, Trigger.Request(), timeout,
                          effect=lambda: (clocks[-1].sec, clocks[-1].nanosec) if clocks else None)
    finally:
        probe.node.destroy_subscription(sub)


def goal_result(probe, handle, timeout=30.0):
    """The result of an accepted action goal (its GetResult response).  Asking for the result is a query, asked
    again each second until answered: a service's first answer can be lost (Probe)."""
    return probe.answer(handle.get_result_async, timeout, resend_s=1.0, what="the goal's result")


# --- /diagnostics, read the same way by every test ---------------------------------------------------------------
DIAGNOSTICS = "/diagnostics"


def stamp_s(msg):
    """A message's header stamp, s (the publishing node's clock: sim time on sim time, else the system clock)."""
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def diagnostic_status(probe, name, topic=DIAGNOSTICS, after_s=None):
    """(the latest DiagnosticArray the probe has that holds a status called ``name``, that status), or
    (None, None).  With ``after_s`` only an array stamped at or after it counts: a status published after a run
    (pass the run's last sim time, or ``time.time()`` when a call returned for a node on the system clock).
    The probe must listen to ``topic``."""
    for _, msg in reversed(probe.messages.get(topic, [])):
        st = next((st for st in msg.status if st.name == name), None)
        if st is not None:                     # (other nodes' arrays on the topic may be on other clocks)
            return (msg, st) if after_s is None or stamp_s(msg) >= after_s else (None, None)
    return None, None


def diagnostic_values(probe, name, topic=DIAGNOSTICS, after_s=None):
    """The key/values of the latest status called ``name`` ({} before the first, or before one after ``after_s``)."""
    _, st = diagnostic_status(probe, name, topic, after_s)
    return {} if st is None else {kv.key: kv.value for kv in st.values}


def diagnostic_level(probe, name, topic=DIAGNOSTICS, after_s=None):
    _, st = diagnostic_status(probe, name, topic, after_s)
    return None if st is None else st.level


def wait_status(probe, name, after_s=None, holds=lambda values: True, timeout=10.0, topic=DIAGNOSTICS):
    """The key/values of the first status called ``name``, stamped at or after ``after_s`` when given, for which
    holds(values) is true; the assertion shows the latest values."""
    values = {}

    def found():
        nonlocal values
        values = diagnostic_values(probe, name, topic, after_s)
        return bool(values) and holds(values)
    assert probe.wait_for(found, timeout), (name, after_s, diagnostic_values(probe, name, topic))
    return values


def wait_diagnostic(probe, name, key, predicate, timeout=10.0, topic=DIAGNOSTICS, after_s=None):
    """The key/values of the first status called ``name`` (stamped at or after ``after_s``, when given) that has
    ``key`` with predicate(value) true."""
    return wait_status(probe, name, after_s, lambda v: key in v and predicate(v[key]), timeout, topic)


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
