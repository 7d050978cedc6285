"""The paper's behaviours (docs/model.md §15, C1-C12).

C1-C9 are judged by aerostat_ros.studies.checks, the one implementation (aerostat-study prints the same
verdicts): here on the model's responses, where every check must pass, and on responses made to violate each check
(a growing oscillation where the paper says it converges, a wrong period, a model with the Munk moment's sign
flipped), where it must fail.  The linear-analysis claims (which mode goes unstable, thresholds, periods) and
C10-C12 are asserted directly on the model.
"""

import math

import numpy as np
import pytest

from aerostat_ros.model.dynamics import Model
from aerostat_ros.model.linear import max_real_part, modes, stability_threshold, trim_forward
from aerostat_ros.model.params import AerostatParams, preset
from aerostat_ros.model.state import W, zero_state
from aerostat_ros.studies import checks, responses
from aerostat_ros.studies.responses import Run

PARAMS = preset("demo_15m")
HULL_MODE = "hull long-period pitch"


def flipped_munk(params):
    """The Munk moment with its sign reversed: a viscous CM of -2 x the Munk slope on top of Convention 1."""
    d = params.derived
    return params.replace(viscous_moment_slope_per_rad=-4.0 * (d.lamb_k3 - d.lamb_k1))


_CACHE = {}


def case_results(case, params=PARAMS):
    key = (case, id(params))
    if key not in _CACHE:
        _CACHE[key] = (params, responses.run_case(params, responses.make_case(case)))
    return _CACHE[key][1]


def verdicts(case, params=PARAMS):
    return checks.evaluate(case, params, case_results(case, params))


# --- the model meets every check --------------------------------------------------------------------------------

@pytest.mark.parametrize("case, expected", [("zero-input", {"C1", "C2"}), ("zero-state", {"C3", "C4"}),
                                            ("coupling", {"C5"}), ("sling", {"C6", "C7"}),
                                            ("mass", {"C8", "C9"})])
def test_the_model_shows_every_behaviour_the_paper_states(case, expected):
    found = verdicts(case)
    assert {c.id for c in found} == expected
    assert all(c.judged for c in found)
    failed = [f"{c.id}: {c.detail}" for c in found if not c.passed]
    assert not failed, failed


def test_lateral_states_stay_exactly_zero_without_a_side_speed():
    for case in ("zero-input", "zero-state"):
        for run, _ in case_results(case):
            res = responses.simulate_run((PARAMS, run, responses.LATERAL, 60.0, False))
            assert all(np.all(res[n] == 0.0) for n in responses.LATERAL), (case, run.label)


# --- the checks fail where the behaviour is wrong -----------------------------------------------------------

def test_a_flipped_munk_moment_fails_the_stability_checks():
    """With the destabilising moment reversed, 100 N converges: C4, C6 at 100 N and C8 must say FAIL."""
    flipped = flipped_munk(PARAMS)
    by_id = {}
    for case in ("zero-state", "sling", "mass"):
        for c in verdicts(case, flipped):
            by_id.setdefault(c.id, []).append(c.passed)
    assert by_id["C4"] == [False]
    assert False in by_id["C6"]
    assert not all(by_id["C8"])


T = np.arange(0.0, 200.0 + 1e-9, 0.05)


def oscillation(sigma=-0.02, hull_period_s=18.0, swing_period_s=1.8, amplitude=0.01, t=T):
    """A hull mode growing (sigma > 0) or decaying at rate sigma, plus a decaying nacelle swing."""
    hull = amplitude * np.exp(sigma * t) * np.sin(2 * math.pi * t / hull_period_s)
    swing = 0.2 * amplitude * np.exp(-t / 30.0) * np.sin(2 * math.pi * t / swing_period_s)
    return hull + swing


def response(sigma=-0.02, u=None, t=T, **kw):
    d = {"t": t, "u": np.full_like(t, 1.0) if u is None else u}
    for name in ("w", "q", "lx", "p", "ly", "v", "r"):
        d[name] = oscillation(sigma, t=t, **kw)
    return d


def steady_speed(thrust_n, params=PARAMS):
    return trim_forward(Model(params), thrust_n).speed_mps


def rise(thrust_n, t=T):
    """u rising overdamped to its steady value."""
    return steady_speed(thrust_n) * (1.0 - np.exp(-t / 25.0))


def one(found, check_id):
    hits = [c for c in found if c.id == check_id]
    assert len(hits) == 1, found
    return hits[0]


def test_c3_passes_a_converging_step_and_fails_a_growing_one_or_an_overshoot():
    good = [(Run("from rest", "X_T = 50 N", 50.0), response(-0.02, u=rise(50.0)))]
    assert one(checks.zero_state(PARAMS, good), "C3").passed
    growing = [(Run("from rest", "X_T = 50 N", 50.0), response(+0.03, u=rise(50.0)))]
    assert not one(checks.zero_state(PARAMS, growing), "C3").passed
    ringing = steady_speed(50.0) * (1.0 - np.exp(-T / 10.0) * np.cos(T / 4.0))      # an underdamped rise
    overshoot = [(Run("from rest", "X_T = 50 N", 50.0), response(-0.02, u=ringing))]
    assert not one(checks.zero_state(PARAMS, overshoot), "C3").passed


def test_c4_passes_a_divergence_and_fails_a_decay():
    assert one(checks.zero_state(PARAMS, [(Run("from rest", "X_T = 100 N", 100.0), response(+0.04))]), "C4").passed
    assert not one(checks.zero_state(PARAMS, [(Run("from rest", "X_T = 100 N", 100.0), response(-0.01))]),
                   "C4").passed


def test_a_thrust_the_paper_says_nothing_about_is_reported_not_judged():
    found = checks.zero_state(PARAMS, [(Run("from rest", "X_T = 70 N", 70.0), response(+0.04))])
    assert [c.judged for c in found] == [False]


def test_c1_fails_a_growing_oscillation_and_c2_a_plain_decay():
    t = np.arange(0.0, 150.0 + 1e-9, 0.05)
    decaying_u = 3.0 * np.exp(-t / 60.0)
    small = response(-0.05, u=decaying_u, t=t)
    big = response(-0.05, u=2 * decaying_u, t=t, amplitude=0.2)
    runs = [(Run("X_T = 0 N", "u0 = 3 m/s", 0.0, u0_mps=3.0), small),
            (Run("X_T = 0 N", "u0 = 6 m/s", 0.0, u0_mps=6.0), big)]
    found = checks.zero_input(PARAMS, runs)
    assert one(found, "C1").passed
    assert not one(found, "C2").passed                        # decays from the start: no "grows first"
    runs[0] = (runs[0][0], response(+0.01, u=decaying_u, t=t))
    assert not one(checks.zero_input(PARAMS, runs), "C1").passed


def test_c5_fails_when_roll_does_not_repeat_pitch():
    ref = response(-0.02, u=rise(50.0))
    side = response(-0.02, u=rise(50.0))
    runs = [(Run("X_T = 50 N", "v0 = 3 m/s", 50.0, v0_mps=3.0), side), (Run("X_T = 50 N", "v0 = 0 m/s", 50.0), ref)]
    assert one(checks.coupling(PARAMS, runs), "C5").passed
    side["p"] = oscillation(-0.02, hull_period_s=30.0)
    assert not one(checks.coupling(PARAMS, runs), "C5").passed


def sling_runs(sigmas, swing_periods, thrust_n=50.0, amplitudes=(0.01, 0.05, 0.1)):
    return [(Run(f"X_T = {thrust_n:g} N", f"l = {l:g} m", thrust_n, changes={"sling_length_m": l}),
             {**response(s, u=rise(thrust_n), swing_period_s=sp), "lx": oscillation(s, swing_period_s=sp,
                                                                                 amplitude=a)})
            for l, s, sp, a in zip((1.0, 5.0, 10.0), sigmas, swing_periods, amplitudes)]


def test_c6_fails_when_one_sling_length_diverges_and_c7_when_the_swing_does_not_slow():
    found = checks.sling(PARAMS, sling_runs((-0.02, -0.02, -0.02), (1.8, 4.0, 5.7)))
    assert one(found, "C6").passed and one(found, "C7").passed
    found = checks.sling(PARAMS, sling_runs((-0.02, -0.02, +0.04), (1.8, 4.0, 5.7)))
    assert not one(found, "C6").passed
    found = checks.sling(PARAMS, sling_runs((-0.02, -0.02, -0.02), (1.8, 5.7, 4.0)))
    assert not one(found, "C7").passed


def mass_runs(sigmas, periods, thrust_n=100.0, amplitudes=(0.5, 0.05, 0.01)):
    return [(Run(f"X_T = {thrust_n:g} N", f"mL = {m:g} kg", thrust_n, changes={"nacelle_mass_kg": m}),
             response(s, hull_period_s=p, amplitude=a))
            for m, s, p, a in zip((150.0, 300.0, 600.0), sigmas, periods, amplitudes)]


def test_c8_fails_when_the_heavy_nacelle_diverges_and_c9_when_the_period_grows():
    good = mass_runs((0.03, -0.015, -0.1), (21.0, 12.0, 6.0))
    found = checks.mass(PARAMS, good)
    assert one(found, "C8").passed and one(found, "C9").passed
    assert not one(checks.mass(PARAMS, mass_runs((0.03, -0.015, +0.03), (21.0, 12.0, 6.0))), "C8").passed
    assert not one(checks.mass(PARAMS, mass_runs((0.03, -0.1, -0.1), (21.0, 12.0, 6.0))), "C8").passed  # 300 kg
    assert not one(checks.mass(PARAMS, mass_runs((0.03, -0.015, -0.1), (6.0, 12.0, 21.0))), "C9").passed


@pytest.mark.parametrize("fate, sigma, holds", [
    (checks.CONVERGES, -0.03, True), (checks.CONVERGES, +0.01, False),
    (checks.DIVERGES, +0.04, True), (checks.DIVERGES, 0.0, False),
    (checks.LIGHTLY_DAMPED, -0.015, True), (checks.LIGHTLY_DAMPED, -0.1, False),
    (checks.SUSTAINED, 0.0, True), (checks.SUSTAINED, +0.02, False),
])
def test_each_fate_holds_on_its_shape_and_not_on_another(fate, sigma, holds):
    assert checks.has_fate(response(sigma), fate) is holds


# --- linear-analysis claims -------------------------------------------------------------------------------------

def test_c4_the_unstable_mode_is_the_long_period_hull_mode():
    trim = trim_forward(Model(), 100.0)
    unstable = [m for m in modes(Model(), trim.state, trim.wrench) if not m.stable]
    assert [m.name for m in unstable] == [HULL_MODE]
    assert unstable[0].period_s > 10.0


def test_c6_thresholds_agree_within_a_few_percent():
    thresholds = [stability_threshold(Model(AerostatParams(sling_length_m=l)), 10.0, 200.0, 0.1)
                  for l in (1.0, 5.0, 10.0)]
    assert max(thresholds) / min(thresholds) - 1.0 < 0.03
    assert all(50.0 < t < 100.0 for t in thresholds)


def hull_mode(mass_kg, thrust_n):
    m = Model(AerostatParams(nacelle_mass_kg=mass_kg))
    x, tau = (zero_state(), None) if thrust_n == 0 else (lambda t: (t.state, t.wrench))(trim_forward(m, thrust_n))
    found = [md for md in modes(m, x, tau) if md.name == HULL_MODE]
    assert len(found) == 1
    return found[0], modes(m, x, tau)


def test_c8_300_kg_at_100_n_is_lightly_damped_in_its_hull_mode():
    """The hull mode, picked by its participation (its name), not the largest real part: at this trim that is
    the yaw subsidence (-K_r0/Izz), a numerical mode the paper's runs never excite."""
    hull, all_modes = hull_mode(300.0, 100.0)
    assert hull.eigenvalue.real < 0 and hull.damping_ratio < 0.1             # lightly damped
    slowest = max(all_modes, key=lambda m: m.eigenvalue.real)
    assert slowest.name != HULL_MODE
    assert hull_mode(150.0, 100.0)[0].eigenvalue.real > 0                  # the light nacelle: unstable
    assert hull_mode(600.0, 100.0)[0].damping_ratio > hull.damping_ratio     # the heavy one: better damped


def test_c9_natural_frequency_increases_with_nacelle_mass():
    periods = [hull_mode(mass, 0.0)[0].period_s for mass in (150.0, 300.0, 600.0)]
    assert periods[0] > periods[1] > periods[2]


def test_c10_envelope_increases_with_mass_ratio():
    total = Model().params.derived.total_mass_kg
    thrusts, speeds = [], []
    for ratio in (0.1, 0.2, 0.4, 0.8):
        mass = total * ratio / (1.0 + ratio)
        m = Model(AerostatParams(nacelle_mass_kg=mass))
        t_max = stability_threshold(m, 5.0, 600.0, 0.5)
        thrusts.append(t_max)
        speeds.append(trim_forward(m, t_max).speed_mps)
    assert np.all(np.diff(thrusts) > 0) and np.all(np.diff(speeds) > 0)


def test_c11_the_sling_length_changes_only_the_short_period_swing():
    swing, hull = [], []
    for length in (1.0, 5.0, 10.0):
        found = modes(Model(AerostatParams(sling_length_m=length)), zero_state())
        swing.append(next(m.period_s for m in found if m.name.startswith("nacelle short-period fore-aft")))
        hull.append(next(m.period_s for m in found if m.name == HULL_MODE))
    assert np.all(np.diff(swing) > 0)
    assert max(hull) / min(hull) - 1 < 0.01
    assert max_real_part(Model(AerostatParams(nacelle_mass_kg=600.0)), 100.0) < 0 < max_real_part(Model(), 100.0)


def test_c12_rest_is_an_equilibrium():
    assert np.all(Model().derivative(zero_state()) == 0.0)
    # the failing case: 1 kg more main body than buoyancy carries, and the hull starts to sink
    heavy = Model(AerostatParams(main_body_mass_kg=PARAMS.derived.main_body_mass_kg + 1.0))
    assert heavy.derivative(zero_state())[W] > 0.0
