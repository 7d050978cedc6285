"""The paper's behaviours (docs/model.md §15), each in the form docs/model.md states.

Initial states are zero unless stated, no wind, mL = 150 kg, l = 1 m.  "Diverges" means Re(lambda) > 0 at the
thrust trim and the peak over [100, 150] s at least 10x the peak over [20, 40] s.
"""

import numpy as np
import pytest

from aerostat_ros.model.dynamics import Model
from aerostat_ros.model.integrate import simulate
from aerostat_ros.model.linear import max_real_part, modes, stability_threshold, trim_forward
from aerostat_ros.model.params import AerostatParams
from aerostat_ros.model.state import LATERAL_STATES, STATE_NAMES, make_state, zero_state

LATERAL = [STATE_NAMES[i] for i in LATERAL_STATES if STATE_NAMES[i] in ("v", "p", "r", "ly")]
DT = 0.01


def run(model, x0=None, thrust=0.0, duration=150.0):
    return simulate(model, x0, [thrust, 0, 0, 0, 0, 0], duration_s=duration, dt=DT, output_dt=0.05)


def window_peaks(res, name, width=10.0, end=150.0):
    return np.array([res.peak(name, a, a + width) for a in np.arange(0.0, end, width)])


def assert_lateral_zero(res):
    for name in LATERAL:
        assert np.all(res[name] == 0.0), name


def diverges(model, res, thrust, name):
    return max_real_part(model, thrust) > 0 and res.peak(name, 100, 150) >= 10 * res.peak(name, 20, 40)


@pytest.fixture(scope="module")
def baseline():
    return Model()


def test_c1_zero_input_small_speed_decays(baseline):
    u0 = 3.0
    res = run(baseline, make_state(u=u0))
    u = res["u"]
    assert np.max(u - np.minimum.accumulate(u)) < 0.01 * u0      # decays, wiggles below 1 % of u0
    assert u[-1] < 0.5 * u0
    for name in ("w", "lx"):
        peaks = window_peaks(res, name)
        assert peaks[1] < peaks[0], name                          # falls in the first 10 s
        assert np.all(np.diff(peaks) < 0), (name, peaks)          # window maxima keep decreasing
    q = window_peaks(res, "q")
    assert q[-1] < 0.1 * q.max()                                  # q oscillation is damped too
    assert_lateral_zero(res)


def test_c2_zero_input_large_speed_grows_then_attenuates(baseline):
    slow = run(baseline, make_state(u=3.0))
    res = run(baseline, make_state(u=6.0))
    for name in ("w", "q", "lx"):
        first = res.peak(name, 0, 10)
        later = res.peak(name, 10, 60)
        t_peak = res.t[np.argmax(np.abs(res[name]))]
        assert t_peak > 10.0, name
        assert later > 1.2 * first, name                           # increase first ...
        assert res.peak(name, 60, 150) < later, name               # ... then attenuate
    assert res.peak("w", 0, 150) / 6.0 > 5 * slow.peak("w", 0, 150) / 3.0
    assert_lateral_zero(res)


def test_c3_50_n_step_u_rises_overdamped(baseline):
    res = run(baseline, thrust=50.0, duration=200.0)
    u_trim = trim_forward(baseline, 50.0).speed_mps
    u = res["u"]
    assert u.max() < 1.01 * u_trim                                # overshoot below 1 %
    assert np.max(np.maximum.accumulate(u) - u) < 0.01 * u_trim   # no oscillation above 1 % of u_trim
    assert abs(u[-1] - u_trim) < 0.01 * u_trim                    # final value within 1 %
    for name in ("w", "q", "lx"):
        assert res.peak(name, 150, 200) < 0.25 * res.peak(name, 0, 200), name   # damped oscillation
    assert max_real_part(baseline, 50.0) < 0
    assert_lateral_zero(res)


def test_c4_100_n_step_diverges(baseline):
    res = run(baseline, thrust=100.0)
    for name in ("w", "q", "lx"):
        assert diverges(baseline, res, 100.0, name), name
    osc = [m for m in modes(baseline, trim_forward(baseline, 100.0).state, [100, 0, 0, 0, 0, 0])
           if not m.stable]
    assert [m.name for m in osc] == ["hull long-period pitch"]    # oscillatory and long-period
    assert osc[0].period_s > 10.0
    assert_lateral_zero(res)


@pytest.mark.parametrize("sling", [1.0, 5.0, 10.0])
def test_c6_stability_does_not_depend_on_sling_length(sling):
    m = Model(AerostatParams(sling_length_m=sling))
    assert max_real_part(m, 50.0) < 0 < max_real_part(m, 100.0)
    res = run(m, thrust=100.0)
    assert diverges(m, res, 100.0, "w")


def test_c6_thresholds_agree_within_a_few_percent():
    thresholds = [stability_threshold(Model(AerostatParams(sling_length_m=l)), 10.0, 200.0, 0.1)
                  for l in (1.0, 5.0, 10.0)]
    assert max(thresholds) / min(thresholds) - 1.0 < 0.03
    assert all(50.0 < t < 100.0 for t in thresholds)


def test_c8_nacelle_mass_sets_stability():
    def case(mass, thrust):
        m = Model(AerostatParams(nacelle_mass_kg=mass))
        return m, run(m, thrust=thrust, duration=200.0)

    m150, r100 = case(150.0, 100.0)
    _, r150 = case(150.0, 150.0)
    assert diverges(m150, r100, 100.0, "w")
    assert max_real_part(m150, 150.0) > max_real_part(m150, 100.0) > 0      # more violent at 150 N
    assert r150.peak("w", 0, 100) > 3 * r100.peak("w", 0, 100)

    m300, s100 = case(300.0, 100.0)
    _, s150 = case(300.0, 150.0)
    assert -0.02 < max_real_part(m300, 100.0) < 0                           # lightly damped
    assert s100.peak("w", 150, 200) < s100.peak("w", 0, 50)
    assert max_real_part(m300, 150.0) > 0                                    # sustained, bounded
    assert s150.peak("w", 150, 200) == pytest.approx(s150.peak("w", 100, 150), rel=0.25)

    for thrust in (100.0, 150.0):
        m600, res = case(600.0, thrust)
        assert max_real_part(m600, thrust) < 0
        assert res.peak("w", 150, 200) < 0.05 * res.peak("w", 0, 50)        # converges


def test_c9_natural_frequency_increases_with_nacelle_mass():
    periods = []
    for mass in (150.0, 300.0, 600.0):
        hull = [m for m in modes(Model(AerostatParams(nacelle_mass_kg=mass)), zero_state())
                if m.name == "hull long-period pitch"]
        periods.append(hull[0].period_s)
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


def test_c12_rest_is_an_equilibrium(baseline):
    assert np.all(baseline.derivative(zero_state()) == 0.0)
