"""nodes/guard.py's ThrottledLog: one warning per key and period, each line bounded in length (a rejected message
of a million names wrote an 18.9 MB log line); ``sized``: a message too large for its topic refused unread."""

import pytest

from aerostat_ros.nodes.guard import MAX_LOG_CHARS, ThrottledLog


class Lines:
    def __init__(self):
        self.lines = []

    def warning(self, text):
        self.lines.append(text)


def test_a_warning_that_quotes_a_huge_input_is_cut_and_says_how_long_it_was():
    log = Lines()
    throttled = ThrottledLog(log, period_s=0.0)
    huge = "names: " + "x" * 1_000_000
    assert throttled.warning("a", huge)
    (line,) = log.lines
    assert len(line) < MAX_LOG_CHARS + 40 and line.startswith("names: xxx") and "1000007 characters" in line
    assert throttled.warning("a", "short")                  # the failing case: a short line is kept whole
    assert log.lines[-1] == "short"


def test_one_warning_per_key_and_period_and_the_suppressed_are_counted():
    log = Lines()
    throttled = ThrottledLog(log, period_s=3600.0)
    assert throttled.warning("a", "first") and not throttled.warning("a", "second")
    assert throttled.warning("b", "other key")
    throttled.period_s = 0.0
    assert throttled.warning("a", "third")
    assert log.lines == ["first", "other key", "third (1 more like it suppressed)"]


def test_a_message_too_large_for_its_topic_is_refused_before_it_is_built():
    from nav_msgs.msg import Path
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import serialize_message

    from aerostat_ros.nodes.guard import MessageTooLarge, sized

    got = []
    take = sized(got.append, Path, 65_536)
    small = Path(poses=[PoseStamped() for _ in range(10)])
    small.header.frame_id = "odom"
    take(serialize_message(small))
    assert got == [small]                                  # within the size: deserialized and handed on
    big = serialize_message(Path(poses=[PoseStamped() for _ in range(10_000)]))
    with pytest.raises(MessageTooLarge, match=f"{len(big)} bytes serialized, more than the 65536"):
        take(big)
    assert len(got) == 1                                   # the failing case: the handler never saw it
    with pytest.raises(Exception):                         # bytes that are no Path: refused, not a crash here
        take(b"\x00\x01\x00\x00\xff")
