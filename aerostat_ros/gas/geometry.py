"""The saucer hull's envelope as an oblate spheroid of semi-axes a (equatorial) and c (polar), c <= a: its
surface, its volume, the area it shows toward a direction, and the share of its surface that sees the Earth.  One
function per formula; docs/gas.md §1 gives each with its source."""

from __future__ import annotations

import math


def spheroid_volume_m3(a_m: float, c_m: float) -> float:
    """V = 4/3 pi a^2 c."""
    return 4.0 / 3.0 * math.pi * a_m * a_m * c_m


def spheroid_area_m2(a_m: float, c_m: float) -> float:
    """The oblate spheroid's surface: S = 2 pi a^2 [1 + (1 - e^2)/e atanh(e)], e = sqrt(1 - c^2/a^2) its
    eccentricity; a sphere's 4 pi a^2 when c = a (e -> 0)."""
    e = math.sqrt(max(0.0, 1.0 - (c_m / a_m) ** 2))
    if e < 1e-6:
        return 4.0 * math.pi * a_m * a_m
    return 2.0 * math.pi * a_m * a_m * (1.0 + (1.0 - e * e) / e * math.atanh(e))


def projected_area_m2(a_m: float, c_m: float, cos_axis: float) -> float:
    """The area the spheroid shows toward a direction at an angle theta from its polar axis (cos_axis = cos
    theta): an ellipsoid's shadow, pi a b c |A^-1/2 u| for semi-axes (a, a, c), which is
    pi a sqrt(a^2 cos^2 theta + c^2 sin^2 theta): pi a^2 from above, pi a c edge on."""
    cos2 = min(1.0, cos_axis * cos_axis)
    return math.pi * a_m * math.sqrt(a_m * a_m * cos2 + c_m * c_m * (1.0 - cos2))


def earth_view_factor(dip_rad: float) -> float:
    """The share of a body's surface that sees the Earth (Farley's F): the Earth fills a cone of half-angle
    90 deg - dip, so F = (1 - sin dip) / 2 (0.5 on the ground, 0.4605 at 20 km)."""
    return 0.5 * (1.0 - math.sin(dip_rad))
