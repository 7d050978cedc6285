"""The coupled ODE (docs/model.md §10-§11, §13): equilibrium, energy, symmetry, loud failures, RK4 vs adaptive."""

import math

import numpy as np
import pytest

from aerostat_ros.model import kernel
from aerostat_ros.model.dynamics import Model, rotation_body_to_earth
from aerostat_ros.model.errors import (ModelFault, NonFiniteInputError, NonFiniteStateError, SlackCableError,
                                       SlingHorizontalError)
from aerostat_ros.model.integrate import InputSchedule, simulate
from aerostat_ros.model.params import AerostatParams
from aerostat_ros.model.state import (EULER, LATERAL_STATES, PHI, POSITION, PSI, RATES, SLING, SLING_RATE, STATE_NAMES,
                                      STATE_SIZE, TAU_X, THETA, U, VELOCITY, WRENCH_SIZE, make_state, zero_state)

CONSERVATIVE = AerostatParams(
    drag_coefficient_cd0=0.0, normal_force_slope_per_rad=0.0, crossflow_drag_coefficient=0.0,
    viscous_moment_slope_per_rad=0.0, nacelle_drag_coefficient=0.0, k_omega0_nms_per_rad=0.0,
    k_omegav_nms2_per_radm=0.0, k_omega2_nms2_per_rad2=0.0, k_r0_nms_per_rad=0.0,
)


def test_rest_is_an_equilibrium_and_stays_for_1000_s():
    m = Model()
    assert np.all(m.derivative(zero_state()) == 0.0)
    res = simulate(m, zero_state(), None, duration_s=1000.0, dt=0.01, output_dt=1.0)
    assert np.max(np.abs(res.states)) < 1e-12
    assert res["tension"] == pytest.approx(150.0 * 9.80665, rel=1e-9)   # the sling carries the nacelle


def random_state(seed):
    rng = np.random.default_rng(seed)
    x = zero_state()
    x[EULER] = rng.uniform(-0.3, 0.3, 3)
    x[VELOCITY] = rng.uniform(-1.5, 1.5, 3)
    x[RATES] = rng.uniform(-0.1, 0.1, 3)
    x[SLING] = rng.uniform(-0.3, 0.3, 2)        # sling offset (l = 1 m)
    x[SLING_RATE] = rng.uniform(-0.3, 0.3, 2)
    return x


def at_rest(x):
    """The same position, attitude and sling offset, every velocity and rate zero (potential energy only)."""
    rest = zero_state()
    rest[POSITION], rest[EULER], rest[SLING] = x[POSITION], x[EULER], x[SLING]
    return rest


@pytest.mark.parametrize("seed", [1, 2])
def test_energy_is_conserved_without_dissipation(seed):
    """All dissipation and inputs off: E of docs/model.md §13 holds to 1e-7 over 100 s from a random 3-D state.

    The drift is measured relative to the initial kinetic energy (the potential's zero is arbitrary)."""
    m = Model(CONSERVATIVE)
    x0 = random_state(seed)
    res = simulate(m, x0, None, duration_s=100.0, dt=0.01, output_dt=0.5, method="adaptive",
                   rtol=1e-12, atol=1e-12)
    e = np.array([m.energy(x) for x in res.states])
    kinetic0 = e[0] - Model(CONSERVATIVE).energy(at_rest(x0))
    assert kinetic0 > 100.0
    assert np.max(np.abs(e - e[0])) / kinetic0 < 1e-7
    # and the motion is really 3-D and large
    assert np.ptp(res["phi"]) > 0.05 and np.ptp(res["ly"]) > 0.1 and np.ptp(res["psi"]) > 0.01


def test_energy_drift_of_rk4_falls_with_the_step():
    m = Model(CONSERVATIVE)
    x0 = random_state(3)
    drift = []
    for dt in (0.02, 0.01):
        res = simulate(m, x0, None, duration_s=50.0, dt=dt, output_dt=0.5)
        e = np.array([m.energy(x) for x in res.states])
        drift.append(np.max(np.abs(e - e[0])))
    assert drift[1] < drift[0] / 8          # fourth order or better on the invariant


def test_longitudinal_input_keeps_lateral_states_exactly_zero():
    res = simulate(Model(), make_state(u=3.0, w=0.2, q=0.01, lx=0.1), InputSchedule.step(5.0, [80, 0, 10, 0, 20, 0]),
                   duration_s=200.0, dt=0.01)
    for i in LATERAL_STATES:
        assert np.all(res.states[:, i] == 0.0), STATE_NAMES[i]
    assert np.ptp(res["w"]) > 1e-3 and np.ptp(res["lx"]) > 1e-3


def test_rk4_agrees_with_the_adaptive_reference():
    m = Model()
    kw = dict(duration_s=60.0, dt=0.01)
    rk = simulate(m, None, [50, 0, 0, 0, 0, 0], **kw)
    ref = simulate(m, None, [50, 0, 0, 0, 0, 0], method="adaptive", **kw)
    for name in ("u", "w", "q", "lx", "theta"):
        err = np.max(np.abs(rk[name] - ref[name])) / np.max(np.abs(ref[name]))
        assert err < 5e-6, name


def test_nan_input_raises_and_names_time_and_cause():
    sched = InputSchedule.step(2.0, [np.nan, 0, 0, 0, 0, 0])
    with pytest.raises(NonFiniteInputError) as err:
        simulate(Model(), None, sched, duration_s=5.0, dt=0.01)
    assert err.value.time_s == pytest.approx(2.0)
    assert "X" in err.value.cause and "t = 2" in str(err.value)


def test_nan_state_raises():
    with pytest.raises(NonFiniteStateError) as err:
        Model().step(make_state(w=np.nan), None, 0.01)
    assert "w" in err.value.cause
    with pytest.raises(NonFiniteStateError):
        simulate(Model(), make_state(q=np.inf), None, duration_s=1.0, method="adaptive")


def test_slack_cable_raises():
    # a hard downward push accelerates the hull down faster than the nacelle falls: the sling goes slack
    with pytest.raises(SlackCableError) as err:
        simulate(Model(), None, InputSchedule.step(1.0, [0, 0, 30000.0, 0, 0, 0]), duration_s=5.0, dt=0.01)
    assert err.value.time_s >= 1.0 and "tension" in err.value.cause


def test_sling_near_horizontal_raises():
    with pytest.raises(SlingHorizontalError) as err:
        simulate(Model(), make_state(lx=0.9995), None, duration_s=1.0)
    assert err.value.time_s == 0.0 and "lz" in err.value.cause


def test_a_fault_leaves_the_state_untouched():
    m = Model()
    x = make_state(u=1.0)
    before = x.copy()
    with pytest.raises(ModelFault):
        m.step_in_place(x, np.array([np.nan, 0, 0, 0, 0, 0]), 0.01, 10)
    assert np.array_equal(x, before)


def test_batch_stepping_matches_single_trajectories():
    m = Model()
    n = 8
    speeds = np.linspace(0.0, 3.0, n)
    states = np.zeros((n, STATE_SIZE))
    states[:, U] = speeds
    taus = np.zeros((n, WRENCH_SIZE))
    taus[:, TAU_X] = np.linspace(0.0, 100.0, n)
    prms = np.tile(m.packed, (n, 1))
    prms[-1, kernel.P_ML] = -1.0            # an impossible scenario faults alone
    status = np.zeros(n, dtype=np.int64)
    done = np.zeros(n, dtype=np.int64)
    kernel.rk4_batch(states, taus, prms, m.spline, 0.01, 500, status, done)
    for j in range(n - 1):
        x = make_state(u=speeds[j])
        m.step_in_place(x, taus[j].copy(), 0.01, 500)
        assert np.array_equal(x, states[j])
        assert status[j] == kernel.OK and done[j] == 500
    assert status[-1] != kernel.OK


# --- wind (docs/model.md §5, §7.2) ----------------------------------------------------------------------------

WIND_NED = (3.0, -2.0, 0.5)


def test_wind_is_galilean_a_steady_wind_is_the_same_physics_as_moving_through_still_air():
    """Seen from a frame drifting with the wind the air is still and the hull moves at V - V_w^B.  The body-frame
    accelerations agree once the turning of the wind vector in B is added: V_dot = V2_dot - omega x V_w^B.  This
    checks the airspeed terms, the added-mass term -M11 (omega x V_w^B) and the nacelle's drag together."""
    windy = Model(AerostatParams(wind_ned_mps=WIND_NED))
    still = Model()
    for seed in (3, 4, 5):
        x = random_state(seed)
        rot = rotation_body_to_earth(x[PHI], x[THETA], x[PSI])
        wind_b = rot.T @ np.array(WIND_NED)
        x2 = x.copy()
        x2[VELOCITY] = x[VELOCITY] - wind_b
        tau = np.random.default_rng(seed).uniform(-50, 50, WRENCH_SIZE)
        xd, xd2 = windy.derivative(x, tau), still.derivative(x2, tau)
        assert np.allclose(xd[VELOCITY], xd2[VELOCITY] - np.cross(x[RATES], wind_b), rtol=1e-9, atol=1e-12)
        for group in (RATES, EULER, SLING, SLING_RATE):
            assert np.allclose(xd[group], xd2[group], rtol=1e-9, atol=1e-12)
        assert np.allclose(xd[POSITION], xd2[POSITION] + np.array(WIND_NED), rtol=1e-9, atol=1e-12)
        assert windy.outputs(x, tau)["airspeed"] == pytest.approx(still.outputs(x2, tau)["airspeed"], rel=1e-12)


def test_the_galilean_check_fails_without_the_added_mass_wind_term():
    """The failing case: the same comparison without -omega x V_w^B does not hold when the hull rotates."""
    windy, still = Model(AerostatParams(wind_ned_mps=WIND_NED)), Model()
    x = random_state(3)
    wind_b = rotation_body_to_earth(x[PHI], x[THETA], x[PSI]).T @ np.array(WIND_NED)
    x2 = x.copy()
    x2[VELOCITY] -= wind_b
    assert not np.allclose(windy.derivative(x)[VELOCITY], still.derivative(x2)[VELOCITY], rtol=1e-6, atol=1e-9)


def test_with_no_thrust_the_hull_drifts_with_a_steady_wind():
    res = simulate(Model(AerostatParams(wind_ned_mps=(2.0, 0.0, 0.0))), None, None, duration_s=600.0, dt=0.02,
                   output_dt=1.0)
    u = res["u"]
    assert res["x"][-1] > 0 and 0.9 * 2.0 < u[-1] < 2.0                # quadratic drag: it approaches slowly
    assert res["airspeed"][-1] < 0.1 * res["airspeed"][0]


# --- inputs to simulate -----------------------------------------------------------------------------------------

def test_a_callable_input_is_held_over_each_step_like_a_constant_and_a_schedule():
    tau = [50.0, 0, 0, 0, 0, 0]
    const = simulate(Model(), None, tau, duration_s=20.0, dt=0.01)
    call = simulate(Model(), None, lambda t: tau, duration_s=20.0, dt=0.01)
    assert np.array_equal(const.states, call.states)
    step_at = 5.0
    sched = simulate(Model(), None, InputSchedule([0.0, step_at], [np.zeros(WRENCH_SIZE), tau]), duration_s=20.0,
                     dt=0.01)
    call = simulate(Model(), None, lambda t: tau if t >= step_at - 1e-9 else np.zeros(WRENCH_SIZE),
                    duration_s=20.0, dt=0.01)
    assert np.array_equal(sched.states, call.states)


def test_a_smooth_callable_input_agrees_between_rk4_and_the_adaptive_reference():
    def tau(t):
        return [40.0 * math.sin(0.3 * t), 0.0, 0.0, 0.0, 200.0 * math.cos(0.2 * t), 0.0]

    rk4 = simulate(Model(), None, tau, duration_s=60.0, dt=0.005, output_dt=1.0)
    ref = simulate(Model(), None, tau, duration_s=60.0, output_dt=1.0, method="adaptive", rtol=1e-10, atol=1e-12)
    for name in ("u", "w", "q", "lx"):
        assert np.max(np.abs(rk4[name] - ref[name])) < 2e-3 * np.max(np.abs(ref[name])), name


def test_a_callable_input_that_returns_a_bad_wrench_is_refused():
    with pytest.raises(ValueError):
        simulate(Model(), None, lambda t: [1.0, 2.0], duration_s=1.0, dt=0.01)
    with pytest.raises(NonFiniteInputError):
        simulate(Model(), None, lambda t: [math.nan] * WRENCH_SIZE, duration_s=1.0, dt=0.01)


def packed_layout_refusals(module) -> list:
    """What is wrong with a packed layout: its P_* indices must be 0..P_SIZE-1, each once (each declared with its
    source by ``_packed``: a hand-numbered one repeats or skips an index)."""
    indices = sorted(v for k, v in vars(module).items() if k.startswith("P_") and k != "P_SIZE" and isinstance(v, int))
    return [] if indices == list(range(module.P_SIZE)) and len(module.PACKED_SOURCES) == module.P_SIZE else [
        f"indices {indices} for {module.P_SIZE} elements"]


def test_the_packed_vector_comes_from_one_list_of_fields():
    import types
    from dataclasses import replace

    from aerostat_ros.model import kernel
    from aerostat_ros.model.dynamics import pack
    from aerostat_ros.model.params import preset

    assert packed_layout_refusals(kernel) == []
    demo = preset("demo_15m")
    prm = pack(demo)
    assert prm.shape == (kernel.P_SIZE,) and prm[kernel.P_L] == demo.sling_length_m
    assert prm[kernel.P_ALT0] == demo.altitude_m and prm[kernel.P_ML] == demo.nacelle_mass_kg
    longer = pack(replace(demo, sling_length_m=2.0 * demo.sling_length_m))
    assert longer[kernel.P_L] == 2.0 * demo.sling_length_m
    hand = types.SimpleNamespace(P_A=0, P_B=0, P_SIZE=2, PACKED_SOURCES=[None, None])     # an index given twice
    assert packed_layout_refusals(hand) == ["indices [0, 0] for 2 elements"]
