"""A node never dies of what comes to it: ``guarded`` turns a callback's exception into a counted, logged
refusal, ``sized`` refuses a message too large for its topic before it is built, and ``ThrottledLog`` keeps a flood
of refusals to one warning a period."""

from __future__ import annotations

import math
import time

from aerostat_ros.model.params import bounded

MAX_LOG_CHARS = 1000          # a log line that quotes what came in is cut here


class ThrottledLog:
    """At most one warning per key and period, of at most MAX_LOG_CHARS characters (a line that quotes what came in
    is cut: the throttle bounds how often, this how long); the count of suppressed ones goes into the next."""

    def __init__(self, logger, period_s: float = 1.0):
        self.logger = logger
        self.period_s = period_s
        self._last = {}
        self._suppressed = {}

    def period_passed(self, key: str) -> bool:
        return time.monotonic() - self._last.get(key, -math.inf) >= self.period_s

    def warning(self, key: str, text: str) -> bool:
        """Log now unless this key logged within the period; True when it was logged."""
        now = time.monotonic()
        if now - self._last.get(key, -math.inf) >= self.period_s:
            n = self._suppressed.pop(key, 0)
            self._last[key] = now
            self.logger.warning(bounded(text, MAX_LOG_CHARS) + (f" ({n} more like it suppressed)" if n else ""))
            return True
        self._suppressed[key] = self._suppressed.get(key, 0) + 1
        return False


def guarded(handler, refused, key):
    """``handler`` as a ROS callback that never ends the node: whatever it raises on a message (a refusal with
    its reason, or a fault nobody foresaw) goes to ``refused(key, exc)``, which counts and logs it."""
    def callback(msg):
        try:
            handler(msg)
        except Exception as exc:  # noqa: BLE001 - nothing that arrives on a topic may end a node
            refused(key, exc)
    callback.__name__ = getattr(handler, "__name__", "callback")
    return callback


class MessageTooLarge(ValueError):
    """A serialized message larger than its topic takes (contract.Topic.max_bytes)."""


def sized(handler, msg_class, max_bytes: int):
    """``handler`` of ``msg_class`` messages as a handler of their serialized bytes (a raw subscription's): bytes
    within ``max_bytes`` are deserialized and handed on; more raise MessageTooLarge before any of the message is
    built.  rclpy builds a whole message, every element of its sequences, before a callback can look at it: a
    100 000-pose Path takes seconds; its length here takes nothing."""
    from rclpy.serialization import deserialize_message

    def take(data):
        if len(data) > max_bytes:
            raise MessageTooLarge(f"{len(data)} bytes serialized, more than the {max_bytes} the topic takes; "
                                  "refused unread")
        handler(deserialize_message(data, msg_class))
    take.__name__ = getattr(handler, "__name__", "take")
    return take
