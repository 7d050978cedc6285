"""Scores of a flight (no ROS): how well a track kept to a path."""

from __future__ import annotations

import numpy as np


def cross_track_m(points_ne, corners_ne) -> np.ndarray:
    """Each point's distance (m) to the nearest leg of the polyline through ``corners_ne``: for a leg a -> b,
    |p - (a + u (b - a))| with u = clip((p - a)·(b - a) / |b - a|², 0, 1)."""
    pts = np.asarray(points_ne, dtype=float).reshape(-1, 2)
    corners = np.asarray(corners_ne, dtype=float).reshape(-1, 2)
    best = np.full(len(pts), np.inf)
    for a, b in zip(corners[:-1], corners[1:]):
        ab = b - a
        u = np.clip((pts - a) @ ab / max(float(ab @ ab), 1e-12), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(pts - (a + u[:, None] * ab), axis=1))
    return best
