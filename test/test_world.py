"""The sim's entities as the standard simulator interface sees them (aerostat_ros.sim.world), without ROS: states in
the world frame against the engine's own motion, a state set and read back, filters, bounds, spawn requests and
their refusals."""

import math
import os

import numpy as np
import pytest

from aerostat_ros import frames
from aerostat_ros.model.params import preset
from aerostat_ros.model.state import EULER, POSITION, RATES, SLING, VELOCITY, make_state
from aerostat_ros.sim import world
from aerostat_ros.sim.engine import SimEngine
from aerostat_ros.sim.world import Refusal
from ros_helpers import ROOT

TILTED = dict(phi=0.05, theta=-0.08, psi=2.3, u=1.2, v=-0.4, w=0.3, p=0.02, q=-0.03, r=0.05)


def moving_engine():
    return SimEngine(preset("demo_15m"), 200.0, command_timeout_s=1e9, initial_state=make_state(**TILTED))


def test_the_world_velocity_and_acceleration_are_the_derivatives_of_the_world_position_and_velocity():
    """Central differences of the engine's own motion, read through world_state, against world_state's velocity and
    acceleration: every frame convention in it is checked (NED -> ENU, FRD -> world, the w x v term)."""
    e = moving_engine()
    dt = e.dt
    states = []
    for _ in range(3):
        states.append(world.world_state(e.x, e.state_derivative()))
        e.step(1)
    before, mid, after = states
    velocity = (after.position_m - before.position_m) / (2 * dt)
    accel = (after.linear_mps - before.linear_mps) / (2 * dt)
    angular_accel = (after.angular_radps - before.angular_radps) / (2 * dt)
    assert np.linalg.norm(mid.linear_mps) > 1.0
    np.testing.assert_allclose(mid.linear_mps, velocity, atol=2e-4)
    np.testing.assert_allclose(mid.linear_accel_mps2, accel, atol=2e-3)
    np.testing.assert_allclose(mid.angular_accel_radps2, angular_accel, atol=2e-3)
    # the failing case: the body velocity taken as the world's (the rotation left out) is far off
    assert np.linalg.norm(frames.frd_to_flu(e.x[VELOCITY]) - velocity) > 0.5


def test_the_world_orientation_is_the_odometrys():
    e = moving_engine()
    s = world.world_state(e.x, e.state_derivative())
    np.testing.assert_allclose(s.orientation_wxyz, frames.attitude_enu_flu(*e.x[EULER]), atol=1e-12)


def test_a_state_set_in_the_world_reads_back_the_same():
    e = moving_engine()
    q_wxyz = frames.attitude_enu_flu(0.1, -0.05, 0.7)
    x = world.placed_state(e.x, [10.0, -20.0, 5.0], [*q_wxyz[1:], q_wxyz[0]], [1.0, 2.0, -0.5], [0.01, -0.02, 0.03])
    assert e.place(x) == ""
    s = world.world_state(e.x, e.state_derivative())
    np.testing.assert_allclose(s.position_m, [10.0, -20.0, 5.0], atol=1e-12)
    np.testing.assert_allclose(s.orientation_wxyz, q_wxyz, atol=1e-12)
    np.testing.assert_allclose(s.linear_mps, [1.0, 2.0, -0.5], atol=1e-12)
    np.testing.assert_allclose(s.angular_radps, [0.01, -0.02, 0.03], atol=1e-12)
    np.testing.assert_allclose(e.x[POSITION], [-20.0, 10.0, -5.0])          # NED
    assert np.linalg.norm(e.x[RATES]) > 0


@pytest.mark.parametrize("position, orientation, linear, code", [
    ([math.nan, 0, 0], [0, 0, 0, 1], [0, 0, 0], world.SET_STATE_INVALID_POSE),
    ([0, 0, 0], [0, 0, 0, 0], [0, 0, 0], world.SET_STATE_INVALID_POSE),
    ([0, 0, 0], [0, 0, 0, 2], [0, 0, 0], world.SET_STATE_INVALID_POSE),
    ([0, 0, 0], [0, 0, math.inf, 1], [0, 0, 0], world.SET_STATE_INVALID_POSE),
    ([2e6, 0, 0], [0, 0, 0, 1], [0, 0, 0], world.SET_STATE_INVALID_POSE),
    ([0, 0, 0], [0, 0, 0, 1], [math.nan, 0, 0], world.OPERATION_FAILED),
    ([0, 0, 0], [0, 0, 0, 1], [1e3, 0, 0], world.OPERATION_FAILED),
])
def test_a_bad_state_is_refused_with_its_code(position, orientation, linear, code):
    e = moving_engine()
    with pytest.raises(Refusal) as refusal:
        world.placed_state(e.x, position, orientation, linear, [0, 0, 0])
    assert refusal.value.code == code and refusal.value.message


def test_the_engine_refuses_a_state_the_model_cannot_be_in_and_keeps_its_own():
    e = moving_engine()
    kept = e.x.copy()
    x = e.x.copy()
    x[SLING] = [5.0, 0.0]                               # the nacelle 5 m aft on a 1 m sling
    assert "sling" in e.place(x)
    np.testing.assert_array_equal(e.x, kept)
    e.fault = RuntimeError("test fault")                # a faulted vehicle is reset first
    assert "reset first" in e.place(kept)
    e.fault = None
    x = e.x.copy()
    x[POSITION] = [1.0, 2.0, -3.0]
    assert e.place(x) == ""                             # the failing case: a state it can be in is taken
    np.testing.assert_array_equal(e.x, x)



def test_the_engine_refuses_a_state_it_cannot_fly_on_from():
    from aerostat_ros.model.state import P, U

    e = moving_engine()
    kept = e.x.copy()
    for axis, value in ((U, 100.0), (P, 10.0)):          # the twist's documented limits: the sling goes horizontal
        x = kept.copy()
        x[axis] = value
        assert "sling near horizontal" in e.place(x), axis
        np.testing.assert_array_equal(e.x, kept)
    x = kept.copy()
    x[U] = 5.0                                           # the failing case: a brisk 5 m/s it flies on from
    assert e.place(x) == ""


def test_frames_other_than_the_world_are_refused():
    world.check_frame("", ["aerostat/odom"])
    world.check_frame("world", ["aerostat/odom"])
    world.check_frame("aerostat/odom", ["aerostat/odom"])
    with pytest.raises(Refusal) as refusal:
        world.check_frame("map", ["aerostat/odom"])
    assert refusal.value.code == world.NOT_FOUND and "map" in refusal.value.message


def test_bounds_overlap_a_box_and_a_sphere_and_refuse_a_hull():
    low, high = world.vehicle_box(preset("demo_15m"))
    np.testing.assert_allclose(low, [-7.5, -7.5, -5.0])
    np.testing.assert_allclose(high, [7.5, 7.5, 3.0])
    e = moving_engine()
    box = world.world_box(e.params, world.world_state(e.x, e.state_derivative()))
    near = world.checked_bounds(world.BOUNDS_BOX, [(5, 5, 0), (20, 20, 5)])
    far = world.checked_bounds(world.BOUNDS_BOX, [(50, 50, 0), (60, 60, 5)])
    assert world.overlaps(near, box) and not world.overlaps(far, box)
    assert world.overlaps(world.checked_bounds(world.BOUNDS_SPHERE, [(15, 0, 0), (8, 0, 0)]), box)
    assert not world.overlaps(world.checked_bounds(world.BOUNDS_SPHERE, [(30, 0, 0), (8, 0, 0)]), box)
    for kind, points, code in ((world.BOUNDS_CONVEX_HULL, [(0, 0, 0)] * 3, world.FEATURE_UNSUPPORTED),
                               (world.BOUNDS_BOX, [(0, 0, 0)], world.OPERATION_FAILED),
                               (world.BOUNDS_SPHERE, [(0, 0, 0), (-1, 0, 0)], world.OPERATION_FAILED),
                               (world.BOUNDS_BOX, [(math.nan, 0, 0), (1, 1, 1)], world.OPERATION_FAILED),
                               (9, [], world.OPERATION_FAILED)):
        with pytest.raises(Refusal) as refusal:
            world.checked_bounds(kind, points)
        assert refusal.value.code == code


BACKTRACKING = """
import sys
from aerostat_ros.sim import world
for pattern, name in (("^(a|a)+b", "a" * 40), (".*" * 36 + "X", "aerostat" * 8)):
    assert not world.name_pattern(pattern).search(name)
print("answered")
"""


def test_a_name_filter_cannot_backtrack():
    # With Python's re these take 2^40 and 64^36 steps: the process would not answer in the hour.  The 60 s limit
    # only stops a hang; RE2 answers in microseconds.
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", BACKTRACKING], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and done.stdout.strip() == "answered", done.stderr
    for pattern in ("x" * 257, "(a)\\1", "(?=a)"):                  # too long, a backreference, a lookahead
        with pytest.raises(Refusal, match="name filter"):
            world.name_pattern(pattern)
    assert world.name_pattern("x" * 256).search("x" * 256)          # the failing case: at the limit it matches


def test_names_filters_and_tags():
    assert world.name_pattern("^aerostat[0-9]+$").search("aerostat12")
    with pytest.raises(Refusal):
        world.name_pattern("([")
    assert world.tags_match(["a", "b"], [], world.FILTER_MODE_ALL)
    assert world.tags_match(["a", "b"], ["b", "c"], world.FILTER_MODE_ANY)
    assert not world.tags_match(["a", "b"], ["b", "c"], world.FILTER_MODE_ALL)
    with pytest.raises(Refusal):
        world.tags_match(["a"], ["a"], 7)


def test_spawn_names_and_namespaces():
    assert world.spawn_name("b2", False, ["aerostat"]) == "b2"
    assert world.spawn_name("b2", True, ["b2", "b2_2"]) == "b2_3"
    assert world.spawn_name("", True, []) == "aerostat_2"
    for name, renaming, code in (("b2", False, world.NAME_NOT_UNIQUE), ("2b", True, world.NAME_INVALID),
                                 ("a-b", True, world.NAME_INVALID), ("", False, world.NAME_INVALID),
                                 ("a/b", True, world.NAME_INVALID)):
        with pytest.raises(Refusal) as refusal:
            world.spawn_name(name, renaming, ["b2"])
        assert refusal.value.code == code
    assert world.spawn_namespace("", "b2", ["aerostat"]) == "b2"
    assert world.spawn_namespace("/fleet/b2", "b2", ["aerostat"]) == "fleet/b2"
    for namespace in ("/aerostat", "/", "/9x", "a//b", "a b"):
        with pytest.raises(Refusal) as refusal:
            world.spawn_namespace(namespace, "b2", ["aerostat"])
        assert refusal.value.code == world.NAMESPACE_INVALID


def test_spawn_models_from_a_preset_a_file_and_text(tmp_path):
    params, label = world.spawn_model("preset://stratospheric", "")
    assert label == "preset://stratospheric" and params.altitude_m == 20_000.0
    path = ROOT / "config" / "demo_15m.yaml"
    params, label = world.spawn_model(f"file://{path}", "", [ROOT / "config"])
    assert label == f"file://{path.resolve()}"
    params, label = world.spawn_model("", "sling_length_m: 5.0\n")
    assert params.sling_length_m == 5.0 and label == "resource_string"
    (tmp_path / "bad.yaml").write_text("sling_length_m: [1, 2\n")
    (tmp_path / "wrong.yaml").write_text("sling_length_m: -3\n")
    (tmp_path / "models").mkdir()
    (tmp_path / "outside.yaml").write_text("sling_length_m: 2.0\n")             # a good model, outside the folder
    (tmp_path / "models" / "link.yaml").symlink_to(tmp_path / "outside.yaml")
    folders = [tmp_path / "models", tmp_path]
    assert world.spawn_model(str(tmp_path / "outside.yaml"), "", [tmp_path])[0].sling_length_m == 2.0
    for uri in (str(tmp_path / "outside.yaml"), f"file://{tmp_path}/models/{os.pardir}/outside.yaml",
                str(tmp_path / "models" / "link.yaml"), f"file://{path}"):
        with pytest.raises(Refusal) as refusal:           # outside the one model folder: refused before it is read
            world.spawn_model(uri, "", [tmp_path / "models"])
        assert refusal.value.code == world.NOT_FOUND and "model folders" in refusal.value.message
    for uri, text, code in (("preset://demo_16m", "", world.NOT_FOUND), ("model.urdf", "", world.UNSUPPORTED_FORMAT),
                            ("http://x/y.yaml", "", world.UNSUPPORTED_FORMAT), (str(tmp_path / "none.yaml"), "",
                                                                                world.NOT_FOUND),
                            (str(tmp_path / "bad.yaml"), "", world.RESOURCE_PARSE_ERROR),
                            (str(tmp_path / "wrong.yaml"), "", world.RESOURCE_PARSE_ERROR),
                            ("", "", world.NO_RESOURCE), ("", "[1, 2]", world.RESOURCE_PARSE_ERROR),
                            ("", "sling_length_m: .nan", world.RESOURCE_PARSE_ERROR),
                            ("", "no_such_parameter: 1", world.RESOURCE_PARSE_ERROR),
                            ("", "x" * (world.MAX_MODEL_TEXT + 1), world.RESOURCE_PARSE_ERROR)):
        with pytest.raises(Refusal) as refusal:
            world.spawn_model(uri, text, folders)
        assert refusal.value.code == code, (uri, text[:20], refusal.value.message)


def test_spawnables_list_the_presets_and_the_model_files_not_the_node_files():
    uris = [uri for uri, _ in world.spawnables(ROOT / "config")]
    assert "preset://demo_15m" in uris and "preset://stratospheric" in uris
    assert any(u.endswith("/config/stratospheric.yaml") for u in uris)
    assert not any("aerostat_sim" in u for u in uris)


def test_named_poses_are_home_and_each_start():
    x = make_state(x=10.0, y=-5.0, z=-2.0, psi=0.5)
    poses = world.named_poses({"b2": x})
    assert [p.name for p in poses] == ["home", "b2/start"]
    np.testing.assert_allclose(poses[1].position_m, [-5.0, 10.0, 2.0])
