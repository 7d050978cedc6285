"""nodes/guard.py's ThrottledLog: one warning per key and period, each line bounded in length (a rejected message
of a million names wrote an 18.9 MB log line)."""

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
