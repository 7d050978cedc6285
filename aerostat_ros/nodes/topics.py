"""The contract's topics as a node sees them: QoS from msg_schemas/, publishers without rclpy's QoS-event
handlers, subscriptions that refuse a message too large for the topic unread, frame ids with the vehicle's prefix,
the vehicle's name, and stamps to and from seconds."""

from __future__ import annotations

from builtin_interfaces.msg import Time as TimeMsg
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from aerostat_ros import contract
from aerostat_ros.nodes.cdr import stamp_parts
from aerostat_ros.nodes.guard import guarded, sized

def prefixed(prefix: str, frame):
    """A contract frame id with the vehicle's prefix (None and '' stay as they are)."""
    return f"{prefix}{frame}" if frame else frame


def vehicle_name(node) -> str:
    """The vehicle a node serves: its namespace without the slash (the diagnostics' hardware_id)."""
    return node.get_namespace().strip("/") or node.get_name()


def qos_of(topic: contract.Topic) -> QoSProfile:
    q = topic.qos
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=int(q.get("depth", 10)),
        reliability=(ReliabilityPolicy.BEST_EFFORT if q.get("reliability") == "best_effort"
                     else ReliabilityPolicy.RELIABLE),
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if q.get("durability") == "transient_local"
                    else DurabilityPolicy.VOLATILE))


def checked_subscription(node, topic: contract.Topic, handler, refused, key: str, qos=None, name=None):
    """A subscription to a contract topic (under ``name``, the topic's own by default) whose messages reach
    ``handler`` only within the topic's max_bytes (checked on the serialized bytes: a message too large is refused
    unread, nodes/guard.py ``sized``) and whose handler never ends the node: a refusal or an error goes to
    ``refused(key, exc)`` (``guarded``)."""
    return node.create_subscription(topic.msg_class, name or topic.name,
                                    guarded(sized(handler, topic.msg_class, topic.max_bytes), refused, key),
                                    qos if qos is not None else qos_of(topic), raw=True)


def quiet_publisher(node, msg_class, name: str, qos):
    """A publisher without rclpy's default QoS-event handlers (a warning, on the publisher's side, when a subscriber
    with incompatible QoS or type appears).  Each handler is a waitable that the executor sets up again around every
    callback: 13 publishers cost the sim about 45 us a wake-up, measured.  For the high-rate outputs of the sim and
    the allocator; the subscriber still warns of an incompatible QoS on its side (rclpy's and rclcpp's default)."""
    from rclpy.event_handler import PublisherEventCallbacks

    return node.create_publisher(msg_class, name, qos,
                                 event_callbacks=PublisherEventCallbacks(use_default_callbacks=False))


def stamp_of(t_s: float) -> TimeMsg:
    sec, nanosec = stamp_parts(t_s)
    return TimeMsg(sec=sec, nanosec=nanosec)


def seconds_of(stamp: TimeMsg) -> float:
    return stamp.sec + 1e-9 * stamp.nanosec
