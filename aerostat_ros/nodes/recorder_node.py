"""aerostat-record: every topic of the contract (msg_schemas/, every node's, resolved in this node's namespace) to
an MCAP file in the ROS 2 profile, as rosbag2 would write it (rosbag2 itself is not on PyPI).

The messages are taken serialized (raw subscriptions: no decode, no re-encode) and written with the node clock's
time (sim time in a stack) as log time.  Losses are counted, not guessed: on a topic with one publisher, a gap
in the messages' publication sequence numbers is a message dropped before it got here (rclpy does not say which
publisher sent a message, so topics with several, such as /diagnostics, are not counted and are named as such);
the count per topic is logged on exit and in /diagnostics.  Ctrl-C (SIGINT) or SIGTERM closes the file properly.
"""

from __future__ import annotations

import time
from pathlib import Path

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from aerostat_ros import contract
from aerostat_ros.nodes.common import S, declare_parameters, run_node
from aerostat_ros.recording.writer import Ros2McapWriter, qos_yaml

RECEIVE_DEPTH = 10000         # the subscriptions' history: room for bursts (a lock-step call sends a /clock per step)

PARAMETERS = {
    "output": ("", S, "the MCAP file to write (default runs/aerostat-<date>-<time>.mcap in the working directory)",
               None, None, True),
}


def contract_topics(namespace: str):
    """{resolved name: Topic} over every node's contract, each name once."""
    out = {}
    for c in contract.all_contracts():
        for t in c.topics.values():
            out.setdefault(contract.resolve(t.name, namespace), t)
    return out


class RecorderNode(Node):
    def __init__(self, **kwargs):
        super().__init__("aerostat_recorder", namespace=contract.DEFAULT_NAMESPACE, **kwargs)
        p = declare_parameters(self, PARAMETERS)
        path = Path(p["output"] or f"runs/aerostat-{time.strftime('%Y%m%d-%H%M%S')}.mcap")
        self.writer = Ros2McapWriter(path)
        self.topics = contract_topics(self.get_namespace())
        self.lost = {}
        self._last_seq = {}
        self.single_publisher = {}           # topic -> True while it has exactly one publisher (graph, each second)
        for name, topic in sorted(self.topics.items()):
            q = topic.qos
            reliable = q.get("reliability") != "best_effort"
            latched = q.get("durability") == "transient_local"
            self.writer.add_channel(name, topic.type, qos_yaml(reliable, int(q.get("depth", 10)), latched))
            self.lost[name] = 0
            qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=RECEIVE_DEPTH,
                             reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
            self.create_subscription(topic.msg_class, name, self._callback(name), qos, raw=True)
        self.pub_diag = self.create_publisher(contract.message_class("diagnostic_msgs/msg/DiagnosticArray"),
                                              "/diagnostics", 10)
        self.create_timer(1.0, self._publish_diagnostics)
        self.create_timer(1.0, self._refresh_publishers)
        self._refresh_publishers()
        self.get_logger().info(f"aerostat-record: {len(self.topics)} topics -> {path}")

    def _callback(self, name):
        def on_message(data, info):
            now = self.get_clock().now().nanoseconds
            self.writer.write(name, data, now, now)
            seq = info.get("publication_sequence_number") if isinstance(info, dict) else None
            if seq and self.single_publisher.get(name):
                last = self._last_seq.get(name)
                if last is not None and seq > last + 1:
                    self.lost[name] += seq - last - 1
                self._last_seq[name] = seq
            else:
                self._last_seq.pop(name, None)
        return on_message

    def _refresh_publishers(self):
        for name in self.topics:
            self.single_publisher[name] = self.count_publishers(name) == 1

    def summary(self) -> str:
        counts = self.writer.counts
        lost = sum(self.lost.values())
        busy = {k: v for k, v in counts.items() if v}
        text = ", ".join(f"{k} {v}" for k, v in sorted(busy.items()))
        uncounted = sorted(k for k, v in busy.items() if not self.single_publisher.get(k))
        return (f"{sum(counts.values())} messages on {len(busy)} topics ({text}); lost {lost}"
                + (f" (losses not countable on {', '.join(uncounted)}: several publishers)" if uncounted else ""))

    def _publish_diagnostics(self):
        st = DiagnosticStatus(name="aerostat_recorder", hardware_id=self.get_namespace().strip("/") or "recorder")
        lost = sum(self.lost.values())
        st.level = DiagnosticStatus.WARN if lost else DiagnosticStatus.OK
        st.message = f"recording to {self.writer.path}" + (f"; {lost} messages lost" if lost else "")
        st.values = [KeyValue(key="messages", value=str(sum(self.writer.counts.values()))),
                     KeyValue(key="lost", value=str(lost))]
        msg = contract.message_class("diagnostic_msgs/msg/DiagnosticArray")()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.status = [st]
        self.pub_diag.publish(msg)

    def destroy_node(self):
        self.writer.close()
        print(f"aerostat-record: {self.writer.path}: {self.summary()}", flush=True)
        return super().destroy_node()


def main(args=None):
    import signal

    signal.signal(signal.SIGTERM, signal.default_int_handler)      # SIGTERM closes the file like Ctrl-C
    return run_node("aerostat-record", RecorderNode, (OSError, ValueError), args)


if __name__ == "__main__":
    import sys

    sys.exit(main())
