"""The wind library (docs/model.md §19): Dryden statistics, the MIL-F-8785C tables, the gust, the profile, and
what the wind does to the aerostat (it drifts with it; at trim thrust it makes the trim airspeed through it)."""

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.signal import welch

from aerostat_ros.model import kernel
from aerostat_ros.model.dynamics import Model
from aerostat_ros.model.integrate import simulate
from aerostat_ros.model.linear import trim_forward
from aerostat_ros.model.state import (EULER, STATE_SIZE, TAU_X, U, V, WRENCH_SIZE, X_N, make_state,
                                      zero_state)
from aerostat_ros.model.turbulence import (FT_M, DrydenTurbulence, dryden_intensity_and_scale, dryden_psd,
                                           shaping_filter, stationary_covariance)
from aerostat_ros.model.wind import OneMinusCosineGust, WindConfig, WindField, WindProfile, build_wind_field

DT = 0.01
SPEED = 5.0


def psd_ratios(series, dt, sigma, scale, speed, axis, averaging_time_s=0.0, bins=12):
    """Welch estimate / analytic Dryden PSD, averaged in log-spaced bands from 2/tau to a tenth of the sample
    rate (the band the step resolves without aliasing)."""
    fs = 1.0 / dt
    f, s_hz = welch(series, fs=fs, nperseg=2 ** 16)
    tau = scale / speed
    analytic = 2 * math.pi * dryden_psd(2 * math.pi * f, sigma, scale, speed, axis) \
        / (1 + (2 * math.pi * f * averaging_time_s) ** 2)
    edges = np.geomspace(2.0 / (2 * math.pi * tau), fs / 10, bins + 1)
    ratios = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        band = (f >= lo) & (f < hi)
        if band.sum() >= 3:
            ratios.append(s_hz[band].mean() / analytic[band].mean())
    return np.array(ratios)


@pytest.fixture(scope="module")
def long_series():
    turb = DrydenTurbulence((2.0, 1.5, 1.0), (200.0, 200.0, 60.0), SPEED, DT, seed=7)
    return turb, turb.advance(2 ** 21)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_turbulence_has_the_dryden_psd(long_series, axis):
    turb, y = long_series
    r = psd_ratios(y[:, axis], DT, turb.sigma_mps[axis], turb.scale_m[axis], SPEED, "uvw"[axis])
    assert len(r) >= 8
    assert np.all(np.abs(r - 1) < 0.2), r


def test_psd_check_fails_for_a_wrong_scale_length(long_series):
    turb, y = long_series
    r = psd_ratios(y[:, 0], DT, turb.sigma_mps[0], 4 * turb.scale_m[0], SPEED, "u")
    assert np.any(np.abs(r - 1) >= 0.2)


def test_hull_averaging_is_the_dryden_psd_times_its_low_pass():
    turb = DrydenTurbulence((2.0, 1.5, 1.0), (200.0, 200.0, 60.0), SPEED, DT, seed=3, averaging_length_m=15.0)
    y = turb.advance(2 ** 21)
    for axis in range(3):
        r = psd_ratios(y[:, axis], DT, turb.sigma_mps[axis], turb.scale_m[axis], SPEED, "uvw"[axis],
                       turb.averaging_time_s, bins=8)
        assert np.all(np.abs(r - 1) < 0.2), (axis, r)
    # and it is not the unaveraged spectrum at the high end
    r = psd_ratios(y[:, 0], DT, turb.sigma_mps[0], turb.scale_m[0], SPEED, "u", 0.0, bins=8)
    assert r[-1] < 0.5


def test_variance_is_sigma_squared_and_mean_zero():
    sigma = (2.0, 1.5, 1.0)
    turb = DrydenTurbulence(sigma, (200.0, 200.0, 60.0), SPEED, 0.05, seed=11)
    y = turb.advance(4_000_000)                       # 200 000 s, ~5000 correlation times of u
    assert np.all(np.abs(y.var(axis=0) / np.square(sigma) - 1) < 0.10), y.var(axis=0)
    assert np.all(np.abs(y.mean(axis=0)) < 0.1 * np.array(sigma))


@pytest.mark.parametrize("axis", "uvw")
def test_filter_variance_is_the_integral_of_the_psd(axis):
    a, b, c = shaping_filter(1.7, 150.0, 3.0, axis)
    by_lyapunov = (c @ stationary_covariance(a, b) @ c.T).item()
    by_psd, _ = quad(lambda w: dryden_psd(w, 1.7, 150.0, 3.0, axis), 0, np.inf, limit=200)
    assert by_lyapunov == pytest.approx(1.7 ** 2, rel=1e-9)
    assert by_psd == pytest.approx(1.7 ** 2, rel=1e-6)


def test_same_seed_same_series_however_cut():
    def make(seed):
        return DrydenTurbulence((1.0, 1.0, 1.0), (100.0, 100.0, 50.0), 2.0, DT, seed=seed, averaging_length_m=15.0)
    whole = make(5).advance(1000)
    t = make(5)
    pieces = np.vstack([t.advance(1), t.advance(333), t.advance(666)])
    np.testing.assert_array_equal(whole, pieces)
    assert not np.array_equal(whole, make(6).advance(1000))
    t.reset()
    np.testing.assert_array_equal(t.advance(1000), whole)


def test_field_series_is_continuous_across_calls():
    def field():
        return build_wind_field(WindConfig(turbulence="light", seed=2), 100.0, DT, 15.0)
    a = field()
    whole = a.advance(100)
    b = field()
    first, second = b.advance(40), b.advance(60)
    np.testing.assert_array_equal(first[-1], second[0])
    np.testing.assert_array_equal(np.vstack([first, second[1:]]), whole)


def test_mil_f_8785c_intensities_and_scales():
    # low altitude, 100 ft, moderate: sigma_w = 0.1 W20 (30 kt), L_w = h, L_u = h / (0.177 + 0.000823 h)^1.2
    sigma, scale = dryden_intensity_and_scale(100 * FT_M, "moderate")
    k = 0.177 + 0.000823 * 100
    assert sigma[2] == pytest.approx(0.1 * 30 * 0.514444)
    assert sigma[0] == pytest.approx(sigma[2] / k ** 0.4)
    assert scale[2] == pytest.approx(100 * FT_M)
    assert scale[0] == pytest.approx(100 / k ** 1.2 * FT_M)
    # 65 000 ft (~20 km): light and moderate are calm; severe is 7.9 ft/s; L = 1750 ft
    for severity, expect_ftps in (("light", 0.0), ("moderate", 0.0), ("severe", 7.9)):
        sigma, scale = dryden_intensity_and_scale(65000 * FT_M, severity)
        np.testing.assert_allclose(sigma, expect_ftps * FT_M)
        np.testing.assert_allclose(scale, 1750 * FT_M)
    # continuous at the ends of the transition band
    for h_ft in (1000, 2000):
        below = dryden_intensity_and_scale((h_ft - 1e-6) * FT_M, "severe")
        above = dryden_intensity_and_scale((h_ft + 1e-6) * FT_M, "severe")
        np.testing.assert_allclose(below, above, rtol=1e-6)
    with pytest.raises(ValueError, match="severity"):
        dryden_intensity_and_scale(100.0, "extreme")


def test_one_minus_cosine_gust_shape_and_timing():
    g = OneMinusCosineGust(amplitude_mps=3.0, length_m=20.0, direction_ned=(0, 2, 0), start_time_s=10.0,
                           speed_mps=4.0)
    rise = 5.0                                     # d_m / V
    t = np.array([0.0, 9.99, 10.0, 10 + rise / 2, 10 + rise, 10 + 1.5 * rise, 10 + 2 * rise, 30.0])
    v = g.magnitude(t)
    np.testing.assert_allclose(v, [0, 0, 0, 1.5, 3.0, 1.5, 0, 0], atol=1e-12)
    np.testing.assert_allclose(g.velocity(10 + rise), [0, 3.0, 0])       # direction normalised
    ramp = OneMinusCosineGust(3.0, 20.0, (1, 0, 0), 10.0, 4.0, shape="ramp")
    assert ramp.magnitude(30.0) == pytest.approx(3.0)
    for bad in (dict(length_m=0.0), dict(amplitude_mps=math.nan), dict(direction_ned=(0, 0, 0)),
                dict(start_time_s=-1.0), dict(shape="square")):
        with pytest.raises(ValueError):
            OneMinusCosineGust(**{**dict(amplitude_mps=1.0, length_m=10.0), **bad})


def test_profile_interpolates_and_holds_beyond_its_ends():
    prof = WindProfile.from_rows([[0, 0, 0, 0], [1000, 10, -4, 0], [2000, 10, 0, 0]])
    np.testing.assert_allclose(prof.at(500), [5, -2, 0])
    np.testing.assert_allclose(prof.at(-50), [0, 0, 0])
    np.testing.assert_allclose(prof.at(5000), [10, 0, 0])
    table = prof.table
    for h in (-50.0, 0.0, 250.0, 1000.0, 1500.0, 9000.0):       # the kernel's lookup agrees
        np.testing.assert_allclose(kernel.mean_wind(table, h), prof.at(h))
    for rows in ([[0, 0, 0]], [[0, 0, 0, 0], [0, 1, 1, 1]], [[0, math.nan, 0, 0]], [[0, 500, 0, 0]]):
        with pytest.raises(ValueError):
            WindProfile.from_rows(rows)


def test_config_rejects_bad_values_with_their_names():
    for bad, match in ((dict(mean_ned_mps=(math.inf, 0, 0)), "mean wind"), (dict(turbulence="gale"), "turbulence"),
                       (dict(seed=-1), "seed"), (dict(seed=1.5), "seed"), (dict(reference_speed_floor_mps=0), "floor"),
                       (dict(turbulence="custom", sigma_mps=(1, 1, -1)), "intensities")):
        with pytest.raises(ValueError, match=match):
            WindConfig(**bad)
    with pytest.raises(ValueError, match="unknown wind key"):
        WindConfig.from_dict({"mean": [0, 0, 0]})


@pytest.mark.parametrize("doc", [
    {"mean_ned_mps": "east"}, {"mean_ned_mps": [1, 2]}, {"mean_ned_mps": [1e9, 0, 0]}, {"profile_rows": 5},
    {"profile_rows": [[0, 1, 2]]}, {"profile_rows": [["a", 0, 0, 0]]}, {"turbulence": 3}, {"seed": "x"},
    {"seed": -5}, {"gusts": [{"amplitude_mps": 1.0}]}, {"gusts": [{"amplitude_mps": "big", "length_m": 1}]},
    {"gusts": 7}, {"gusts": [{"amplitude_mps": 1.0, "length_m": 10.0, "colour": "red"}]},
    {"averaging_length_m": "hull"}, {"averaging_length_m": -1.0}, {"reference_speed_floor_mps": math.inf},
    {"turbulence": "custom", "sigma_mps": [1, 1]}, {"turbulence": "custom", "scale_m": [0, 1, 1]},
])
def test_a_bad_wind_mapping_is_a_value_error(doc):
    with pytest.raises(ValueError):
        WindConfig.from_dict(doc)


def test_reference_speed_is_the_mean_wind_with_a_floor():
    calm = build_wind_field(WindConfig(turbulence="light"), 100.0, DT, 15.0)
    windy = build_wind_field(WindConfig(mean_ned_mps=(3.0, 4.0, 0.0), turbulence="light"), 100.0, DT, 15.0)
    assert calm.reference_speed_mps == 1.0 and windy.reference_speed_mps == pytest.approx(5.0)
    assert windy.turbulence.averaging_time_s == pytest.approx(15.0 / 5.0)


# --- what the wind does to the aerostat -------------------------------------------------------------------

def ground_velocity_ne(result, t_end=None):
    """Ground velocity (north, east) of the hull from its positions over the 10 s before t_end (default: the
    end)."""
    t, x, y = result.t, result["x"], result["y"]
    t_end = t[-1] if t_end is None else t_end
    late = (t >= t_end - 10.0) & (t <= t_end)
    return np.array([np.polyfit(t[late], x[late], 1)[0], np.polyfit(t[late], y[late], 1)[0]])


def approaches(result, wind_ne, within=0.08):
    """The gap between the ground velocity and the wind shrinks all along and ends below ``within`` of the
    wind (quadratic drag closes it slowly, like 1/t)."""
    gaps = [np.linalg.norm(ground_velocity_ne(result, t) - wind_ne) for t in (100.0, 300.0, 600.0, 1200.0)]
    return bool(np.all(np.diff(gaps) < 0) and gaps[-1] < within * np.linalg.norm(wind_ne))


def test_zero_thrust_in_a_steady_wind_drifts_with_it():
    model = Model()
    wind = np.array([1.2, -0.8, 0.0])
    res = simulate(model, None, None, duration_s=1200.0, dt=0.05, output_dt=0.5,
                   wind=WindField.constant(wind, dt_s=0.05))
    assert approaches(res, wind[:2])
    np.testing.assert_allclose(res.wind_ned[-1], wind)
    assert not approaches(res, -wind[:2])                    # the check can fail: not the opposite wind
    assert not approaches(res, 1.3 * wind[:2])               # nor a stronger one


def test_head_wind_at_trim_thrust_gives_trim_airspeed_minus_the_wind():
    model = Model()
    trim = trim_forward(model, 40.0)
    head = 1.0                                                # wind from ahead (the nose points north)
    tau = np.zeros(WRENCH_SIZE)
    tau[TAU_X] = 40.0
    x0 = trim.state.copy()
    x0[U] -= head                                             # start at the expected ground speed
    res = simulate(model, x0, tau, duration_s=400.0, dt=0.02, output_dt=0.5,
                   wind=WindField.constant((-head, 0.0, 0.0), dt_s=0.02))
    ground_n, _ = ground_velocity_ne(res)
    through_air_n = model.derivative(trim.state, trim.wrench)[X_N]     # the trim's speed over ground in calm air
    assert ground_n == pytest.approx(through_air_n - head, abs=0.02)
    assert res["airspeed"][-1] == pytest.approx(trim.speed_mps, rel=1e-3)
    assert abs(ground_n - (through_air_n + head)) > 1.0             # a tail-wind expectation fails


def test_wind_acceleration_acts_as_the_displaced_and_added_air_pushing():
    """(rho Vol + M11) R^T a_w is a force on the hull (§19.5): the derivative with a wind acceleration equals the
    derivative with that force applied as a body wrench instead."""
    model = Model()
    x = make_state(u=0.5, theta=0.05)
    d = model.params.derived
    accel = np.array([0.2, -0.1, 0.05])
    model.set_wind((0.5, 0.0, 0.0), accel)
    with_accel = model.derivative(x)
    model.set_wind((0.5, 0.0, 0.0))
    rt = np.linalg.inv(kernel_rotation(x))
    push = rt @ accel * (d.density_kgpm3 * d.volume_m3 + np.array([d.m11_kg, d.m11_kg, d.m33_kg]))
    as_force = model.derivative(x, np.concatenate([push, np.zeros(3)]))
    np.testing.assert_allclose(with_accel, as_force, rtol=1e-12, atol=1e-14)
    assert not np.allclose(with_accel, model.derivative(x))


def kernel_rotation(x):
    from aerostat_ros.model.dynamics import rotation_body_to_earth

    return rotation_body_to_earth(*x[EULER])


def test_a_gust_run_is_the_same_stepped_in_chunks_or_as_a_trajectory():
    """The sim steps in chunks of any size (Model.step_in_place), the studies as one trajectory: same wind,
    same result (to rounding: the two compiled loops may order a few operations differently)."""
    cfg = WindConfig(mean_ned_mps=(0.0, 1.0, 0.0), turbulence="moderate", seed=4,
                     gusts=(OneMinusCosineGust(2.0, 30.0, (1, 0, 0), 3.0),))
    model = Model()
    tau = np.zeros(WRENCH_SIZE)
    traj = simulate(model, None, tau, duration_s=20.0, dt=DT, wind=build_wind_field(cfg, 0.0, DT, 15.0))
    field = build_wind_field(cfg, 0.0, DT, 15.0)
    x = zero_state()
    done = 0
    for chunk in (1, 7, 300, 1, 1691):
        model.step_in_place(x, tau, DT, chunk, wind_series=field.advance(chunk), profile=field.profile)
        done += chunk
    assert done == 2000
    np.testing.assert_allclose(x, traj.final_state, rtol=1e-10, atol=1e-12)
    assert np.linalg.norm(x[[U, V]]) > 0.05                   # the wind moved it
    assert x.shape == (STATE_SIZE,)


def test_nonfinite_wind_is_a_fault_not_a_nan_state():
    model = Model()
    x = zero_state()
    series = np.zeros((11, 3))
    series[5, 1] = math.nan
    from aerostat_ros.model.errors import NonFiniteInputError
    with pytest.raises(NonFiniteInputError):
        model.step_in_place(x, np.zeros(WRENCH_SIZE), DT, 10, wind_series=series)
    assert np.all(np.isfinite(x))


def _batch_noise(key, n):
    """The nine normals of each of the batch's n turbulence steps, in the order it draws them (five pairs a step,
    the tenth normal unused)."""
    from aerostat_ros.gym import kernels as K

    normals = np.empty(10 * n)
    K.fill_normals(np.uint64(key), np.uint64(0), normals)
    return normals.reshape(n, 10)[:, :9].reshape(n, 3, 3).copy()


def test_the_engine_and_the_gym_batch_make_the_same_turbulence_from_the_same_noise():
    """One Dryden step (model.turbulence's filter_output and filter_update): the engine's loop (run_filters, the
    output at a sample, then the update) and the batch's (turbulence_step: the update, then the output at the new
    sample) give the same series, sample by sample.  The failing case: a batch step in the other order lags a
    sample behind."""
    from aerostat_ros.gym import kernels as K
    from aerostat_ros.model.turbulence import filter_output, filter_update, run_filters, turbulence_axes_to_ned

    turb = DrydenTurbulence((1.0, 0.8, 0.5), (200.0, 100.0, 50.0), 5.0, 0.1, averaging_length_m=30.0)
    axes = turbulence_axes_to_ned((3.0, 4.0, 0.0))
    n, key = 300, 20261224
    noise = _batch_noise(key, n)
    start = turb.stationary_state(np.random.default_rng(3).standard_normal(9))

    engine = np.empty((n + 1, 3))
    run_filters(start.copy(), turb.phi, turb.root, turb.c, np.vstack([noise, np.zeros((1, 3, 3))]), axes, engine)

    state, counter, batch = start.copy(), np.uint64(0), np.empty((n + 1, 3))
    filter_output(state, turb.c, axes, batch[0])               # the batch's first sample (FlightBatch's reset)
    for k in range(n):
        counter = np.uint64(K.turbulence_step(state, turb.phi, turb.root, turb.c, axes, np.uint64(key), counter,
                                              batch[k + 1]))          # numba hands a uint64 back as an int
    assert np.std(engine[:, 0]) > 0.1                           # a real series, not zeros
    np.testing.assert_allclose(batch, engine, rtol=1e-12, atol=1e-12)

    state, other = start.copy(), np.empty((n, 3))
    for k in range(n):                                          # output first, then the update
        filter_output(state, turb.c, axes, other[k])
        for ax in range(3):
            filter_update(state, turb.phi, turb.root, ax, *noise[k, ax])
    assert not np.allclose(other, batch[1:], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(other, engine[:-1], rtol=1e-12, atol=1e-12)   # a sample behind


def test_the_gust_is_one_formula_for_the_engine_and_the_batch():
    from aerostat_ros.gym import kernels as K

    gust = OneMinusCosineGust(3.0, 40.0, (0.0, 1.0, 0.0), start_time_s=2.0, speed_mps=4.0)
    row = np.zeros(K.GUST_SIZE)
    row[K.G_START], row[K.G_RISE], row[K.G_AMP] = gust.start_time_s, gust.rise_time_s, gust.amplitude_mps
    t = np.linspace(0.0, 30.0, 301)
    batch = np.array([K.gust_speed(row, ti) for ti in t])
    np.testing.assert_allclose(batch, gust.magnitude(t), rtol=1e-13, atol=1e-13)
    assert batch.max() == pytest.approx(3.0) and batch[0] == 0.0 and batch[-1] == pytest.approx(0.0, abs=1e-12)
    ramp = OneMinusCosineGust(3.0, 40.0, shape="ramp", start_time_s=2.0, speed_mps=4.0)
    assert not np.allclose(batch, ramp.magnitude(t))           # the batch's is the full gust: a ramp is caught
