"""Thruster geometry (docs/model.md §9): h(delta) and the extended-thrust matrix B."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from aerostat_ros.model.thrusters import (extended_thrust_matrix, join_components, split_components,
                                          thrust_matrix, wrench_from_thrusters)

ARM = 7.5


def test_b_has_rank_6_and_the_documented_null_space():
    b = extended_thrust_matrix(ARM)
    assert b.shape == (6, 8)
    assert np.linalg.matrix_rank(b) == 6
    z_alt = np.array([1, 0, -1, 0, 1, 0, -1, 0], dtype=float)
    t_alt = np.array([0, 1, 0, -1, 0, 1, 0, -1], dtype=float)
    assert np.allclose(b @ z_alt, 0.0) and np.allclose(b @ t_alt, 0.0)


def test_b_matches_the_documented_table():
    expected = np.array([
        [0, 0, 0, -1, 0, 0, 0, 1],
        [0, 1, 0, 0, 0, -1, 0, 0],
        [-1, 0, -1, 0, -1, 0, -1, 0],
        [0, 0, -ARM, 0, 0, 0, ARM, 0],
        [ARM, 0, 0, 0, -ARM, 0, 0, 0],
        [0, ARM, 0, ARM, 0, ARM, 0, ARM],
    ], dtype=float)
    assert np.allclose(extended_thrust_matrix(ARM), expected, atol=1e-12)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(0.0, 200.0), min_size=4, max_size=4),
       st.lists(st.floats(-np.pi, np.pi), min_size=4, max_size=4))
def test_h_delta_f_equals_b_times_split_components(f, delta):
    lhs = thrust_matrix(delta, ARM) @ np.array(f)
    rhs = extended_thrust_matrix(ARM) @ split_components(f, delta)
    assert np.allclose(lhs, rhs, atol=1e-9)


def test_side_thrusters_tilted_make_pure_forward_force():
    # docs/model.md §9.2 example: f2 = f4 = 25 N at delta2 = -90 deg, delta4 = +90 deg gives X = 50 N
    tau = wrench_from_thrusters([0, 25, 0, 25], np.radians([0, -90, 0, 90]), ARM)
    assert np.allclose(tau, [50, 0, 0, 0, 0, 0], atol=1e-12)


def test_join_keeps_the_previous_tilt_at_zero_thrust():
    f, delta = join_components(np.zeros(8), previous_tilt_rad=[0.1, 0.2, 0.3, 0.4])
    assert np.all(f == 0) and np.allclose(delta, [0.1, 0.2, 0.3, 0.4])
    f, delta = join_components(split_components([1, 2, 3, 4], [0.5, -0.5, 1.0, -1.0]))
    assert np.allclose(f, [1, 2, 3, 4]) and np.allclose(delta, [0.5, -0.5, 1.0, -1.0])


def test_wrong_sizes_are_rejected():
    with pytest.raises(ValueError):
        thrust_matrix([0.0, 0.0, 0.0], ARM)
    with pytest.raises(ValueError):
        wrench_from_thrusters([1.0, 2.0], [0, 0, 0, 0], ARM)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(0.0, 200.0), min_size=4, max_size=4),
       st.lists(st.floats(-np.pi, np.pi), min_size=4, max_size=4))
def test_fast_wrench_equals_h_delta_f(f, delta):
    assert np.allclose(wrench_from_thrusters(f, delta, ARM), thrust_matrix(delta, ARM) @ np.array(f), atol=1e-9)
