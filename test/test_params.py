"""Parameter set: presets, derived values against the table of docs/model.md §12, YAML loading and validation."""

import math

import numpy as np
import pytest

from aerostat_ros.model.dynamics import Model
from aerostat_ros.model.linear import jacobian, trim_forward
from aerostat_ros.model.params import AerostatParams, ParameterError, from_mapping, load_params, preset
from aerostat_ros.model.state import zero_state


def test_demo_preset_matches_documented_table():
    d = preset("demo_15m").derived
    assert d.volume_m3 == pytest.approx(706.86, abs=0.01)
    assert d.s_ref_m2 == pytest.approx(79.35, abs=0.01)
    assert d.total_mass_kg == pytest.approx(865.90, abs=0.01)
    assert d.main_body_mass_kg == pytest.approx(715.90, abs=0.01)
    assert d.inertia_kgm2 == pytest.approx((9342.5, 9342.5, 16107.8), abs=0.1)
    assert d.m11_kg == pytest.approx(224.55, abs=0.01)
    assert d.m33_kg == pytest.approx(1236.58, abs=0.01)
    assert d.m44_kgm2 == pytest.approx(6624.3, abs=0.1)
    assert d.k_omega2_nms2_per_rad2 == pytest.approx(7752, abs=1)
    assert d.suspension_point_m == (0.0, 0.0, 3.0)


@pytest.mark.parametrize("mass, mb, ixx", [(300.0, 565.90, 7385.0), (600.0, 265.90, 3470.0)])
def test_total_mass_is_held_when_the_nacelle_changes(mass, mb, ixx):
    d = AerostatParams(nacelle_mass_kg=mass).derived
    assert d.main_body_mass_kg == pytest.approx(mb, abs=0.01)
    assert d.inertia_kgm2[0] == pytest.approx(ixx, abs=0.1)
    assert d.m33_kg == pytest.approx(preset("demo_15m").derived.m33_kg)   # added masses do not change


def test_stratospheric_preset_floats_at_20_km():
    p = preset("stratospheric")
    d = p.derived
    assert p.altitude_m == 20000.0
    assert d.density_kgpm3 == pytest.approx(0.08891, rel=1e-3)
    assert d.density_kgpm3 * d.volume_m3 == pytest.approx(d.total_mass_kg, rel=1e-12)  # buoyancy = weight
    assert p.hull_semi_axis_c_m / p.hull_semi_axis_a_m == pytest.approx(0.4)
    assert 2 * p.hull_semi_axis_a_m == pytest.approx(35.96, abs=0.05)
    # rest is an equilibrium there too
    assert np.all(Model(p).derivative(zero_state()) == 0.0)


def test_yaml_file_overrides_a_preset(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("preset: demo_15m\nnacelle_mass_kg: 300.0\nsling_length_m: 5.0\nwind_ned_mps: [1.0, 0.0, 0.0]\n")
    p = load_params(f)
    assert p.nacelle_mass_kg == 300.0 and p.sling_length_m == 5.0 and p.wind_ned_mps == (1.0, 0.0, 0.0)
    assert load_params_roundtrip(p) == p


def load_params_roundtrip(p):
    return from_mapping(p.to_mapping())


@pytest.mark.parametrize("mapping, key", [
    ({"nacelle_mass_kgs": 1.0}, "nacelle_mass_kgs"),                     # unknown key
    ({"nacelle_mass_kg": -5.0}, "nacelle_mass_kg"),                      # negative mass
    ({"nacelle_mass_kg": 900.0}, "nacelle_mass_kg"),                     # heavier than the hull can lift
    ({"hull_semi_axis_c_m": 8.0}, "hull_semi_axis_c_m"),                 # thickness > diameter (prolate)
    ({"sling_length_m": 500.0}, "sling_length_m"),                       # longer than makes sense
    ({"sling_length_m": 0.0}, "sling_length_m"),
    ({"drag_coefficient_cd0": "big"}, "drag_coefficient_cd0"),           # wrong type
    ({"drag_coefficient_cd0": float("nan")}, "drag_coefficient_cd0"),
    ({"wind_ned_mps": [1.0, 2.0]}, "wind_ned_mps"),
    ({"hull_inertia_kgm2": [1.0, 1.0, 5.0]}, "hull_inertia_kgm2"),       # violates the triangle inequality
    ({"munk_moment_in_added_mass": "yes"}, "munk_moment_in_added_mass"),
    ({"aero_table": {"alpha_deg": [0, 1], "cx": [0, 0], "cz": [0, 0], "cm": [0, 0]}}, "aero_table"),
    ({"preset": "mars"}, "preset"),
])
def test_validation_names_the_key(mapping, key):
    with pytest.raises(ParameterError) as err:
        from_mapping(mapping)
    assert err.value.key == key
    assert repr(key) in str(err.value)


def test_invalid_yaml_file_is_rejected(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text("nacelle_mass_kg: [1, 2\n")
    with pytest.raises(ParameterError):
        load_params(f)


def test_user_coefficient_table_replaces_the_curves():
    alpha = np.linspace(-90, 90, 37)
    a = np.radians(alpha)
    table = {"alpha_deg": alpha.tolist(), "cx": (-0.4 * np.cos(a) ** 2).tolist(),
             "cz": (-2.0 * np.sin(a) * np.cos(a)).tolist(), "cm": np.zeros(37).tolist()}
    p = from_mapping({"aero_table": table})
    # twice the drag: trim speed falls by about sqrt(2) (the nacelle's small drag aside)
    u_default = trim_forward(Model(), 50.0).speed_mps
    u_table = trim_forward(Model(p), 50.0).speed_mps
    assert u_default / u_table == pytest.approx(math.sqrt(2.0), rel=0.02)


def test_munk_conventions_give_the_same_eigenvalues():
    """docs/model.md §7.3: the Munk moment in the added-mass terms or in CM, not both; the two agree."""
    conv1 = Model(AerostatParams(munk_moment_in_added_mass=True))
    conv2 = Model(AerostatParams(munk_moment_in_added_mass=False))
    t1, t2 = trim_forward(conv1, 80.0), trim_forward(conv2, 80.0)
    ev1 = np.sort_complex(np.linalg.eigvals(jacobian(conv1, t1.state, t1.wrench)))
    ev2 = np.sort_complex(np.linalg.eigvals(jacobian(conv2, t2.state, t2.wrench)))
    assert np.allclose(ev1, ev2, atol=1e-6)


BOMB = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{k}: &{k} [{', '.join(['*' + p] * 9)}]\n" for p, k in zip("abcdefg", "bcdefgh")) + "preset: *h\n"   # 9^8 items


def test_a_yaml_alias_is_refused_before_anything_is_built(tmp_path):
    from aerostat_ros.model.params import load_yaml
    from aerostat_ros.sim.world import Refusal, spawn_model

    assert len(BOMB) < 400
    with pytest.raises(Refusal, match="aliases") as refused:
        spawn_model("", BOMB)
    assert len(str(refused.value)) < 400
    path = tmp_path / "bomb.yaml"
    path.write_text(BOMB)
    with pytest.raises(ParameterError, match="aliases"):
        load_params(path)
    # the failing case: the same document without its aliases loads, and an anchor alone is harmless
    assert load_yaml("a: &a [1, 2]\nb: [3]\n") == {"a": [1, 2], "b": [3]}


def test_a_refusal_never_echoes_unbounded_input():
    with pytest.raises(ParameterError) as refused:
        from_mapping({"preset": "x" * 90_000})
    message = str(refused.value)
    assert len(message) < 400 and "characters)" in message
    with pytest.raises(ParameterError) as refused:                 # the failing case: a short value is quoted whole
        from_mapping({"preset": "zeppelin"})
    assert "'zeppelin'" in str(refused.value)


def test_a_number_with_an_exponent_and_no_dot_is_a_number():
    from aerostat_ros.model.params import load_yaml

    assert load_yaml("altitude_m: 2e4\nsmall: 1e-3\nquoted: '2e4'\n") == {"altitude_m": 20000.0, "small": 0.001,
                                                                       "quoted": "2e4"}
    assert from_mapping({"altitude_m": load_yaml("a: 1e3")["a"]}).altitude_m == 1000.0
