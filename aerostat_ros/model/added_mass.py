"""Lamb's inertia factors of an oblate spheroid and the hull's added masses (docs/model.md §7.1)."""

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class LambFactors:
    """Lamb's inertia coefficients of an oblate spheroid (docs/model.md §7)."""
    k1: float       # translation in the equatorial plane (x or y)
    k3: float       # translation along the symmetry axis (z)
    k_rot: float    # k', rotation about an equatorial axis (x or y)


def lamb_factors_oblate(a_m: float, c_m: float) -> LambFactors:
    """Lamb k-factors for an oblate spheroid with equatorial semi-axis a >= polar semi-axis c > 0.

    The sphere (c = a) is the limit k1 = k3 = 1/2, k' = 0.
    """
    if not (0.0 < c_m <= a_m):
        raise ValueError(f"oblate spheroid needs 0 < c <= a, got a = {a_m}, c = {c_m}")
    e2 = 1.0 - (c_m / a_m) ** 2
    if e2 < 1e-8:  # sphere limit; the closed forms below lose precision as e -> 0
        return LambFactors(k1=0.5, k3=0.5, k_rot=0.0)
    e = math.sqrt(e2)
    s = math.sqrt(1.0 - e2)
    gamma0 = (2.0 / e2) * (1.0 - s * math.asin(e) / e)          # polar-axis integral
    alpha0 = (2.0 - gamma0) / 2.0                                 # equatorial-axis integral
    k1 = alpha0 / (2.0 - alpha0)
    k3 = gamma0 / (2.0 - gamma0)
    a2, c2 = a_m * a_m, c_m * c_m
    k_rot = (a2 - c2) ** 2 * (gamma0 - alpha0) / (
        (a2 + c2) * (2.0 * (a2 - c2) + (a2 + c2) * (alpha0 - gamma0))
    )
    return LambFactors(k1=k1, k3=k3, k_rot=k_rot)


@dataclass(frozen=True)
class AddedMasses:
    """The hull's added masses and inertia, from Lamb's factors and the air's density."""
    m11_kg: float     # = m22
    m33_kg: float
    m44_kgm2: float   # = m55; m66 = 0 (rotation about the symmetry axis moves no fluid)


def oblate_added_masses(a_m: float, c_m: float, density_kgpm3: float) -> AddedMasses:
    """Added masses of the oblate hull: m11 = k1 m_f, m33 = k3 m_f, m44 = k' I_f (docs/model.md §7.1)."""
    k = lamb_factors_oblate(a_m, c_m)
    volume = 4.0 / 3.0 * math.pi * a_m * a_m * c_m
    m_f = density_kgpm3 * volume                     # displaced air mass
    i_f = m_f * (a_m * a_m + c_m * c_m) / 5.0        # its inertia about an equatorial axis
    return AddedMasses(m11_kg=k.k1 * m_f, m33_kg=k.k3 * m_f, m44_kgm2=k.k_rot * i_f)
