"""Lamb added masses of the oblate hull (docs/model.md §7.1): the numbers of docs/model.md §7.1 and the sphere and
disc limits."""

import math

import pytest

from aerostat_ros.model.added_mass import lamb_factors_oblate, oblate_added_masses


def test_documented_values_for_the_demo_hull():
    k = lamb_factors_oblate(7.5, 3.0)
    assert (k.k1, k.k3, k.k_rot) == pytest.approx((0.25932, 1.42809, 0.58622), abs=1e-5)


@pytest.mark.parametrize("c_over_a", [1.0, 1.0 - 1e-5, 0.999])
def test_sphere_limit(c_over_a):
    k = lamb_factors_oblate(1.0, c_over_a)
    tol = 2e-3 if c_over_a < 1 - 1e-4 else 1e-5
    assert k.k1 == pytest.approx(0.5, abs=tol)
    assert k.k3 == pytest.approx(0.5, abs=tol)
    assert k.k_rot == pytest.approx(0.0, abs=tol)


@pytest.mark.parametrize("c_over_a", [1e-3, 1e-4])
def test_disc_limit(c_over_a):
    a, rho = 2.0, 1.3
    am = oblate_added_masses(a, c_over_a * a, rho)
    assert am.m33_kg == pytest.approx(8.0 / 3.0 * rho * a ** 3, rel=3 * c_over_a)
    assert am.m44_kgm2 == pytest.approx(16.0 / 45.0 * rho * a ** 5, rel=5 * c_over_a)
    assert am.m11_kg == pytest.approx(0.0, abs=10 * c_over_a * rho * a ** 3)   # an edge-on disc moves no air


def test_prolate_is_rejected():
    with pytest.raises(ValueError):
        lamb_factors_oblate(1.0, 1.5)
    assert math.isfinite(lamb_factors_oblate(1.0, 0.5).k3)
