"""The geofence, without ROS or MAVLink: inclusion polygons and circles in (north, east) metres, and whether a
point breaches them."""

from __future__ import annotations

import math
from dataclasses import dataclass

from aerostat_ros.validation import MAX_POSITION_M

from .mission_items import MissionRejected

MIN_FENCE_SIZE_M = 1.0            # a circle's least radius, and a polygon's least area in m^2: smaller is no fence


def inside_polygon(point_ne, polygon_ne) -> bool:
    """Whether a point (north, east) is inside a polygon of (north, east) vertices (even-odd ray casting)."""
    n, e = point_ne
    inside = False
    for (n1, e1), (n2, e2) in zip(polygon_ne, polygon_ne[1:] + polygon_ne[:1]):
        if (e1 > e) != (e2 > e):
            n_cross = n1 + (e - e1) * (n2 - n1) / (e2 - e1)
            if n < n_cross:
                inside = not inside
    return inside


def polygon_area_m2(polygon_ne) -> float:
    """The area a polygon of (north, east) vertices encloses (the shoelace formula, |sum x_i y_i+1 - x_i+1 y_i| / 2);
    NaN for a non-finite vertex."""
    pts = list(polygon_ne)
    total = sum(n1 * e2 - n2 * e1 for (n1, e1), (n2, e2) in zip(pts, pts[1:] + pts[:1]))
    return abs(total) / 2.0


@dataclass(frozen=True)
class Fence:
    """Inclusion zones (the vehicle must stay inside every one): polygons of (north, east) vertices and circles
    ((north, east), radius); the maximum distance from home is the navigator's fence_radius_m."""
    polygons: tuple = ()
    circles: tuple = ()

    def __post_init__(self):
        for poly in self.polygons:
            if len(poly) < 3:
                raise MissionRejected(f"a fence polygon needs 3 vertices or more, got {len(poly)}", "param1")
            area = polygon_area_m2(poly)
            if not area >= MIN_FENCE_SIZE_M:
                raise MissionRejected(f"a fence polygon of {area:g} m^2 encloses nothing (at least "
                                      f"{MIN_FENCE_SIZE_M:g} m^2)", "param1")
        for centre, radius in self.circles:
            if not (math.isfinite(radius) and MIN_FENCE_SIZE_M <= radius <= MAX_POSITION_M):
                raise MissionRejected(f"fence circle radius {radius!r} m ({MIN_FENCE_SIZE_M:g}..{MAX_POSITION_M:g})",
                                      "param1")

    def breach(self, position_ne) -> str:
        """'' inside, else what is breached."""
        for i, poly in enumerate(self.polygons):
            if not inside_polygon(position_ne, list(poly)):
                return f"outside fence polygon {i + 1}"
        for i, ((n, e), radius) in enumerate(self.circles):
            if math.hypot(position_ne[0] - n, position_ne[1] - e) > radius:
                return f"outside fence circle {i + 1}"
        return ""
