"""The one status builder (nodes/diagnostics.py): a level by name, values as text, a level raised but never
lowered."""

import pytest
from diagnostic_msgs.msg import DiagnosticStatus

from aerostat_ros.nodes.diagnostics import LEVELS, add_values, diagnostic_status, raise_level

pytestmark = pytest.mark.unit


def test_a_status_from_a_level_name_and_values():
    st = diagnostic_status("aerostat_x", "aerostat", "warn", "coasting", {"a": "1", "b": "true"})
    assert (st.name, st.hardware_id, st.level, st.message) == ("aerostat_x", "aerostat", DiagnosticStatus.WARN,
                                                               "coasting")
    assert [(kv.key, kv.value) for kv in st.values] == [("a", "1"), ("b", "true")]
    add_values(st, {"c": "2"})
    assert [kv.key for kv in st.values] == ["a", "b", "c"]
    assert set(LEVELS) == {"ok", "warn", "error", "stale"}
    with pytest.raises(KeyError):
        diagnostic_status("aerostat_x", "aerostat", "fine", "")


def test_a_level_is_raised_but_never_lowered():
    ok = diagnostic_status("s", "v", "ok", "running")
    raise_level(ok, "warn", "falling behind")
    assert (ok.level, ok.message) == (DiagnosticStatus.WARN, "falling behind")
    error = diagnostic_status("s", "v", "error", "model fault")
    raise_level(error, "warn", "falling behind")
    assert (error.level, error.message) == (DiagnosticStatus.ERROR, "model fault")
