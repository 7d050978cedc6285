"""Checks at the edges (no ROS): a value that comes from outside is a vector of the right size, finite and within
a bound, or it is refused with an exception that names it.  Each layer raises its own exception class."""

from __future__ import annotations

import numpy as np

MAX_POSITION_M = 1.0e6        # no position, waypoint or fence from outside lies farther from the origin (1000 km)


def checked_vector(name: str, values, size: int, bound: float, error=ValueError) -> np.ndarray:
    """``values`` as a float vector of ``size`` finite elements within +-bound, or ``error`` naming the fault."""
    v = np.asarray(values, dtype=float).reshape(-1)
    if v.shape != (size,):
        raise error(f"{name} has {v.size} values, expected {size}")
    if not np.all(np.isfinite(v)):
        raise error(f"{name} not finite: {v.tolist()}")
    if np.any(np.abs(v) > bound):
        raise error(f"{name} beyond +-{bound:g}: {v.tolist()}")
    return v
