"""Time in a node without an executor callback for every message: ``Taps`` (subscriptions drained in batches
from a timer), ``SimTime`` (use_sim_time from the newest /clock, polled), and a service request's age."""

from __future__ import annotations

import time

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.time import Time

from aerostat_ros.nodes.guard import ThrottledLog
from aerostat_ros.nodes.rclpy_internals import detach_time_source, take_messages

def request_age_s(service) -> float:
    """Seconds since the client sent the request being served (0 when the middleware gives no stamp)."""
    info = getattr(service, "last_request_info", None)
    sent_ns = getattr(info, "source_timestamp", 0) if info is not None else 0
    return max(0.0, (time.time_ns() - sent_ns) * 1e-9) if sent_ns > 0 else 0.0


class Taps:
    """Subscriptions that no executor runs: their messages wait in the middleware's history (KEEP_LAST of the
    QoS depth) until ``drain`` takes them, all at once, from a timer.  For a node that takes many messages and
    needs them in batches, not one callback each (the recorder, the viewer, sim time): rclpy's executor rebuilds
    its wait set around every callback, which costs far more than the take itself.  The subscriptions belong to a
    second node in the owner's context, named ``<owner>_taps`` (one per owner: ``Taps.of``); topic names are
    resolved by the owner (its namespace and remappings)."""

    def __init__(self, owner: "rclpy.node.Node"):
        from rclpy.node import Node

        self.owner = owner
        self.node = Node(f"{owner.get_name()}_taps", namespace=owner.get_namespace(), context=owner.context,
                         start_parameter_services=False, enable_rosout=False)
        self.subs = []

    @classmethod
    def of(cls, owner: "rclpy.node.Node") -> "Taps":
        """The owner's one Taps, made on first use."""
        if getattr(owner, "_aerostat_taps", None) is None:
            owner._aerostat_taps = cls(owner)
        return owner._aerostat_taps

    def add(self, msg_class, topic: str, qos, raw: bool = False):
        sub = self.node.create_subscription(msg_class, self.owner.resolve_topic_name(topic), lambda *_: None, qos,
                                            raw=raw)
        self.subs.append(sub)
        return sub

    @staticmethod
    def drain(sub, limit: int = 100_000):
        """[(message, info)] waiting on one subscription (serialized bytes for a raw one), oldest first."""
        return take_messages(sub, limit)

    def remove(self, sub):
        self.subs.remove(sub)
        self.node.destroy_subscription(sub)

    def destroy(self):
        if self.subs is not None:
            self.subs = None
            self.node.destroy_node()


SIM_TIME_POLL_HZ = 100.0      # wall: how often SimTime sets a node's clock from the newest /clock


class SimTime:
    """``use_sim_time`` without an executor callback for every /clock message.

    rclpy's own TimeSource takes each /clock as a callback of the node's executor, about 150-250 us apiece on a
    small machine, and a lock-stepped or as-fast-as-possible sim sends thousands a second to every node.  Here, while
    use_sim_time is true, /clock waits in a tap that keeps only the newest message, and a steady timer sets the
    node's clock from it SIM_TIME_POLL_HZ times a wall second: the clock follows /clock to within one poll, and
    ROS-time timers fire as it passes them.  rclpy's TimeSource still turns ROS time on and off as use_sim_time
    changes; only its subscription is dropped (nodes/rclpy_internals.py).  ``run_node`` gives every
    node one."""

    def __init__(self, node: "rclpy.node.Node"):
        from rosgraph_msgs.msg import Clock as ClockMsg

        self.node, self.msg_class = node, ClockMsg
        detach_time_source(node)                  # its /clock subscription goes; its use_sim_time switch stays
        self.sub = self.timer = None
        self.polls = self.rejected = 0
        self.throttled = ThrottledLog(node.get_logger())
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._follow(node.get_parameter("use_sim_time").value)
        node.add_post_set_parameters_callback(self._on_parameters)

    def _on_parameters(self, parameters):
        for prm in parameters:
            if prm.name == "use_sim_time":
                self._follow(prm.value is True)

    def _follow(self, on: bool):
        if on and self.sub is None:
            self.sub = Taps.of(self.node).add(self.msg_class, "/clock",
                                              QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
            self.timer = self.node.create_timer(1.0 / SIM_TIME_POLL_HZ, self.poll, clock=self._steady)
        elif not on and self.sub is not None:
            self.node.destroy_timer(self.timer)
            Taps.of(self.node).remove(self.sub)
            self.sub = self.timer = None

    def poll(self):
        """Set the node clock from the newest /clock waiting (nothing when none came since the last poll).  A
        negative time is refused, counted and logged; the clock keeps its last good time."""
        self.polls += 1
        got = Taps.drain(self.sub, limit=2) if self.sub is not None else []
        if not got:
            return
        stamp = got[-1][0].clock
        if stamp.sec < 0:
            self.rejected += 1
            self.throttled.warning("clock", f"/clock at {stamp.sec} s {stamp.nanosec} ns refused ({self.rejected} so "
                                            "far): sim time is never negative; the clock keeps its last time")
            return
        self.node.get_clock().set_ros_time_override(Time.from_msg(stamp))
