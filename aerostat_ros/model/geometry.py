"""Small pure helpers of plane geometry, each with its formula, used across the package (as Fossen keeps ``ssa``
and ``Rzyx`` in one ``gnc.py``): the angle wrap and the rotation about the vertical by a heading."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


def wrap_pi(angle_rad: float) -> float:
    """The smallest signed angle: ``angle_rad`` into [-pi, pi), one float (Fossen's ssa).

    wrap(a) = ((a + pi) mod 2 pi) - pi
    """
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


wrap_pi_compiled = njit(cache=True, inline="always")(wrap_pi)   # the same, callable from compiled code


def wrap_pi_array(angle_rad) -> np.ndarray:
    """``wrap_pi`` element by element, bit for bit the same as the float version."""
    return np.remainder(np.asarray(angle_rad, dtype=float) + np.pi, 2 * np.pi) - np.pi


def rz(x: float, y: float, angle_rad: float) -> tuple:
    """A horizontal vector given in a frame turned by ``angle_rad`` about z, in the parent frame's components:

    [x', y'] = Rz(psi) [x, y],   Rz(psi) = [[cos psi, -sin psi], [sin psi, cos psi]]

    With psi the heading: (forward, right) along the heading -> (north, east)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return c * x - s * y, s * x + c * y


def rz_transpose(x: float, y: float, angle_rad: float) -> tuple:
    """The inverse of ``rz``: a vector of the parent frame in the components of the frame turned by ``angle_rad``,
    [x', y'] = Rz(psi)^T [x, y].  With psi the heading: (north, east) -> (forward, right)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return c * x + s * y, -s * x + c * y
