"""Thrust allocation library (aerostat_ros.model.allocation): docs/model.md §9.2 pseudo-inverse and the constrained
allocator."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize

from aerostat_ros.model.allocation import ConstrainedAllocator, PseudoInverseAllocator
from aerostat_ros.model.params import preset
from aerostat_ros.model.state import WRENCH_SIZE
from aerostat_ros.model.thrusters import THRUSTER_COUNT, extended_thrust_matrix, thrust_matrix

PARAMS = preset("demo_15m")
ARM = PARAMS.derived.thruster_arm_m
F_MAX = PARAMS.thrust_max_n

wrenches = st.lists(st.floats(-300.0, 300.0), min_size=6, max_size=6).map(np.array)
thrusts = st.lists(st.floats(0.0, F_MAX), min_size=4, max_size=4).map(np.array)
tilts = st.lists(st.floats(-math.pi, math.pi), min_size=4, max_size=4).map(np.array)


def reproduces(alloc, tau, tol=1e-9):
    """h(delta) f computed independently of the allocator equals tau."""
    produced = thrust_matrix(alloc.tilt_rad, ARM) @ alloc.thrust_n
    return np.max(np.abs(produced - tau)) <= tol * max(1.0, np.max(np.abs(tau)))


# --- §9.2 pseudo-inverse ----------------------------------------------------------------------------------------
@settings(max_examples=300, deadline=None)
@given(wrenches)
def test_pseudo_inverse_reproduces_any_wrench(tau):
    alloc = PseudoInverseAllocator(PARAMS).allocate(tau)
    assert reproduces(alloc, tau)
    assert np.all(alloc.thrust_n >= 0.0)


@settings(max_examples=100, deadline=None)
@given(wrenches)
def test_pseudo_inverse_closed_forms_of_model_doc_9_2(tau):
    X, Y, Z, L, M, N = tau
    r = ARM
    expected = np.array([-Z / 4 + M / (2 * r), Y / 2 + N / (4 * r),       # f1z f1t
                         -Z / 4 - L / (2 * r), -X / 2 + N / (4 * r),      # f2z f2t
                         -Z / 4 - M / (2 * r), -Y / 2 + N / (4 * r),      # f3z f3t
                         -Z / 4 + L / (2 * r), X / 2 + N / (4 * r)])      # f4z f4t
    assert np.allclose(PseudoInverseAllocator(PARAMS).components(tau), expected, atol=1e-9)


def test_pseudo_inverse_documented_example_surge_50_n():
    alloc = PseudoInverseAllocator(PARAMS).allocate([50.0, 0, 0, 0, 0, 0])
    assert np.allclose(alloc.thrust_n, [0, 25, 0, 25], atol=1e-12)
    assert np.degrees(alloc.tilt_rad[1]) == pytest.approx(-90) and np.degrees(alloc.tilt_rad[3]) == pytest.approx(90)


@settings(max_examples=100, deadline=None)
@given(wrenches, st.lists(st.floats(0.2, 5.0), min_size=4, max_size=4).map(np.array))
def test_weighted_pseudo_inverse_matches_the_null_space_solution_of_the_constrained_allocator(tau, w):
    """Without limits, the constrained allocator's exact step is the weighted least-norm solution."""
    pinv = PseudoInverseAllocator(PARAMS, thruster_weights=w)
    free = ConstrainedAllocator(PARAMS, thruster_weights=w, thrust_max_n=1e6)
    u_pinv = pinv.components(tau)
    a = free.allocate(tau)
    assert a.feasible
    f_pinv = np.hypot(u_pinv[0::2], u_pinv[1::2])
    assert np.allclose(a.thrust_n, f_pinv, atol=1e-8)
    # and it is the least weighted norm: moving along the null space only raises it
    b = extended_thrust_matrix(ARM)
    assert np.allclose(b @ u_pinv, tau, atol=1e-9)
    null = np.array([[1, 0, -1, 0, 1, 0, -1, 0], [0, 1, 0, -1, 0, 1, 0, -1]], float)
    ww = np.repeat(w, 2)
    for direction in null:
        assert abs(np.sum(ww * u_pinv * direction)) < 1e-8 * max(1.0, np.abs(u_pinv).max())


def test_near_zero_thrust_keeps_the_previous_tilt():
    for alloc in (PseudoInverseAllocator(PARAMS), ConstrainedAllocator(PARAMS)):
        alloc.allocate([30.0, -20.0, -50.0, 0, 0, 40.0])
        before = alloc.tilt_rad.copy()
        assert np.any(np.abs(before) > 0.1)
        zero = alloc.allocate(np.zeros(WRENCH_SIZE))
        assert np.all(zero.thrust_n == 0.0)
        assert np.array_equal(zero.tilt_rad, before)
        # a surge request leaves T1 and T3 at zero thrust: their tilts stay where they were
        surge = alloc.allocate([40.0, 0, 0, 0, 0, 0])
        assert surge.thrust_n[0] == 0.0 and surge.thrust_n[2] == 0.0
        assert surge.tilt_rad[0] == before[0] and surge.tilt_rad[2] == before[2]


# --- constrained allocator --------------------------------------------------------------------------------------
@settings(max_examples=300, deadline=None)
@given(thrusts, tilts, tilts)
def test_constrained_meets_every_feasible_request_exactly_with_least_thrust(f, delta, previous):
    tau = thrust_matrix(delta, ARM) @ f          # producible within [0, f_max] by construction
    ca = ConstrainedAllocator(PARAMS)
    ca.reset(previous)
    a = ca.allocate(tau)
    assert a.feasible
    assert reproduces(a, tau)
    assert np.all((a.thrust_n >= 0) & (a.thrust_n <= F_MAX))
    assert np.sum(a.thrust_n ** 2) <= np.sum(f ** 2) + 1e-9 * F_MAX ** 2   # f was one way of doing it
    assert np.allclose(a.residual, 0.0, atol=1e-9 * max(1.0, np.abs(tau).max()))


@settings(max_examples=200, deadline=None)
@given(thrusts, tilts, st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4).map(np.array))
def test_constrained_respects_the_tilt_rate_limit_and_meets_requests_inside_it(f, previous, fraction):
    dt = 0.05
    max_step = PARAMS.tilt_rate_limit_radps * dt
    delta = previous + fraction * max_step                  # reachable in one step
    tau = thrust_matrix(delta, ARM) @ f
    ca = ConstrainedAllocator(PARAMS)
    ca.reset(previous)
    a = ca.allocate(tau, dt_s=dt)
    moved = np.abs(np.angle(np.exp(1j * (a.tilt_rad - previous))))
    assert np.all(moved <= max_step * (1 + 1e-9) + 1e-12)
    assert a.feasible and reproduces(a, tau)


def test_saturation_gives_the_closest_achievable_wrench_and_its_residual():
    ca = ConstrainedAllocator(PARAMS)
    a = ca.allocate([300.0, 0, 0, 0, 0, 0])        # surge capacity is 2 f_max (T2 and T4 turned)
    assert not a.feasible
    assert np.allclose(a.achieved, [2 * F_MAX, 0, 0, 0, 0, 0], atol=1e-6)
    assert np.allclose(a.residual, [300.0 - 2 * F_MAX, 0, 0, 0, 0, 0], atol=1e-6)
    assert np.allclose(a.thrust_n, [0, F_MAX, 0, F_MAX], atol=1e-6)
    assert list(a.thrust_saturated) == [False, True, False, True]
    ca.reset()
    up = ca.allocate([0, 0, -500.0, 0, 0, 0])      # lift capacity is 4 f_max
    assert np.allclose(up.achieved, [0, 0, -4 * F_MAX, 0, 0, 0], atol=1e-6)
    assert np.all(up.thrust_saturated)


def _oracle_weighted_residual(ca, tau, previous, dt):
    """SLSQP on the same problem (true disk and sector constraints), from several starts."""
    b, q = ca.B, ca.Q
    half = PARAMS.tilt_rate_limit_radps * dt if dt is not None else None

    def cost(u):
        r = b @ u - tau
        return float(np.sum(q * r * r))

    cons = []
    for i in range(THRUSTER_COUNT):
        cons.append({"type": "ineq", "fun": lambda u, i=i: F_MAX ** 2 - u[2 * i] ** 2 - u[2 * i + 1] ** 2})
        if half is not None:
            for sgn in (1, -1):
                edge = previous[i] + sgn * half
                # the sector is the intersection of two half planes bounded by its edges
                nx, ny = -math.sin(edge) * sgn, math.cos(edge) * sgn
                cons.append({"type": "ineq", "fun": lambda u, i=i, nx=nx, ny=ny: -(nx * u[2 * i] + ny * u[2 * i + 1])})
    best = math.inf
    rng = np.random.default_rng(0)
    for _ in range(6):
        f0 = rng.uniform(0, F_MAX, 4)
        d0 = previous if half is not None else rng.uniform(-math.pi, math.pi, 4)
        u0 = np.ravel(np.column_stack([f0 * np.cos(d0), f0 * np.sin(d0)]))
        res = minimize(cost, u0, constraints=cons, method="SLSQP", options={"ftol": 1e-14, "maxiter": 500})
        if res.success or res.status == 8:
            feasible = all(c["fun"](res.x) >= -1e-7 for c in cons)
            if feasible:
                best = min(best, res.fun)
    return math.sqrt(best)


@pytest.mark.parametrize("seed", range(12))
def test_infeasible_requests_reach_the_optimum_a_general_solver_finds(seed):
    rng = np.random.default_rng(seed)
    tau = rng.normal(0.0, 400.0, 6) * np.array([1, 1, 1, ARM, ARM, ARM])
    dt = None if seed % 2 == 0 else 0.3
    previous = rng.uniform(-math.pi, math.pi, 4)
    ca = ConstrainedAllocator(PARAMS)
    ca.reset(previous)
    a = ca.allocate(tau, dt_s=dt)
    ours = ca.weighted_residual(a.residual)
    oracle = _oracle_weighted_residual(ca, tau, previous, dt)
    if a.feasible:
        assert ours < 1e-8
    assert ours <= oracle * (1 + 1e-5) + 1e-6, (ours, oracle)
    assert np.all(a.thrust_n <= F_MAX) and reproduces(a, a.achieved)


def test_a_failed_thruster_stays_at_zero_and_the_others_meet_a_feasible_request():
    rng = np.random.default_rng(3)
    for out in range(THRUSTER_COUNT):
        ca = ConstrainedAllocator(PARAMS)
        ca.set_failed(out)
        for _ in range(50):
            f = rng.uniform(0, F_MAX, 4)
            f[out] = 0.0
            tau = thrust_matrix(rng.uniform(-math.pi, math.pi, 4), ARM) @ f
            a = ca.allocate(tau)
            assert a.thrust_n[out] == 0.0
            assert a.feasible and reproduces(a, tau)
        beyond = ca.allocate([0, 0, -350.0, 0, 0, 0])    # three thrusters lift at most 300 N
        assert beyond.thrust_n[out] == 0.0 and not beyond.feasible
        assert beyond.achieved[2] >= -3 * F_MAX - 1e-6


def test_rate_limited_tilts_walk_to_the_solution():
    ca = ConstrainedAllocator(PARAMS)
    dt = 0.1
    steps = 0
    a = ca.allocate([50.0, 0, 0, 0, 0, 0], dt_s=dt)
    while not a.feasible:
        assert np.all(np.abs(a.tilt_rad) <= (steps + 1) * PARAMS.tilt_rate_limit_radps * dt + 1e-9)
        assert a.tilt_rate_limited[1] and a.tilt_rate_limited[3]
        a = ca.allocate([50.0, 0, 0, 0, 0, 0], dt_s=dt)
        steps += 1
        assert steps < 100
    # T2 and T4 need 90 degrees at 1 rad/s: about 1.6 s
    assert 1.0 <= (steps + 1) * dt <= 2.0
    assert reproduces(a, np.array([50.0, 0, 0, 0, 0, 0]))


@pytest.mark.parametrize("bad", [[np.nan, 0, 0, 0, 0, 0], [0, 0, 0, np.inf, 0, 0], [1, 2, 3],
                                 np.zeros((2, WRENCH_SIZE))])
def test_bad_requests_are_rejected_and_the_state_kept(bad):
    ca = ConstrainedAllocator(PARAMS)
    ca.allocate([10.0, 10.0, -10.0, 0, 0, 0])
    before = ca.tilt_rad.copy()
    with pytest.raises(ValueError):
        ca.allocate(bad)
    assert np.array_equal(ca.tilt_rad, before)
    with pytest.raises(ValueError):
        ca.allocate(np.zeros(WRENCH_SIZE), dt_s=-1.0)
    with pytest.raises(ValueError):
        ConstrainedAllocator(PARAMS, force_weight=0.0)
    with pytest.raises(ValueError):
        ca.set_failed(4)


def test_geometry_and_limits_come_from_the_model_parameters():
    p = PARAMS.replace(thrust_max_n=40.0, thruster_arm_m=5.0)
    ca = ConstrainedAllocator(p)
    assert ca.thrust_max_n == 40.0 and ca.arm_m == 5.0
    a = ca.allocate([0, 0, 0, 0, 0, 1000.0])             # yaw capacity 4 f_max arm
    assert a.achieved[5] == pytest.approx(4 * 40.0 * 5.0, rel=1e-6)


def test_idle_thrusters_are_steered_so_a_pure_moment_becomes_reachable():
    """A roll moment with no net force needs a thruster pointing down; from all-up tilts the rate limit forbids it
    at first, and the idle thrusters turn until the request is met."""
    ca = ConstrainedAllocator(PARAMS)
    tau = np.array([0.0, 0.0, 0.0, -20.0, 0.0, 0.0])
    dt = 0.1
    for steps in range(1, 60):
        a = ca.allocate(tau, dt_s=dt)
        if a.feasible:
            break
    assert a.feasible and reproduces(a, tau)
    assert steps * dt * PARAMS.tilt_rate_limit_radps >= 0.5 * math.pi      # some thruster turned past 90 deg
    assert np.max(np.abs(a.tilt_rad)) > 0.5 * math.pi


# --- any finite request, however large (hardening) ------------------------------------------------------------
DIRECTION = np.array([1.0, 0.5, -0.3, 0.2, 0.1, 0.05])


@pytest.mark.parametrize("magnitude", [1e9, 1e50, 1e167, 1e307, 1.7e308])
def test_a_huge_finite_request_gives_the_closest_wrench_of_a_far_request_and_a_finite_state(magnitude):
    """Before: >= 1e307 published NaN and kept NaN tilts for good; >= 1e167 gave zero thrust called feasible."""
    reference = ConstrainedAllocator(PARAMS).allocate(DIRECTION * 1e6, dt_s=0.005)
    ca = ConstrainedAllocator(PARAMS)
    a = ca.allocate(DIRECTION * magnitude, dt_s=0.005)
    for values in (a.thrust_n, a.tilt_rad, a.achieved, a.residual, ca.tilt_rad):
        assert np.all(np.isfinite(values))
    assert np.all((0.0 <= a.thrust_n) & (a.thrust_n <= PARAMS.thrust_max_n))
    assert not a.feasible
    assert np.allclose(a.achieved, reference.achieved, atol=1e-6 * 4 * PARAMS.thrust_max_n)
    assert np.isfinite(ca.weighted_residual(a.residual))
    after = ca.allocate([10.0, 0.0, -20.0, 0.0, 0.0, 0.0])       # the next request is served as usual
    assert after.feasible and np.allclose(after.achieved, [10.0, 0.0, -20.0, 0.0, 0.0, 0.0], atol=1e-9)


def test_the_request_scaling_is_what_makes_huge_requests_safe():
    """The failing case: without the scaling (limit raised past the request), the plane geometry overflows."""
    import aerostat_ros.model.allocation as allocation

    saved = allocation.REQUEST_SCALE_LIMIT
    try:
        allocation.REQUEST_SCALE_LIMIT = math.inf
        a = ConstrainedAllocator(PARAMS).allocate(DIRECTION * 1e167, dt_s=0.005)
        assert a.feasible and np.all(a.thrust_n == 0.0)          # the old wrong answer: "feasible", no thrust
    finally:
        allocation.REQUEST_SCALE_LIMIT = saved


def test_a_thrust_cap_bounds_every_thrust_and_says_so():
    a = ConstrainedAllocator(preset("demo_15m"))
    up = np.array([0.0, 0.0, -240.0, 0.0, 0.0, 0.0])             # 60 N a thruster straight up (FRD: -z)
    free = a.allocate(up)
    assert free.feasible and not free.power_limited and free.thrust_n.max() == pytest.approx(60.0, abs=1e-6)
    a.set_thrust_cap(20.0)
    capped = a.allocate(up)
    assert capped.thrust_n.max() <= 20.0 + 1e-9 and not capped.feasible and capped.power_limited
    assert capped.achieved[2] == pytest.approx(-80.0, abs=1e-6)  # the closest wrench within the cap
    a.set_thrust_cap(math.inf)
    assert a.allocate(up).feasible
    for bad in (math.nan, -1.0, "x"):
        with pytest.raises(ValueError):
            a.set_thrust_cap(bad)
