"""The plane-geometry helpers (model/geometry.py): the angle wrap and the rotation about z."""

import math

import numpy as np
import pytest

from aerostat_ros.model.geometry import rz, rz_transpose, wrap_pi, wrap_pi_array


def test_the_float_wrap_is_the_array_wrap_bit_for_bit():
    angles = np.concatenate([np.linspace(-20.0, 20.0, 4001), [np.pi, -np.pi, 3 * np.pi, 0.0, -0.0, 1e-300]])
    assert [wrap_pi(float(a)) for a in angles] == wrap_pi_array(angles).tolist()
    assert all(-math.pi <= w < math.pi for w in wrap_pi_array(angles))


def test_the_wrap_keeps_the_angle_modulo_two_pi_and_fails_to_be_the_identity_outside():
    for a in (-7.0, -3.5, 0.3, 3.5, 100.0):
        w = wrap_pi(a)
        assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-12) and math.isclose(math.sin(w), math.sin(a),
                                                                                       abs_tol=1e-12)
    assert wrap_pi(3.5) != 3.5                       # it does wrap
    assert wrap_pi(math.pi) == -math.pi              # [-pi, pi): pi goes to -pi


def test_rz_turns_forward_into_the_heading_and_its_transpose_undoes_it():
    north, east = rz(1.0, 0.0, math.pi / 2)           # heading east: forward is east
    assert (north, east) == pytest.approx((0.0, 1.0), abs=1e-15)
    north, east = rz(0.0, 1.0, math.pi / 2)           # right of east is south
    assert (north, east) == pytest.approx((-1.0, 0.0), abs=1e-15)
    rng = np.random.default_rng(3)
    for x, y, psi in rng.uniform(-10, 10, (100, 3)):
        assert rz_transpose(*rz(x, y, psi), psi) == pytest.approx((x, y), abs=1e-12)
    assert rz(1.0, 0.0, 0.3) != pytest.approx(rz_transpose(1.0, 0.0, 0.3))     # not its own inverse
