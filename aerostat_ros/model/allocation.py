"""Thrust allocation: a wrench request tau (FRD, N and N m about the hull centre) to thrusts f_i and tilts delta_i.

Geometry and limits come from the model parameters the simulator uses (thruster_arm_m, thrust_max_n,
tilt_rate_limit_radps); nothing is copied.

* ``PseudoInverseAllocator``: the extended-thrust weighted least-norm solution of docs/model.md §9.2, with no
  limits: u_e = W^-1 B^T (B W^-1 B^T)^-1 tau, then f_i = |(f_iz, f_it)|, delta_i = atan2(f_it, f_iz), keeping the
  previous delta_i where f_i is near zero.

* ``ConstrainedAllocator``: the allocator for real use.  In the extended formulation thruster i is a point
  u_i = (f_iz, f_it) = f_i (cos delta_i, sin delta_i) of a plane, and each limit is a convex set of that plane:
  |u_i| <= f_max (so 0 <= f_i <= f_max by construction); a tilt-rate limit is the sector of half-angle
  rate * dt about the previous tilt; a failed thruster is the point 0.

  B has rank 6 and a 2-D null space (§9.2), so every exact solution of B u = tau is u = u_p + N z with
  u_p = B^+ tau and z in R^2, and thruster i sits at u_i = u_p,i + s_i z (s = +1, -1, +1, -1).  The total
  weighted thrust sum_i w_i f_i^2 is, up to a constant, sum_i w_i |z - z0|^2: so the exact allocation of least
  thrust within the limits is the Euclidean projection of one point z0 onto the intersection of four convex
  plane sets.  That projection is one of a finite list of points (z0 itself, its projection onto each set, the
  crossings of the sets' boundary circles and rays), which the solver checks one by one: exact, no iterations.

  When the intersection is empty the request cannot be met.  The allocator then returns the closest achievable
  wrench in the weighted norm |diag(w_F, w_F, w_F, w_M, w_M, w_M)^1/2 (tau - B u)| over the limits, found by an
  accelerated projected gradient (FISTA with adaptive restart), and produces that wrench with the least thrust
  by the exact step above.  The residual tau - achieved is reported.  This is not direction-preserving
  scaling: an axis that cannot be met does not shrink the others (a 300 N surge request with f_max = 100 N gives
  200 N of surge and nothing elsewhere).  The default moment weight is 1/arm^2, so a moment counts like the force
  that makes it at the thruster arm.

  Why this method (measured by benchmarks/bench_allocation.py): scipy's bounded least squares handles only
  boxes, and the thrust limit on (f_iz, f_it) is a disk; SLSQP on the true constraints is about a hundred times
  slower.  The plane-geometry solver is exact for every feasible request and runs at the physics rate.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import numpy as np
from numba import njit

from .params import AerostatParams
from .state import WRENCH_SIZE
from .geometry import wrap_pi_compiled
from .thrusters import (THRUSTER_COUNT, commands_from_components, extended_thrust_matrix, join_components,
                        thruster_wrench, wrench_from_thrusters)

NULL_SIGN = np.array([1.0, -1.0, 1.0, -1.0])     # u_i = u_p,i + s_i z  (null space of B, §9.2)
ZERO_THRUST_N = 1e-10                              # below this f_i, delta_i keeps its previous value
# A request larger (in the weighted norm) than this many times the thrusters' reach is scaled down to it along its
# own direction before solving: the closest achievable wrench to a point that far out no longer depends on how far
# (it changes by less than 1e-6 of the reach, tested), and the plane geometry stays far from overflow.
REQUEST_SCALE_LIMIT = 1e4
# The exact solver's candidate points in the null-space plane: the unconstrained optimum, its projection onto
# each thruster's set, and every crossing of two boundary curves (per thruster a circle and, with a tilt-rate
# sector, its two edge lines; two curves cross in at most 2 points).
BOUNDARY_CURVES = 3 * THRUSTER_COUNT
MAX_CANDIDATES = 1 + THRUSTER_COUNT + 2 * (BOUNDARY_CURVES * (BOUNDARY_CURVES - 1) // 2)


class AllocationError(ValueError):
    """An allocation that could not be made (the allocator's state is as before the call)."""


@dataclass(frozen=True)
class Allocation:
    """One allocation.  Wrenches are FRD [X, Y, Z, L, M, N] in N and N m."""
    thrust_n: np.ndarray          # f_i, thruster order T1..T4
    tilt_rad: np.ndarray          # delta_i
    achieved: np.ndarray          # h(delta) f
    residual: np.ndarray          # request - achieved
    feasible: bool                # the request was met exactly within the limits
    thrust_saturated: np.ndarray  # f_i at f_max
    tilt_rate_limited: np.ndarray  # delta_i at the edge of its rate-limit sector
    iterations: int = 0           # projected-gradient iterations (0 when feasible)
    power_limited: bool = False   # a thrust at the power cap (set_thrust_cap), below f_max


def checked_thruster_weights(thruster_weights) -> np.ndarray:
    """w_i of the thrust to minimise (larger = used less): THRUSTER_COUNT positive numbers, ones when None."""
    w = np.ones(THRUSTER_COUNT) if thruster_weights is None else np.asarray(thruster_weights, float)
    if w.shape != (THRUSTER_COUNT,) or not np.all(w > 0):
        raise ValueError(f"thruster_weights must be {THRUSTER_COUNT} positive numbers, got {w}")
    return w


class PseudoInverseAllocator:
    """§9.2 weighted least-norm allocation, no limits (thruster_weights w_i: larger = used less)."""

    def __init__(self, params: AerostatParams, thruster_weights=None, zero_thrust_n: float = ZERO_THRUST_N):
        self.arm_m = params.derived.thruster_arm_m
        w = checked_thruster_weights(thruster_weights)
        self.B = extended_thrust_matrix(self.arm_m)
        w_inv = 1.0 / np.repeat(w, 2)
        self.matrix = (w_inv[:, None] * self.B.T) @ np.linalg.inv((self.B * w_inv) @ self.B.T)   # 8x6
        self.zero_thrust_n = zero_thrust_n
        self.tilt_rad = np.zeros(THRUSTER_COUNT)

    def components(self, tau) -> np.ndarray:
        """u_e = [f1z, f1t, ..., f4z, f4t]."""
        return self.matrix @ np.asarray(tau, dtype=float)

    def allocate(self, tau) -> Allocation:
        tau = _checked_wrench(tau)
        thrust, tilt = join_components(self.components(tau), self.tilt_rad, self.zero_thrust_n)
        self.tilt_rad = tilt
        achieved = wrench_from_thrusters(thrust, tilt, self.arm_m)
        none = np.zeros(THRUSTER_COUNT, dtype=bool)
        return Allocation(thrust, tilt, achieved, tau - achieved, True, none, none)


def _checked_wrench(tau) -> np.ndarray:
    t = np.asarray(tau, dtype=float)
    if t.shape != (6,):
        raise ValueError(f"a wrench has 6 components [X, Y, Z, L, M, N], got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError(f"non-finite wrench request {t.tolist()}")
    return t


class ConstrainedAllocator:
    """Allocation within thrust limits, tilt-rate limits and thruster failures; see the module docstring.

    force_weight, moment_weight: the weights of the residual's force and moment parts (moment_weight None =
    1/arm^2).  thruster_weights: w_i of the thrust to minimise (larger = used less).  The allocator remembers the
    tilts it commanded last; ``allocate(tau, dt_s)`` limits each tilt's change to tilt_rate_limit_radps * dt_s
    (dt_s None: no rate limit for this call)."""

    def __init__(self, params: AerostatParams, force_weight: float = 1.0, moment_weight: float | None = None,
                 thruster_weights=None, thrust_max_n: float | None = None,
                 tilt_rate_limit_radps: float | None = None, zero_thrust_n: float = ZERO_THRUST_N,
                 max_iterations: int = 2000):
        self.arm_m = params.derived.thruster_arm_m
        self.thrust_max_n = float(params.thrust_max_n if thrust_max_n is None else thrust_max_n)
        self.tilt_rate_limit_radps = float(params.tilt_rate_limit_radps if tilt_rate_limit_radps is None
                                           else tilt_rate_limit_radps)
        if moment_weight is None:
            moment_weight = 1.0 / self.arm_m ** 2
        for name, v in (("force_weight", force_weight), ("moment_weight", moment_weight),
                        ("thrust_max_n", self.thrust_max_n), ("tilt_rate_limit_radps", self.tilt_rate_limit_radps)):
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive number, got {v}")
        self.force_weight, self.moment_weight = float(force_weight), float(moment_weight)
        self.thruster_weights = checked_thruster_weights(thruster_weights)
        self.zero_thrust_n = zero_thrust_n
        self.max_iterations = int(max_iterations)
        self.B = extended_thrust_matrix(self.arm_m)
        self.B_pinv = np.linalg.pinv(self.B)
        self.Q = np.array([force_weight] * 3 + [moment_weight] * 3, dtype=float)
        self.lipschitz = float(np.linalg.eigvalsh(self.B.T @ (self.Q[:, None] * self.B)).max())
        self.failed = np.zeros(THRUSTER_COUNT, dtype=bool)
        self.tilt_rad = np.zeros(THRUSTER_COUNT)
        self.thrust_cap_n = math.inf          # the power budget's cap on every thrust (set_thrust_cap)
        # the weighted norm of the largest force the thrusters can make together
        self.reach = math.sqrt(self.force_weight) * THRUSTER_COUNT * self.thrust_max_n

    # --- configuration ----------------------------------------------------------------------------------
    def set_failed(self, thruster_index: int, failed: bool = True):
        """Mark thruster 0..3 (T1..T4) out (thrust held at zero) or back in."""
        if not 0 <= thruster_index < THRUSTER_COUNT:
            raise ValueError(f"thruster index must be 0..{THRUSTER_COUNT - 1}, got {thruster_index}")
        self.failed[thruster_index] = bool(failed)

    def set_thrust_cap(self, cap_n: float):
        """A cap on every thrust below f_max, from the power the thrusters may draw (the sim's power/flow
        thrust_cap_n, docs/energy.md §6); inf: none.  ValueError for a cap that is not a number >= 0."""
        cap = float(cap_n)
        if not (cap >= 0.0):
            raise ValueError(f"a thrust cap is a number >= 0 N, got {cap_n!r}")
        self.thrust_cap_n = cap

    def reset(self, tilt_rad=None):
        self.tilt_rad = np.zeros(THRUSTER_COUNT) if tilt_rad is None else np.asarray(tilt_rad, float).copy()

    # --- allocation -------------------------------------------------------------------------------------
    def allocate(self, tau, dt_s: float | None = None) -> Allocation:
        """The allocation for ``tau``; ValueError (the state untouched) for a request that is not a finite
        6-vector or a dt_s that is not a non-negative number."""
        requested = _checked_wrench(tau)
        if dt_s is not None and not (math.isfinite(dt_s) and dt_s >= 0):
            raise ValueError(f"dt_s must be a non-negative number, got {dt_s}")
        half = math.inf if dt_s is None else self.tilt_rate_limit_radps * dt_s
        limit = min(self.thrust_max_n, self.thrust_cap_n)
        radius = np.where(self.failed, 0.0, limit)
        thrust, tilt, achieved = np.empty(THRUSTER_COUNT), np.empty(THRUSTER_COUNT), np.empty(WRENCH_SIZE)
        rate_limited = np.zeros(THRUSTER_COUNT, dtype=np.bool_)
        feasible, iterations = allocate_into(
            requested, self.tilt_rad, radius, self.thruster_weights, self.B, self.B_pinv, self.Q, self.lipschitz,
            self.thrust_max_n, self.zero_thrust_n, REQUEST_SCALE_LIMIT * self.reach, half, self.max_iterations,
            self.arm_m, thrust, tilt, achieved, rate_limited)
        residual = requested - achieved
        if not (np.all(np.isfinite(thrust)) and np.all(np.isfinite(tilt)) and np.all(np.isfinite(achieved))):
            raise AllocationError(f"allocation of {requested.tolist()} came out non-finite; state kept")
        self.tilt_rad = tilt
        return Allocation(thrust, tilt, achieved, residual, bool(feasible), thrust >= self.thrust_max_n * (1 - 1e-9),
                          rate_limited, int(iterations),
                          bool(limit < self.thrust_max_n and np.any(thrust >= limit * (1 - 1e-9))))

    def weighted_residual(self, residual) -> float:
        """|Q^1/2 r|: the norm the allocator minimises when a request cannot be met (scaled, so that it does
        not overflow for any finite r)."""
        big, rel = self._norm_parts(residual)
        return min(big * rel, sys.float_info.max)

    def _norm_parts(self, r):
        """(m, n) with |Q^1/2 r| = m n, m = max |r_i|: the norm without overflow."""
        r = np.asarray(r, float)
        big = float(np.max(np.abs(r))) if r.size else 0.0
        if big == 0.0:
            return 0.0, 0.0
        r = r / big
        return big, float(np.sqrt(np.sum(self.Q * r * r)))


# --- plane geometry (numba) ---------------------------------------------------------------------------------
# Set i in the z plane: {z : u_p,i + s_i z in D_i}, D_i = disk(0, R_i) (∩ sector about axis a_i of half-angle h).
# With s_i = +-1 this is the disk of centre c_i = -s_i u_p,i and radius R_i, sector axis s_i a_i.

@njit(cache=True)
def _member(zx, zy, cx, cy, r, has_sector, ex, ey, cos_h, sin_h, tol):
    """z lies within distance tol of disk(c, r) ∩ sector(c, e, h)."""
    px, py = _project(zx, zy, cx, cy, r, has_sector, ex, ey, cos_h, sin_h)
    return (px - zx) ** 2 + (py - zy) ** 2 <= tol * tol


@njit(cache=True)
def _project(px, py, cx, cy, r, has_sector, ex, ey, cos_h, sin_h):
    """Projection of p onto disk(c, r) ∩ sector(c, e, h) (h <= pi/2): convex, so one closest point."""
    qx, qy = px - cx, py - cy
    d = math.sqrt(qx * qx + qy * qy)
    if has_sector and qx * ex + qy * ey < d * cos_h:
        best, bx, by = math.inf, cx, cy
        for sgn in (1.0, -1.0):                 # nearest point of the two boundary segments
            rx = ex * cos_h - sgn * ey * sin_h
            ry = sgn * ex * sin_h + ey * cos_h
            t = min(max(qx * rx + qy * ry, 0.0), r)
            dist = (qx - t * rx) ** 2 + (qy - t * ry) ** 2
            if dist < best:
                best, bx, by = dist, cx + t * rx, cy + t * ry
        return bx, by
    if d > r:
        return cx + qx * r / d, cy + qy * r / d
    return px, py


@njit(cache=True)
def _exact(u_p, weights, radius, has_sector, axes, cos_h, sin_h, tol, u_out):
    """Least-weighted-thrust exact solution u = u_p + N z within the limits; False when there is none."""
    n = THRUSTER_COUNT
    cx = np.empty(n)
    cy = np.empty(n)
    ex = np.empty(n)
    ey = np.empty(n)
    wsum, z0x, z0y = 0.0, 0.0, 0.0
    for i in range(n):
        s = NULL_SIGN[i]
        cx[i], cy[i] = -s * u_p[2 * i], -s * u_p[2 * i + 1]
        ex[i], ey[i] = s * axes[i, 0], s * axes[i, 1]
        wsum += weights[i]
        z0x += weights[i] * cx[i]
        z0y += weights[i] * cy[i]
    z0x /= wsum
    z0y /= wsum

    # candidate points: z0, its projection onto each set, the crossings of the boundary curves
    cand = np.empty((MAX_CANDIDATES, 2))
    m = 0
    failed = -1
    for i in range(n):
        if radius[i] <= 0.0:
            failed = i
    if failed >= 0:                              # a failed thruster pins z
        cand[0, 0], cand[0, 1] = cx[failed], cy[failed]
        m = 1
    else:
        cand[m, 0], cand[m, 1] = z0x, z0y
        m += 1
        for i in range(n):
            cand[m, 0], cand[m, 1] = _project(z0x, z0y, cx[i], cy[i], radius[i], has_sector, ex[i], ey[i],
                                              cos_h, sin_h)
            m += 1
        # curves: 4 circles, and with sectors 8 lines (apex c_i, direction a_i rotated by +-h)
        nc = n + (2 * n if has_sector else 0)
        kind = np.zeros(nc, np.int64)     # 0 circle, 1 line
        ax = np.empty(nc)
        ay = np.empty(nc)
        bx = np.empty(nc)
        by = np.empty(nc)
        for i in range(n):
            ax[i], ay[i], bx[i] = cx[i], cy[i], radius[i]
        if has_sector:
            for i in range(n):
                for k, sgn in enumerate((1.0, -1.0)):
                    j = n + 2 * i + k
                    kind[j] = 1
                    ax[j], ay[j] = cx[i], cy[i]
                    bx[j] = ex[i] * cos_h - sgn * ey[i] * sin_h
                    by[j] = sgn * ex[i] * sin_h + ey[i] * cos_h
        for a in range(nc):
            for b in range(a + 1, nc):
                if kind[a] == 1 and kind[b] == 0:
                    a_, b_ = b, a
                else:
                    a_, b_ = a, b
                if kind[a_] == 0 and kind[b_] == 0:          # circle-circle
                    dx, dy = ax[b_] - ax[a_], ay[b_] - ay[a_]
                    d = math.sqrt(dx * dx + dy * dy)
                    r1, r2 = bx[a_], bx[b_]
                    if d == 0.0 or d > r1 + r2 + tol or d < abs(r1 - r2) - tol:
                        continue
                    aa = (r1 * r1 - r2 * r2 + d * d) / (2 * d)
                    h = math.sqrt(max(r1 * r1 - aa * aa, 0.0))
                    mx, my = ax[a_] + aa * dx / d, ay[a_] + aa * dy / d
                    cand[m, 0], cand[m, 1] = mx - h * dy / d, my + h * dx / d
                    cand[m + 1, 0], cand[m + 1, 1] = mx + h * dy / d, my - h * dx / d
                    m += 2
                elif kind[a_] == 0:                            # circle-line
                    px, py = ax[b_] - ax[a_], ay[b_] - ay[a_]
                    half_b = px * bx[b_] + py * by[b_]
                    disc = half_b * half_b - (px * px + py * py - bx[a_] * bx[a_])
                    if disc < -2.0 * tol * bx[a_]:
                        continue
                    sq = math.sqrt(max(disc, 0.0))
                    for t in (-half_b - sq, -half_b + sq):
                        cand[m, 0], cand[m, 1] = ax[b_] + t * bx[b_], ay[b_] + t * by[b_]
                        m += 1
                else:                                          # line-line
                    cross = bx[a_] * by[b_] - by[a_] * bx[b_]
                    if abs(cross) < 1e-14:
                        continue
                    t = ((ax[b_] - ax[a_]) * by[b_] - (ay[b_] - ay[a_]) * bx[b_]) / cross
                    cand[m, 0], cand[m, 1] = ax[a_] + t * bx[a_], ay[a_] + t * by[a_]
                    m += 1

    best, zx, zy = math.inf, 0.0, 0.0
    for k in range(m):
        px, py = cand[k, 0], cand[k, 1]
        dist = (px - z0x) ** 2 + (py - z0y) ** 2
        if dist >= best:
            continue
        ok = True
        for i in range(n):
            if not _member(px, py, cx[i], cy[i], radius[i], has_sector, ex[i], ey[i], cos_h, sin_h, tol):
                ok = False
                break
        if ok:
            best, zx, zy = dist, px, py
    if best == math.inf:
        return False
    for i in range(n):       # back to thruster components, projected onto the true limits (a move <= tol)
        s = NULL_SIGN[i]
        u_out[2 * i], u_out[2 * i + 1] = _project(u_p[2 * i] + s * zx, u_p[2 * i + 1] + s * zy, 0.0, 0.0,
                                                  radius[i], has_sector, axes[i, 0], axes[i, 1], cos_h, sin_h)
    return True


@njit(cache=True)
def _closest(tau, B, Q, lipschitz, radius, has_sector, axes, cos_h, sin_h, u, max_iter, tol):
    """FISTA with adaptive restart on 1/2 |Q^1/2 (B u - tau)|^2 over the limit sets; u in/out; returns the
    iterations used."""
    n = THRUSTER_COUNT
    m = 2 * n
    x = u.copy()
    y = u.copy()
    xn = np.empty(m)
    r = np.empty(WRENCH_SIZE)
    g = np.empty(m)
    t = 1.0
    it = 0
    for it in range(1, max_iter + 1):        # written out over the small arrays: no temporaries per iteration
        for a in range(6):
            acc = -tau[a]
            for b in range(m):
                acc += B[a, b] * y[b]
            r[a] = Q[a] * acc
        for b in range(m):
            acc = 0.0
            for a in range(6):
                acc += B[a, b] * r[a]
            g[b] = acc
        for i in range(n):
            px, py = _project(y[2 * i] - g[2 * i] / lipschitz, y[2 * i + 1] - g[2 * i + 1] / lipschitz,
                              0.0, 0.0, radius[i], has_sector, axes[i, 0], axes[i, 1], cos_h, sin_h)
            xn[2 * i], xn[2 * i + 1] = px, py
        uphill = 0.0
        moved = 0.0
        for b in range(m):
            step = xn[b] - x[b]
            uphill += (y[b] - xn[b]) * step
            moved += step * step
        if uphill > 0.0:                       # restart: momentum points uphill
            t = 1.0
        tn = 0.5 * (1.0 + math.sqrt(1.0 + 4.0 * t * t))
        f = (t - 1.0) / tn
        for b in range(m):
            y[b] = xn[b] + f * (xn[b] - x[b])
            x[b] = xn[b]
        t = tn
        if math.sqrt(moved) < tol:
            break
    u[:] = x
    return it


# --- one allocation, compiled (ConstrainedAllocator.allocate and the Gymnasium batch call it) ------------------

@njit(cache=True)
def _solve(tau, B, B_pinv, Q, lipschitz, weights, radius, has_sector, axes, cos_h, sin_h, thrust_max_n, max_iter):
    """(u, feasible, iterations): the exact least-thrust solution, else the closest achievable wrench made with the
    least thrust (the gradient method leaves the null space where it began: polished by the exact step)."""
    u = np.empty(2 * THRUSTER_COUNT)
    u_p = B_pinv @ tau
    tol = 1e-12 * max(1.0, thrust_max_n, np.abs(u_p).max())       # rounding of the plane geometry
    if _exact(u_p, weights, radius, has_sector, axes, cos_h, sin_h, tol, u):
        return u, True, 0
    u[:] = 0.0
    iterations = _closest(tau, B, Q, lipschitz, radius, has_sector, axes, cos_h, sin_h, u, max_iter,
                          1e-12 * max(1.0, thrust_max_n))
    polished = np.empty_like(u)
    if _exact(B_pinv @ (B @ u), weights, radius, has_sector, axes, cos_h, sin_h, tol, polished):
        u = polished
    return u, False, iterations


@njit(cache=True)
def allocate_into(requested, previous_tilt, radius, weights, B, B_pinv, Q, lipschitz, thrust_max_n, zero_thrust_n,
                  request_limit, half_rad, max_iter, arm_m, thrust_out, tilt_out, achieved_out, rate_limited_out):
    """ConstrainedAllocator's allocation of a finite request: thrusts, tilts, achieved wrench and the rate-limited
    thrusters into the outputs; returns (feasible, iterations).  ``half_rad``: the tilt-rate sector's half-angle
    (inf: none); ``request_limit``: beyond this weighted norm a request is scaled down along itself."""
    n = THRUSTER_COUNT
    big = np.abs(requested).max()
    rel = 0.0
    if big > 0.0:
        for k in range(6):
            rel += Q[k] * (requested[k] / big) ** 2
        rel = math.sqrt(rel)
    tau = requested.copy()
    if big * rel > request_limit:
        tau = requested * ((request_limit / big) / rel)
    # a sector wider than a half plane is not convex: use the half plane (conservative); none past pi
    has_sector = half_rad < math.pi
    half = min(half_rad, 0.5 * math.pi)
    axes = np.empty((n, 2))
    for i in range(n):
        axes[i, 0], axes[i, 1] = math.cos(previous_tilt[i]), math.sin(previous_tilt[i])
    cos_h, sin_h = (math.cos(half), math.sin(half)) if has_sector else (-1.0, 0.0)
    u, feasible, iterations = _solve(tau, B, B_pinv, Q, lipschitz, weights, radius, has_sector, axes, cos_h, sin_h,
                                     thrust_max_n, max_iter)
    commands_from_components(u, previous_tilt, thrust_max_n, zero_thrust_n, thrust_out, tilt_out)
    for i in range(n):
        rate_limited_out[i] = False
    if has_sector:
        idle = False
        for i in range(n):
            idle = idle or thrust_out[i] <= zero_thrust_n
        if not feasible and idle:
            # an idle thruster adds nothing now, and a greedy step would never turn it: steer it towards the tilt
            # it has in the rate-free allocation, so the request becomes reachable
            u_free, _, more = _solve(tau, B, B_pinv, Q, lipschitz, weights, radius, False, axes, -1.0, 0.0,
                                     thrust_max_n, max_iter)
            iterations += more
            f_free, tilt_free = np.empty(n), np.empty(n)
            commands_from_components(u_free, previous_tilt, thrust_max_n, zero_thrust_n, f_free, tilt_free)
            for i in range(n):
                if thrust_out[i] <= zero_thrust_n and f_free[i] > zero_thrust_n:
                    tilt_out[i] = tilt_free[i]
        for i in range(n):    # clip to the sector (the steering above, and rounding, may leave a tilt outside it)
            step = wrap_pi_compiled(tilt_out[i] - previous_tilt[i])
            if abs(step) > half:
                tilt_out[i] = wrap_pi_compiled(previous_tilt[i] + min(max(step, -half), half))
            rate_limited_out[i] = abs(step) >= half * (1 - 1e-9) and thrust_out[i] > zero_thrust_n
    thruster_wrench(thrust_out, tilt_out, arm_m, achieved_out)
    for i in range(n):
        thrust_out[i] = min(max(thrust_out[i], 0.0), thrust_max_n)
    return feasible, iterations
