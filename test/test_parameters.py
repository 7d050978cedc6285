"""The one parameter type and the tables made of it: every node's Params, the MAVLink table, config/*.yaml and
docs/ros_interface.md agree, and a drift in any of them fails here."""

import ast
import re
from dataclasses import dataclass, replace

import pytest
import yaml

from aerostat_ros.cli import interface_docs
from aerostat_ros.control.nav_modes import FENCE_ACTIONS, FS_GCS_ACTIONS
from aerostat_ros.mavlink.streams import STREAMS
from aerostat_ros.param import Param, apply_changes, by_name, config_from, defaults_from, markdown_table
from aerostat_ros.control.params import NAV_TABLE
from aerostat_ros.parameters import bridge
from aerostat_ros.parameters.common import FRAME, HOME, HOME_ALT, HOME_LAT, MODEL, shown_as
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
    assert set(NAV_TABLE) <= set(params)


def config_refusals(name: str, text: str, table) -> list:
    """What is wrong with a parameter file (config/*.yaml): a name its node does not declare, a value of another
    type, a copy of the table's default (the table is the one source: a file holds only what differs), or a value
    without a comment saying why."""
    out = []
    doc = yaml.safe_load(text)
    lines = text.splitlines()
    params = by_name(table)
    for key, section in doc.items():
        for pname, value in (section["ros__parameters"] or {}).items():
            p = params.get(pname)
            where = f"{name}: {pname}"
            if p is None:
                out.append(f"{where} is not a parameter of {key}")
                continue
            if type(value) is not type(p.default):
                out.append(f"{where} = {value!r} is not a {p.kind}")
            elif value == p.default:
                out.append(f"{where} = {value!r} copies the table's default")
            at = next(i for i, line in enumerate(lines) if line.strip().startswith(f"{pname}:"))
            if "#" not in lines[at] and not lines[at - 1].strip().startswith("#"):
                out.append(f"{where} has no comment saying why it differs")
    return out


def test_config_files_hold_only_what_differs_from_the_tables_each_with_a_comment():
    seen = set()
    for path in sorted((ROOT / "config").glob("aerostat_*.yaml")):
        node = next(iter(yaml.safe_load(path.read_text()))).rsplit("/", 1)[-1]
        seen.add(node)
        assert config_refusals(path.name, path.read_text(), TABLES[node]) == []
    assert set(TABLES) <= seen | {"aerostat_recorder"}


def test_a_config_file_that_copies_a_default_or_says_not_why_is_caught():
    table = TABLES["aerostat_sim"]
    head = "/**/aerostat_sim:\n  ros__parameters:\n"
    assert config_refusals("f", head + "    publish_rate_hz: 50.0   # as the table\n", table) == [
        "f: publish_rate_hz = 50.0 copies the table's default"]
    assert config_refusals("f", head + "    publish_rate_hz: 20.0\n", table) == [
        "f: publish_rate_hz has no comment saying why it differs"]
    assert config_refusals("f", head + "    # a slower machine\n    publish_rate_hz: 20.0\n", table) == []
    assert config_refusals("f", head + "    publish_rate_hz: 20   # an int\n", table) == [
        "f: publish_rate_hz = 20 is not a double"]
    assert config_refusals("f", head + "    publish_rate: 20.0   # misspelt\n", table) == [
        "f: publish_rate is not a parameter of /**/aerostat_sim"]


def shared_refusals(tables: dict) -> list:
    """Where two tables disagree on a fact: a parameter of the same name has one default and one unit everywhere
    (the estimator's figures for the sensors are the sim's, its own range and meaning aside), and one declared in
    parameters/common.py is that very Param, bar the MAVLink id the bridge shows it by."""
    common = {p.name: p for p in (*FRAME, *MODEL, *HOME, HOME_ALT)}
    first, out = {}, []
    for node, table in tables.items():
        for p in table:
            if p.name in common and replace(p, mavlink_id=None) != common[p.name]:
                out.append(f"{node}: {p.name} is not parameters/common.py's")
            if p.name in first and (p.default, p.unit) != (first[p.name][1].default, first[p.name][1].unit):
                out.append(f"{node}: {p.name} = {p.default!r} {p.unit}, {first[p.name][0]}'s "
                           f"{first[p.name][1].default!r} {first[p.name][1].unit}")
            first.setdefault(p.name, (node, p))
    return out


def test_a_fact_shared_by_nodes_has_one_source():
    assert shared_refusals(TABLES) == []
    assert all(HOME_LAT in TABLES[node] for node in ("aerostat_sim", "aerostat_estimator", "aerostat_viewer"))
    assert shown_as(HOME_LAT, "HOME_LAT") in TABLES["aerostat_mavlink_bridge"]


def test_a_home_of_its_own_or_another_default_is_caught():
    own = replace(HOME_LAT, description="the map's home")
    assert shared_refusals({"a": (HOME_LAT,), "b": (own,)}) == ["b: home_lat_deg is not parameters/common.py's"]
    rate = Param("imu_rate_hz", 50.0, "x", unit="Hz")
    assert shared_refusals({"a": (rate,), "b": (replace(rate, default=100.0, description="y"),)}) == [
        "b: imu_rate_hz = 100.0 Hz, a's 50.0 Hz"]
    assert shared_refusals({"a": (rate,), "b": (replace(rate, description="y", read_only=True),)}) == []


def test_the_interface_page_is_the_code_and_a_missing_row_is_caught(tmp_path):
    page = (ROOT / "docs" / "ros_interface.md").read_text()
    assert page == interface_docs.page(), "docs/ros_interface.md is stale: run `make docs`"
    assert interface_docs.main(["--check", str(ROOT / "docs" / "ros_interface.md")]) == 0
    stale = tmp_path / "ros_interface.md"
    stale.write_text("\n".join(line for line in page.splitlines() if "`path_accel_mps2`" not in line))
    assert interface_docs.main(["--check", str(stale)]) == 1
    assert "`path_accel_mps2`" in markdown_table(TABLES["aerostat_controller"])


def test_choices_are_checked_in_one_place_and_a_param_that_contradicts_them_is_refused():
    p = Param("state", "b", "d", choices=("a", "b"))
    assert p.refusal("a") == "" and p.refusal("c") == "one of 'a', 'b'; got 'c'"
    assert p.range_text == "`a`, `b`"
    with pytest.raises(ValueError, match="among them"):
        Param("state", "z", "d", choices=("a", "b"))
    with pytest.raises(ValueError, match="string or an integer"):
        Param("x", 1.0, "d", choices=(1.0,))
    offsets = Param("offset", [0.0, 0.0], "d", low=-1.0, high=1.0)
    assert offsets.refusal([0.5, 0.5]) == ""
    assert offsets.refusal([0.5]) == "takes 2 numbers, got [0.5]"
    assert offsets.refusal([0.5, float("nan")]).startswith("every element finite and within -1..1")


@dataclass
@defaults_from((Param("nav_speed_mps", 1.5, "d"), Param("fence", True, "d"), Param("offset_m", [1.0, 2.0], "d")),
               prefix="nav_")
class _Config:
    speed_mps: float
    fence: bool
    offset_m: tuple
    other: int = 7


def test_a_config_takes_its_defaults_and_its_values_from_the_table_by_name():
    table = (Param("nav_speed_mps", 1.5, "d"), Param("fence", True, "d"), Param("offset_m", [1.0, 2.0], "d"))
    assert _Config() == _Config(1.5, True, (1.0, 2.0), 7)
    c = config_from(_Config, table, {"nav_speed_mps": 3.0, "offset_m": [5.0, 6.0], "unrelated": 1}, prefix="nav_",
                    other=9)
    assert c == _Config(3.0, True, (5.0, 6.0), 9)
    assert apply_changes(c, table, {"fence": False, "nav_speed_mps": 0.5, "other": 1}, prefix="nav_") == [
        "nav_speed_mps", "fence"]
    assert c == _Config(0.5, False, (5.0, 6.0), 9)                  # other is no parameter: untouched
    with pytest.raises(TypeError, match="no field"):
        config_from(_Config, table, {}, colour="red")


def test_the_bridge_builds_the_vehicle_and_the_navigator_from_the_table_with_no_list_of_names():
    from aerostat_ros.control.navigator import NavConfig
    from aerostat_ros.control.params import NAV_PREFIX
    from aerostat_ros.mavlink.vehicle import VehicleConfig

    params = by_name(bridge.PARAMS)
    nav = config_from(NavConfig, bridge.PARAMS, {"nav_wp_radius_m": 9.0, "fence_enable": True}, prefix=NAV_PREFIX)
    assert nav.wp_radius_m == 9.0 and nav.fence_enable
    assert nav.cruise_speed_mps == params["nav_cruise_speed_mps"].default
    vehicle = VehicleConfig()
    assert vehicle.state_source == params["state_source"].default == "estimate"      # it was "truth" here
    assert (vehicle.home_lat_deg, vehicle.manual_z_center) == (HOME_LAT.default, params["manual_z_center"].default)


def _literal(node) -> bool:
    if isinstance(node, ast.Constant):
        return node.value is not None
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
        return _literal(node.operand)
    if isinstance(node, (ast.Tuple, ast.List)):
        return bool(node.elts) and all(_literal(e) for e in node.elts)
    return False


def default_copies(root, tables: dict) -> list:
    """'file:line: Class.field' for each config field with a literal default that a table's parameter holds: by the
    field's name, or its class's prefix and its name (NavConfig: nav_, ImuParams: imu_).  Such a default is a copy
    of the table's (or a drifted one): the field takes it with defaults_from / from_param instead."""
    names = {p.name for table in tables.values() for p in table}
    out = []
    for path in sorted((root / "aerostat_ros").rglob("*.py")):
        tree = ast.parse(path.read_text())
        for cls in (n for n in ast.walk(tree) if isinstance(n, ast.ClassDef)):
            prefix = cls.name.lower().removesuffix("params").removesuffix("config") + "_"
            for st in cls.body:
                if isinstance(st, ast.AnnAssign) and st.value is not None and _literal(st.value):
                    field = st.target.id
                    if field in names or prefix + field in names:
                        out.append(f"{path.relative_to(root)}:{st.lineno}: {cls.name}.{field}")
    return out


# fields of the same name that are another fact, each with why (not copies of a node's parameter)
OWN_FACTS = {
    "aerostat_ros/gym/task.py: Randomization.wind_speed_mps": "the range an episode's wind is drawn from",
    "aerostat_ros/gym/task.py: TaskConfig.physics_rate_hz": "the Gymnasium task's own step (docs/gym.md)",
    "aerostat_ros/gym/task.py: TaskConfig.path_speed_mps": "the path task's speed, not the controller's",
    "aerostat_ros/model/wind.py: WindConfig.seed": "model/ stands below every table: 0 is the unseeded wind",
    "aerostat_ros/studies/endurance.py: EnduranceTask.wind_from_deg": "a study's wind (from the west), not the sim's",
}


def test_no_config_field_copies_a_tables_default():
    assert [c for c in default_copies(ROOT, TABLES) if re.sub(r":\d+:", ":", c) not in OWN_FACTS] == []


def test_a_copied_default_in_a_config_is_caught(tmp_path):
    pkg = tmp_path / "aerostat_ros"
    pkg.mkdir()
    (pkg / "vehicle.py").write_text("from dataclasses import dataclass\n\n\n@dataclass\nclass VehicleConfig:\n"
                                    "    home_lat_deg: float = 31.025\n    thrust_max_n: float = 100.0\n")
    (pkg / "imu.py").write_text("class ImuParams:\n    rate_hz: float = 50.0\n    gain: float = 2.0\n")
    (pkg / "nav.py").write_text("class NavConfig:\n    wp_radius_m: float = from_param('x')\n")
    assert default_copies(tmp_path, TABLES) == ["aerostat_ros/imu.py:2: ImuParams.rate_hz",
                                                "aerostat_ros/vehicle.py:6: VehicleConfig.home_lat_deg"]
