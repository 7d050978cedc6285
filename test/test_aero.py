"""Hull coefficient curves (docs/model.md §6.3): the kernel's splines against the analytic shapes, the slope at
alpha = 0 (where CZ's cross-flow term has a jump in its second derivative), user tables and the Munk fold."""

import math

import numpy as np
import pytest

from aerostat_ros.model import aero
from aerostat_ros.model.params import AerostatParams

PARAMS = AerostatParams()
CD0, CN_ALPHA, CDC = (PARAMS.drag_coefficient_cd0, PARAMS.normal_force_slope_per_rad,
                      PARAMS.crossflow_drag_coefficient)
H = 1e-6


def analytic(alpha):
    s, c = np.sin(alpha), np.cos(alpha)
    return -CD0 * c * c, -CN_ALPHA * s * c - CDC * s * np.abs(s)


def cz_slope_at_zero(spline):
    return (aero.evaluate(spline, H)[1] - aero.evaluate(spline, -H)[1]) / (2 * H)


def test_the_kernels_splines_follow_the_analytic_curves():
    alpha = np.linspace(aero.ALPHA_MIN_RAD, aero.ALPHA_MAX_RAD, 100_001)
    cx, cz, cm = aero.evaluate(PARAMS.derived.spline, alpha)
    cx_ref, cz_ref = analytic(alpha)
    assert np.max(np.abs(cx - cx_ref)) < 1e-8
    assert np.max(np.abs(cz - cz_ref)) < 1e-8
    assert np.max(np.abs(cm)) == 0.0                      # CM_alpha,v = 0 in the calibrated set


def test_cz_slope_at_zero_is_the_normal_force_slope():
    spline = PARAMS.derived.spline
    assert cz_slope_at_zero(spline) == pytest.approx(-CN_ALPHA, rel=1e-6)
    # both one-sided slopes, not only their mean
    right = (aero.evaluate(spline, H)[1] - aero.evaluate(spline, 0.0)[1]) / H
    left = (aero.evaluate(spline, 0.0)[1] - aero.evaluate(spline, -H)[1]) / H
    assert right == pytest.approx(-CN_ALPHA, rel=1e-5) and left == pytest.approx(-CN_ALPHA, rel=1e-5)


def test_a_grid_without_a_node_at_zero_gets_the_slope_wrong():
    """The failing case: with an even number of points there is no node at 0, hence no split, and one spline
    smears the jump in CZ''; the slope check above would fail on it."""
    table = aero.analytic_table(CD0, CN_ALPHA, CDC, 0.0, points=362)
    spline = aero.spline_coefficients(table, points=362)
    assert abs(cz_slope_at_zero(spline) / -CN_ALPHA - 1) > 1e-3


def test_a_user_table_is_split_at_zero_too():
    alpha_deg = np.linspace(-90, 90, 37)            # 5 deg steps, a point at 0
    cx, cz = analytic(np.radians(alpha_deg))
    table = aero.CoefficientTable(tuple(alpha_deg), tuple(cx), tuple(cz), tuple(np.zeros(37)))
    spline = aero.spline_coefficients(table)
    assert cz_slope_at_zero(spline) == pytest.approx(-CN_ALPHA, rel=2e-3)
    got = aero.evaluate(spline, np.radians(alpha_deg))
    assert np.allclose(got[0], cx, atol=1e-12) and np.allclose(got[1], cz, atol=1e-12)   # through its points


def test_evaluate_clips_outside_the_range_and_keeps_shapes():
    spline = PARAMS.derived.spline
    ends = aero.evaluate(spline, np.array([-2.0, 2.0]))
    assert ends.shape == (3, 2)
    assert ends[1, 0] == pytest.approx(CDC, abs=1e-9) and ends[1, 1] == pytest.approx(-CDC, abs=1e-9)
    assert aero.evaluate(spline, 0.3).shape == (3,)


def test_munk_fold_adds_the_inviscid_moment():
    d = PARAMS.derived
    slope = d.lamb_k3 - d.lamb_k1
    folded = aero.add_munk_moment(aero.analytic_table(CD0, CN_ALPHA, CDC, 0.0), slope)
    a = math.radians(30.0)
    cm = aero.evaluate(aero.spline_coefficients(folded), a)[2]
    assert cm == pytest.approx(slope * math.sin(2 * a), rel=1e-8)
    assert cm == pytest.approx(1.012, abs=1e-3)             # the table in docs/model.md §6.3


@pytest.mark.parametrize("bad, match", [
    (dict(alpha_deg=[-90, 0, 0, 90]), "strictly increasing"),
    (dict(alpha_deg=[-80, 0, 10, 90]), "cover"),
    (dict(cz=[0.0, math.nan, 0.0, 0.0]), "non-finite"),
    (dict(cx=[0.0, 0.0, 0.0]), "has 3 values"),
])
def test_bad_tables_are_refused(bad, match):
    good = dict(alpha_deg=[-90.0, -10.0, 10.0, 90.0], cx=[0.0] * 4, cz=[0.0] * 4, cm=[0.0] * 4)
    with pytest.raises(ValueError, match=match):
        aero.CoefficientTable.from_mapping({**good, **bad})
