"""Hull aerodynamic coefficient curves CX(alpha), CZ(alpha), CM(alpha) (docs/model.md §6.3).

The curves are data: the default is the calibrated analytic shapes sampled on a grid, and a user may replace
them by a table of their own (alpha in degrees, any spacing).  Either way the kernel sees one form: cubic
splines on a uniform grid over alpha in [-90, 90] deg, so that one evaluation costs an index computation and a
cubic.  The spline is split at alpha = 0 (two independent fits that meet there): CZ's cross-flow term
-CDc sin(a)|sin(a)| jumps in its second derivative at zero, which one spline through zero would smear, putting
the slope at zero (CN_alpha, which sets the stability) off by half a percent.
"""

import math
from dataclasses import dataclass

import numpy as np

ALPHA_MIN_RAD = -math.pi / 2
ALPHA_MAX_RAD = math.pi / 2
GRID_POINTS = 361  # 0.5 deg spacing, a node at alpha = 0; error on the analytic curves below 1e-6 (tested)
ALPHA_BREAK_RAD = 0.0

CURVES = ("cx", "cz", "cm")


@dataclass(frozen=True)
class CoefficientTable:
    """Steady coefficients on an alpha grid (deg).  CX, CZ refer to S_ref = Vol^(2/3), CM to Vol."""

    alpha_deg: tuple
    cx: tuple
    cz: tuple
    cm: tuple

    def __post_init__(self):
        n = len(self.alpha_deg)
        for name in CURVES:
            if len(getattr(self, name)) != n:
                raise ValueError(f"aero_table.{name} has {len(getattr(self, name))} values, alpha_deg has {n}")
        if n < 4:
            raise ValueError(f"aero_table needs at least 4 points, got {n}")
        alpha = np.asarray(self.alpha_deg, dtype=float)
        if not np.all(np.isfinite(alpha)) or np.any(np.diff(alpha) <= 0):
            raise ValueError("aero_table.alpha_deg must be finite and strictly increasing")
        if alpha[0] > -90.0 + 1e-9 or alpha[-1] < 90.0 - 1e-9:
            raise ValueError("aero_table.alpha_deg must cover [-90, 90] deg")
        for name in CURVES:
            if not np.all(np.isfinite(getattr(self, name))):
                raise ValueError(f"aero_table.{name} holds a non-finite value")

    @classmethod
    def from_mapping(cls, mapping):
        unknown = set(mapping) - {"alpha_deg", *CURVES}
        if unknown:
            raise ValueError(f"aero_table: unknown key(s) {sorted(unknown)}; expected alpha_deg, cx, cz, cm")
        missing = {"alpha_deg", *CURVES} - set(mapping)
        if missing:
            raise ValueError(f"aero_table: missing key(s) {sorted(missing)}")
        return cls(**{k: tuple(float(v) for v in mapping[k]) for k in ("alpha_deg", *CURVES)})


def analytic_table(cd0, cn_alpha, cdc, cm_alpha_viscous, points=GRID_POINTS):
    """The calibrated shapes (docs/model.md §6.3), sampled on a uniform grid."""
    alpha = np.linspace(ALPHA_MIN_RAD, ALPHA_MAX_RAD, points)
    s, c = np.sin(alpha), np.cos(alpha)
    cx = -cd0 * c * c                                   # CX = -CD0 cos^2 a
    cz = -cn_alpha * s * c - cdc * s * np.abs(s)        # CZ = -CNa sin a cos a - CDc sin a |sin a|
    cm = cm_alpha_viscous * s * c                       # CM = CMa,v sin a cos a (viscous part only)
    return CoefficientTable(tuple(np.degrees(alpha)), tuple(cx), tuple(cz), tuple(cm))


def add_munk_moment(table: CoefficientTable, munk_slope: float) -> CoefficientTable:
    """A copy of ``table`` with the Munk moment (k3 - k1) sin 2a folded into CM (Convention 2, §7.3)."""
    a = np.radians(np.asarray(table.alpha_deg))
    cm = np.asarray(table.cm) + munk_slope * np.sin(2.0 * a)
    return CoefficientTable(table.alpha_deg, table.cx, table.cz, tuple(cm))


def _split_spline(x, y, where):
    """Cubic spline through (x, y) evaluated at ``where``, fitted apart on each side of ALPHA_BREAK_RAD when the
    data have a point there and four on each side (else one spline)."""
    from scipy.interpolate import CubicSpline

    left, right = x <= ALPHA_BREAK_RAD + 1e-12, x >= ALPHA_BREAK_RAD - 1e-12
    if not np.any(left & right) or left.sum() < 4 or right.sum() < 4:
        return CubicSpline(x, y)(where)
    return np.where(where <= ALPHA_BREAK_RAD, CubicSpline(x[left], y[left])(where),
                    CubicSpline(x[right], y[right])(where))


def spline_coefficients(table: CoefficientTable, points=GRID_POINTS):
    """Uniform-grid cubic-spline coefficients for the kernel: array (3, points-1, 4).

    Row [k, i] holds (c0, c1, c2, c3) of curve k on interval i, in powers of (alpha - alpha_i) in rad.  With
    an odd ``points`` the grid has a node at alpha = 0 and the two halves are fitted apart.
    """
    from scipy.interpolate import CubicSpline

    src_alpha = np.radians(np.asarray(table.alpha_deg))
    grid = np.linspace(ALPHA_MIN_RAD, ALPHA_MAX_RAD, points)
    grid[np.abs(grid - ALPHA_BREAK_RAD) < 1e-12] = ALPHA_BREAK_RAD
    halves = [slice(None)]
    if points % 2 == 1:
        mid = points // 2
        halves = [slice(0, mid + 1), slice(mid, points)]
    out = np.empty((len(CURVES), points - 1, 4))
    for k, name in enumerate(CURVES):
        values = np.asarray(getattr(table, name))
        if len(src_alpha) == points and np.allclose(src_alpha, grid, atol=1e-12, rtol=0.0):
            resampled = values
        else:
            resampled = _split_spline(src_alpha, values, grid)
        for half in halves:
            spline = CubicSpline(grid[half], resampled[half])
            rows = slice(half.start or 0, (half.start or 0) + len(spline.x) - 1)
            # scipy stores c[m, i] for (x - x_i)^(3 - m)
            out[k, rows, 0] = spline.c[3]
            out[k, rows, 1] = spline.c[2]
            out[k, rows, 2] = spline.c[1]
            out[k, rows, 3] = spline.c[0]
    return out


def evaluate(coefficients, alpha_rad):
    """CX, CZ, CM at alpha (rad), from the kernel's spline coefficients (for plots and tests; numpy)."""
    alpha = np.clip(np.asarray(alpha_rad, dtype=float), ALPHA_MIN_RAD, ALPHA_MAX_RAD)
    n = coefficients.shape[1]
    h = (ALPHA_MAX_RAD - ALPHA_MIN_RAD) / n
    i = np.clip(((alpha - ALPHA_MIN_RAD) / h).astype(int), 0, n - 1)
    d = alpha - (ALPHA_MIN_RAD + i * h)
    c = coefficients[:, i, :]
    return c[..., 0] + d * (c[..., 1] + d * (c[..., 2] + d * c[..., 3]))
