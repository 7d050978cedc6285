"""The one parameter type and the tables made of it: every node's Params, the MAVLink table, config/*.yaml and
docs/ros_interface.md agree, and a drift in any of them fails here."""

import pytest
import yaml

from aerostat_ros.cli import interface_docs
from aerostat_ros.control.nav_modes import FENCE_ACTIONS, FS_GCS_ACTIONS
from aerostat_ros.mavlink.streams import STREAMS
from aerostat_ros.param import Param, by_name, markdown_table
from aerostat_ros.parameters import bridge
from ros_helpers import ROOT

TABLES = {node: table for node, (_, table) in interface_docs.NODES.items()}


def test_every_table_names_each_parameter_once_with_a_meaning_and_its_default_in_range():
    for node, table in TABLES.items():
        params = by_name(table)
        for p in params.values():
            assert p.description, (node, p.name)
            if p.low is not None:
                assert all(p.low <= v <= p.high for v in (p.default if isinstance(p.default, list) else [p.default]))
    with pytest.raises(ValueError, match="twice"):
        by_name((Param("a", 1.0, "x"), Param("a", 2.0, "y")))


@pytest.mark.parametrize("bad, match", [
    (dict(default=5.0, low=0.0, high=1.0), "outside"),
    (dict(default=0.5, low=0.0), "together"),
    (dict(default="x", low=0.0, high=1.0), "for a number"),
    (dict(default=None), "no parameter type"),
    (dict(default=1.0, mavlink_id="SEVENTEEN_LETTERS"), "1..16"),
])
def test_a_param_that_contradicts_itself_is_refused(bad, match):
    with pytest.raises(ValueError, match=match):
        Param("p", description="d", **bad)


def test_kinds_follow_the_default():
    assert [Param("p", d, "d").kind for d in (True, 1, 1.0, "s", [False], [], ["a"], [1.0, 2.0])] == [
        "bool", "integer", "double", "string", "bool_array", "string_array", "string_array", "double_array"]


def test_the_mavlink_table_has_every_stream_rate_unique_short_ids_and_the_navigators_ranges():
    table = bridge.mavlink_table()
    assert all(0 < len(pid) <= 16 for pid in table)
    shown = {p.name for owner, p in table.values() if owner == "bridge"}
    assert {f"rate_{name}_hz" for name in STREAMS} <= shown
    params = by_name(bridge.PARAMS)
    assert set(FENCE_ACTIONS) == set(range(params["fence_action"].low, params["fence_action"].high + 1))
    assert set(FS_GCS_ACTIONS) | {0} == set(range(params["fs_gcs_enable"].low, params["fs_gcs_enable"].high + 1))
    assert set(bridge.NAV_FIELDS) <= set(params)


def config_files():
    for path in sorted((ROOT / "config").glob("aerostat_*.yaml")):
        doc = yaml.safe_load(path.read_text())
        for key, section in doc.items():
            yield path.name, key.rsplit("/", 1)[-1], section["ros__parameters"]


def test_every_config_file_sets_declared_parameters_to_their_defaults_with_their_types():
    seen = set()
    for name, node, values in config_files():
        seen.add(node)
        params = by_name(TABLES[node])
        for key, value in values.items():
            assert key in params, f"{name}: {key} is not a parameter of {node}"
            p = params[key]
            assert type(value) is type(p.default), f"{name}: {key} = {value!r} is not a {p.kind}"
            assert value == p.default, f"{name}: {key} = {value!r}, the table's default is {p.default!r}"
    assert {"aerostat_sim", "aerostat_allocator", "aerostat_controller", "aerostat_mavlink_bridge"} <= seen


def test_the_interface_page_is_the_code_and_a_missing_row_is_caught(tmp_path):
    page = (ROOT / "docs" / "ros_interface.md").read_text()
    assert page == interface_docs.page(), "docs/ros_interface.md is stale: run `make docs`"
    assert interface_docs.main(["--check", str(ROOT / "docs" / "ros_interface.md")]) == 0
    stale = tmp_path / "ros_interface.md"
    stale.write_text("\n".join(line for line in page.splitlines() if "`path_accel_mps2`" not in line))
    assert interface_docs.main(["--check", str(stale)]) == 1
    assert "`path_accel_mps2`" in markdown_table(TABLES["aerostat_controller"])
