"""SimTime (nodes/timing.py): use_sim_time without an executor callback per /clock.  The node clock follows the
newest /clock within a poll, ROS-time timers fire as it passes them, a burst of /clock costs a poll, not a
callback each, use_sim_time can be switched off and on again, and a negative /clock is refused."""

import time

import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from aerostat_ros.nodes.timing import SIM_TIME_POLL_HZ, SimTime, Taps
from aerostat_ros.nodes.topics import stamp_of

pytestmark = [pytest.mark.integration, pytest.mark.usefixtures("ros")]


@pytest.fixture
def rig():
    """(node with use_sim_time and SimTime, /clock publisher, executor spinning both)."""
    node = Node("sim_time_subject", parameter_overrides=[Parameter("use_sim_time", value=True)])
    node.sim_time = SimTime(node)
    source = Node("sim_time_source")
    pub = source.create_publisher(Clock, "/clock", 1000)
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    ex.add_node(source)
    end = time.monotonic() + 10
    while pub.get_subscription_count() < 1 and time.monotonic() < end:
        ex.spin_once(timeout_sec=0.05)
    yield node, pub, ex
    ex.shutdown()
    Taps.of(node).destroy()
    node.destroy_node()
    source.destroy_node()


def spin_until(ex, predicate, timeout=5.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        ex.spin_once(timeout_sec=0.01)
    return predicate()


def now_s(node):
    return node.get_clock().now().nanoseconds * 1e-9


def test_the_clock_follows_clock_messages_without_a_callback_for_each(rig):
    node, pub, ex = rig
    assert "/clock" not in [s.topic_name for s in node.subscriptions]      # rclpy's own subscription is gone
    pub.publish(Clock(clock=stamp_of(5.0)))
    assert spin_until(ex, lambda: now_s(node) == 5.0)
    polls0, w0 = node.sim_time.polls, time.monotonic()
    for k in range(1, 501):                                                # a lock-step's burst
        pub.publish(Clock(clock=stamp_of(5.0 + 0.005 * k)))
    assert spin_until(ex, lambda: abs(now_s(node) - 7.5) < 1e-9)
    polls = node.sim_time.polls - polls0
    assert polls <= (time.monotonic() - w0) * SIM_TIME_POLL_HZ * 1.5 + 3 < 500


def test_ros_time_timers_fire_as_sim_time_passes_them(rig):
    node, pub, ex = rig
    fired = []
    pub.publish(Clock(clock=stamp_of(1.0)))
    assert spin_until(ex, lambda: now_s(node) == 1.0)
    node.create_timer(1.0, lambda: fired.append(now_s(node)))
    ex.spin_once(timeout_sec=0.1)
    assert not fired                                        # sim time stands still: the timer waits
    for t in (1.5, 2.0, 2.5, 3.0, 3.5):
        pub.publish(Clock(clock=stamp_of(t)))
        spin_until(ex, lambda t=t: now_s(node) == t)
    assert spin_until(ex, lambda: len(fired) >= 2)
    assert all(f >= 2.0 for f in fired)


def test_use_sim_time_switches_off_to_wall_time_and_back(rig):
    node, pub, ex = rig
    pub.publish(Clock(clock=stamp_of(3.0)))
    assert spin_until(ex, lambda: now_s(node) == 3.0)
    node.set_parameters([Parameter("use_sim_time", value=False)])
    assert abs(now_s(node) - time.time()) < 1.0
    assert not Taps.of(node).subs                          # no /clock reader left: the sim need not send to it
    node.set_parameters([Parameter("use_sim_time", value=True)])
    pub.publish(Clock(clock=stamp_of(4.0)))
    assert spin_until(ex, lambda: now_s(node) == 4.0)


def test_a_negative_clock_is_refused_counted_and_the_last_time_kept(rig):
    node, pub, ex = rig
    pub.publish(Clock(clock=stamp_of(2.0)))
    assert spin_until(ex, lambda: now_s(node) == 2.0)
    bad = Clock()
    bad.clock.sec = -7
    pub.publish(bad)
    assert spin_until(ex, lambda: node.sim_time.rejected == 1)
    assert now_s(node) == 2.0
    pub.publish(Clock(clock=stamp_of(2.5)))                 # and it goes on
    assert spin_until(ex, lambda: now_s(node) == 2.5)
