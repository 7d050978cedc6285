"""aerostat-record: every topic of the contract (msg_schemas/, every node's, resolved in this node's namespace) to
an MCAP file in the ROS 2 profile, as rosbag2 would write it (rosbag2 itself is not on PyPI).

The messages are taken serialized (raw subscriptions: no decode, no re-encode), in batches: the subscriptions are
Taps (nodes/timing.py) that a steady timer drains drain_rate_hz times a second, so a message costs its take, about
20 us, not an executor callback (about 280 us); the middleware holds up to RECEIVE_DEPTH per topic meanwhile.  The
log time is the message's own stamp (sim time in a stack) where it starts with one (a header, or /clock's time),
else the latest /clock time recorded when it was taken (one taken before any /clock waits for the first, up to
EARLY_WAIT_S; then the node clock's): so it needs no use_sim_time,
and no /clock subscription of its own.  Losses are counted, not guessed: on a topic with one publisher, a gap
in the messages' publication sequence numbers is a message dropped before it got here (rclpy does not say which
publisher sent a message, so topics with several, such as /diagnostics, are not counted and are named as such);
the count per topic is logged on exit and in /diagnostics (its own status, stamped with the latest /clock, is not
written to the file: it is about the recording, and it would come before the sim's clock).  Ctrl-C (SIGINT) or
SIGTERM closes the file properly.
"""

from __future__ import annotations

import time
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message

from aerostat_ros import contract
from rclpy.clock import Clock, ClockType

from aerostat_ros.nodes.diagnostics import diagnostic_status
from aerostat_ros.nodes.cdr import stamp_ns
from aerostat_ros.nodes.node_parameters import CheckedParameters, declare_parameters
from aerostat_ros.nodes.runner import run_node
from aerostat_ros.nodes.timing import Taps
from aerostat_ros.parameters.recorder import PARAMS
from aerostat_ros.recording.writer import Ros2McapWriter, qos_yaml

EARLY_WAIT_S = 10.0          # unstamped messages wait this long (wall) for the first /clock to be logged at its time

RECEIVE_DEPTH = 10000         # the subscriptions' history: room for bursts (a lock-step call sends a /clock per step)
PUBLISHER_REFRESH_S = 2.0     # how often the publishers of each topic are counted (loss counting needs one)


def leading_stamp(msg_class) -> bool:
    """Whether a message type starts with a Time (a std_msgs/Header, or rosgraph_msgs/Clock's clock)."""
    first = next(iter(msg_class.get_fields_and_field_types().values()), "")
    return first in ("std_msgs/Header", "builtin_interfaces/Time")


def contract_topics(namespace: str):
    """{resolved name: Topic} over every node's contract, each name once."""
    out = {}
    for c in contract.all_contracts():
        for t in c.topics.values():
            out.setdefault(contract.resolve(t.name, namespace), t)
    return out


class RecorderNode(CheckedParameters, Node):
    """aerostat-record: every topic of the contract, taken serialized, into one MCAP file."""

    def __init__(self, **kwargs):
        super().__init__("aerostat_recorder", namespace=contract.DEFAULT_NAMESPACE, **kwargs)
        p = declare_parameters(self, PARAMS)
        path = Path(p["output"] or f"runs/aerostat-{time.strftime('%Y%m%d-%H%M%S')}.mcap")
        if path.exists() and not p["overwrite"]:
            raise FileExistsError(f"{path} exists: give another output, or -p overwrite:=true to replace it")
        self.writer = Ros2McapWriter(path)
        self.write_error = ""                # the first write that failed (a full disk): nothing more is written
        self.unwritten = 0                   # messages taken and not written since
        self.topics = contract_topics(self.get_namespace())
        self.lost = {}
        self._last_seq = {}
        self.single_publisher = {}           # topic -> True while it has exactly one publisher (graph, each second)
        self.taps = Taps.of(self)
        self.subs = {}                       # topic -> (tap, stamped)
        for name, topic in sorted(self.topics.items()):
            q = topic.qos
            reliable = q.get("reliability") != "best_effort"
            latched = q.get("durability") == "transient_local"
            self.writer.add_channel(name, topic.type, qos_yaml(reliable, int(q.get("depth", 10)), latched))
            self.lost[name] = 0
            qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=RECEIVE_DEPTH,
                             reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
            self.subs[name] = (self.taps.add(topic.msg_class, name, qos, raw=True), leading_stamp(topic.msg_class))
        self.pub_diag = self.create_publisher(contract.message_class("diagnostic_msgs/msg/DiagnosticArray"),
                                              "/diagnostics", 10)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0 / p["drain_rate_hz"], self._drain, clock=steady)
        self.create_timer(1.0, self._publish_diagnostics, clock=steady)
        self.create_timer(PUBLISHER_REFRESH_S, self._refresh_publishers, clock=steady)
        self.clock_ns = None                 # the latest /clock time taken
        self._hardware_id = self.get_namespace().strip("/") or "recorder"
        self._early = []                     # (topic, data) unstamped, taken before the first /clock
        self._started = time.monotonic()
        self._refresh_publishers()
        self.get_logger().info(f"aerostat-record: {len(self.topics)} topics -> {path}")

    def _drain(self):
        """Every waiting message of every topic to the file, oldest first per topic; /clock first, so the time of
        an unstamped message is the sim's latest."""
        for name, (sub, stamped) in sorted(self.subs.items(), key=lambda kv: kv[0] != "/clock"):
            single = self.single_publisher.get(name)
            for data, info in Taps.drain(sub):
                if name == "/diagnostics" and self._own_status(data):
                    continue                     # about the recording, not the run (and before the sim's clock)
                t = stamp_ns(data) if stamped else None
                if name == "/clock" and t is not None:
                    self.clock_ns = t
                if t is None and self.clock_ns is None and time.monotonic() - self._started < EARLY_WAIT_S:
                    self._early.append((name, data))     # the first /clock's time, once it comes
                    continue
                if t is None:
                    t = self.clock_ns if self.clock_ns is not None else self.get_clock().now().nanoseconds
                self._write(name, data, t)
                seq = info.get("publication_sequence_number") if isinstance(info, dict) else None
                if seq and single:
                    last = self._last_seq.get(name)
                    if last is not None and seq > last + 1:
                        self.lost[name] += seq - last - 1
                    self._last_seq[name] = seq
                else:
                    self._last_seq.pop(name, None)
            if name == "/clock":
                self._write_early()

    def _write_early(self, force=False):
        """The unstamped messages taken before any /clock (the latched armed and fault): at the first /clock's time,
        so that a sim-time file holds no wall time; with no /clock after EARLY_WAIT_S (or at the end), at the node
        clock's."""
        if not self._early or (self.clock_ns is None and not force
                               and time.monotonic() - self._started < EARLY_WAIT_S):
            return
        t = self.clock_ns if self.clock_ns is not None else self.get_clock().now().nanoseconds
        for name, data in self._early:
            self._write(name, data, t)
        self._early = []

    def _write(self, name, data, t):
        """One message into the file; once a write has failed (the disk full, the file gone), none is tried again:
        each is counted as not written, the failure logged once and on /diagnostics as an error."""
        if self.write_error:
            self.unwritten += 1
            return
        try:
            self.writer.write(name, data, t, t)
        except OSError as exc:
            self.write_error = str(exc)
            self.unwritten += 1
            self.get_logger().error(f"aerostat-record: cannot write {self.writer.path}: {exc}; recording stopped, "
                                    "the messages from now on are counted as not written")

    def _own_status(self, data) -> bool:
        """A /diagnostics message that is this recorder's own status alone."""
        msg = deserialize_message(data, DiagnosticArray)
        return bool(msg.status) and all(s.name == "aerostat_recorder" and s.hardware_id == self._hardware_id
                                        for s in msg.status)

    def _refresh_publishers(self):
        for name in self.topics:
            self.single_publisher[name] = self.count_publishers(name) == 1

    def summary(self) -> str:
        counts = self.writer.counts
        lost = sum(self.lost.values())
        busy = {k: v for k, v in counts.items() if v}
        text = ", ".join(f"{k} {v}" for k, v in sorted(busy.items()))
        uncounted = sorted(k for k, v in busy.items() if not self.single_publisher.get(k))
        where = ", ".join(f"{k} {v}" for k, v in sorted(self.lost.items()) if v)
        return (f"{sum(counts.values())} messages on {len(busy)} topics ({text}); lost {lost}"
                + (f" ({where})" if where else "")
                + (f" (losses not countable on {', '.join(uncounted)}: several publishers)" if uncounted else ""))

    def _publish_diagnostics(self):
        lost = sum(self.lost.values())
        if self.write_error:
            level, text = "error", (f"cannot write {self.writer.path}: {self.write_error}; {self.unwritten} messages "
                                    "not written")
        else:
            level = "warn" if lost else "ok"
            text = f"recording to {self.writer.path}" + (f"; {lost} messages lost" if lost else "")
        st = diagnostic_status("aerostat_recorder", self._hardware_id, level, text,
                               {"messages": str(sum(self.writer.counts.values())), "lost": str(lost),
                                "not_written": str(self.unwritten), "write_error": self.write_error})
        msg = contract.message_class("diagnostic_msgs/msg/DiagnosticArray")()
        # on the time it records by (the latest /clock, sim time in a stack): its own status is in the file too
        ns = self.clock_ns if self.clock_ns is not None else self.get_clock().now().nanoseconds
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(int(ns), 1_000_000_000)
        msg.status = [st]
        self.pub_diag.publish(msg)

    def destroy_node(self):
        try:
            self._drain()                    # what arrived since the last drain
            self._write_early(force=True)
        except Exception as exc:  # noqa: BLE001 - a context already shut down: what was written stays
            print(f"aerostat-record: the last messages could not be taken: {exc}", flush=True)
        try:
            self.writer.close()
        except OSError as exc:                # the end of the file could not be written: it is not whole
            self.write_error = self.write_error or str(exc)
        self.taps.destroy()
        print(f"aerostat-record: {self.writer.path}: {self.summary()}", flush=True)
        if self.write_error:
            print(f"aerostat-record: {self.writer.path} is not whole: {self.write_error} ({self.unwritten} messages "
                  "not written)", flush=True)
        return super().destroy_node()


USAGE = """usage: aerostat-record [--ros-args -p NAME:=VALUE ...]

Records every topic of the contract to an MCAP file (ROS 2 profile) until Ctrl-C or SIGTERM.

parameters:
"""


def usage() -> str:
    """The --help text: what it does and its parameters (from its Param table)."""
    rows = [f"  {p.name:<16} {repr(p.default) if isinstance(p.default, str) else p.default!s:<10} {p.description}"
            for p in PARAMS]
    return USAGE + "\n".join(rows) + "\n"


def main(args=None):
    import signal
    import sys

    argv = sys.argv[1:] if args is None else list(args)
    own = argv[:argv.index("--ros-args")] if "--ros-args" in argv else argv
    if "-h" in own or "--help" in own:
        print(usage(), end="")
        return 0
    signal.signal(signal.SIGTERM, signal.default_int_handler)      # SIGTERM closes the file like Ctrl-C
    return run_node("aerostat-record", RecorderNode, (OSError, ValueError), args)


if __name__ == "__main__":
    import sys

    sys.exit(main())
