"""The sensor models (aerostat_ros.sensors): their statistics recovered from their output the way a datasheet's
figures are measured (an Allan deviation, an autocorrelation), each check with a case it must fail; the lever
arm, the Earth field, the atmosphere; faults, seeds, lock-step repeatability and non-finite input."""

import math
from dataclasses import replace

import numpy as np
import pytest

from aerostat_ros.model.atmosphere import isa, isa_temperature_pressure
from aerostat_ros.model.params import AerostatParams
from aerostat_ros.model.state import PSI, R, RATES, STATE_SIZE, VELOCITY, make_state
from aerostat_ros.sensors.baro import Baro, BaroParams
from aerostat_ros.sensors.faults import FaultRejected, SensorFault
from aerostat_ros.sensors.gnss import Gnss, GnssParams
from aerostat_ros.model.atmosphere import G0
from aerostat_ros.sensors.imu import Imu, ImuParams
from aerostat_ros.sensors.mag import Mag, MagParams, dipole_field_ned_t
from aerostat_ros.sensors.noise import FLICKER_ALLAN_FACTOR, allan_deviation
from aerostat_ros.sensors.suite import SENSORS, SensorConfig, SensorSuite, with_sensor
from aerostat_ros.sensors.truth import Truth, point_acceleration_frd, specific_force_frd
from aerostat_ros.sim.engine import SimEngine

TOLERANCE = 0.2          # the issue's: each figure within 20 %


def rng(seed=1):
    return np.random.default_rng(seed)


def still_truth(t_s=0.0, altitude_origin_m=0.0, **state):
    x = make_state(**state)
    return Truth.of_state(t_s, x, np.zeros_like(x), altitude_origin_m, G0)


# --- the IMU: Allan deviation ----------------------------------------------------------------------------
def still_gyro(params: ImuParams, seconds: float, seed=1):
    """A still, level IMU's gyro for ``seconds`` (one block, the same code the sim calls per sample)."""
    imu = Imu(params, rng(seed))
    n = int(seconds * params.rate_hz)
    _, gyro, _ = imu.measure(np.tile([0.0, 0.0, -G0], (n, 1)), np.zeros((n, 3)))
    return gyro


def recovered(samples, rate_hz, bias_tau_c_s):
    """(white noise density, bias instability) read off the Allan deviation as a datasheet does: N on the
    -1/2 slope (sigma(tau) sqrt(tau) at short tau), B from the bump of the bias (its white part removed) / 0.664;
    each the median over the three axes."""
    tau, adev = allan_deviation(samples, rate_hz)
    short = (tau >= 5.0 / rate_hz) & (tau <= 0.05 * bias_tau_c_s)
    density = np.median(adev[short] * np.sqrt(tau[short, None]), axis=0)
    bump = (tau >= 0.5 * bias_tau_c_s) & (tau <= 5.0 * bias_tau_c_s)
    bias = np.sqrt(np.clip(adev[bump] ** 2 - density ** 2 / tau[bump, None], 0.0, None)).max(axis=0)
    return float(np.median(density)), float(np.median(bias / FLICKER_ALLAN_FACTOR))


GYRO = replace(ImuParams(), rate_hz=50.0, bias_correlation_time_s=10.0, gyro_random_walk_radps2_rthz=0.0,
               gyro_bias_instability_radps=2e-4)


@pytest.fixture(scope="module")
def gyro_figures():
    return recovered(still_gyro(GYRO, 20_000.0), GYRO.rate_hz, GYRO.bias_correlation_time_s)


def within(value, claimed):
    return abs(value / claimed - 1.0) <= TOLERANCE


def test_a_still_imus_allan_deviation_gives_back_its_noise_density_and_bias_instability(gyro_figures):
    density, bias = gyro_figures
    assert within(density, GYRO.gyro_noise_density_radps_rthz), density
    assert within(bias, GYRO.gyro_bias_instability_radps), bias


def test_the_allan_check_fails_on_a_wrong_density_or_bias_instability(gyro_figures):
    density, bias = gyro_figures
    assert not within(density, 1.3 * GYRO.gyro_noise_density_radps_rthz)
    assert not within(bias, 1.3 * GYRO.gyro_bias_instability_radps)
    noisier = replace(GYRO, gyro_noise_density_radps_rthz=1.3 * GYRO.gyro_noise_density_radps_rthz)
    d, _ = recovered(still_gyro(noisier, 2_000.0), GYRO.rate_hz, GYRO.bias_correlation_time_s)
    assert not within(d, GYRO.gyro_noise_density_radps_rthz)


def test_the_accelerometer_reads_gravity_up_with_its_density():
    p = replace(ImuParams(), rate_hz=100.0)
    imu = Imu(p, rng(3))
    n = 200_000
    accel, _, _ = imu.measure(specific_force_frd(still_truth(), p.position_frd_m)[None, :].repeat(n, 0),
                              np.zeros((n, 3)))
    assert abs(np.mean(accel[:, 2]) + G0) < 0.01                   # -g along FRD z: up
    (short_s,), (adev,) = allan_deviation(accel, p.rate_hz, [5])
    assert within(float(np.median(adev * math.sqrt(short_s))), p.accel_noise_density_mps2_rthz)


def test_saturation_clips_and_counts():
    p = ImuParams()
    imu = Imu(p, rng())
    _, gyro, saturated = imu.measure([[0.0, 0.0, -G0]], [[100.0, 0.0, 0.0]])
    assert gyro[0, 0] == p.gyro_range_radps and saturated[0] and imu.saturations == 1


def test_the_lever_arm_adds_the_centripetal_and_tangential_terms():
    omega, alpha = 0.5, 0.2
    x = make_state(r=omega)
    x_dot = np.zeros(STATE_SIZE)
    x_dot[R] = alpha
    truth = Truth.of_state(0.0, x, x_dot, 0.0, G0)
    a = point_acceleration_frd(truth, [2.0, 0.0, 0.0])
    assert np.allclose(a, [-omega ** 2 * 2.0, alpha * 2.0, 0.0])
    assert not np.allclose(point_acceleration_frd(truth, [0.0, 0.0, 0.0]), [-omega ** 2 * 2.0, alpha * 2.0, 0.0])


def test_scale_and_misalignment_act_on_the_true_value():
    p = replace(ImuParams(), gyro_noise_density_radps_rthz=0.0, gyro_bias_instability_radps=0.0,
                gyro_random_walk_radps2_rthz=0.0, scale_error=(0.1, 0.0, 0.0), misalignment_rad=(0.0, 0.0, 0.01))
    _, gyro, _ = Imu(p, rng()).measure([[0.0, 0.0, -G0]], [[1.0, 0.0, 0.0]])
    assert np.allclose(gyro[0], [1.1, -0.01, 0.0], atol=1e-12)


# --- the GNSS: autocorrelation ---------------------------------------------------------------------------
def correlation_time(errors, rate_hz):
    """The lag where the autocorrelation of each axis first falls below 1/e, averaged over the axes, s."""
    out = []
    for e in errors.T:
        e = e - e.mean()
        f = np.fft.rfft(e, 2 * len(e))
        acf = np.fft.irfft(f * np.conj(f))[:len(e)]
        acf /= acf[0]
        out.append(np.argmax(acf < math.exp(-1.0)) / rate_hz)
    return float(np.mean(out))


def gnss_errors(tau_c_s, seconds=60_000.0):
    p = replace(GnssParams(), correlation_time_s=tau_c_s, white_sigma_m=0.0)
    g = Gnss(p, rng(5), 31.0, 121.0)
    return g.position_errors(int(seconds * p.rate_hz)), p


def test_the_gnss_errors_autocorrelation_falls_with_its_time_constant():
    errors, p = gnss_errors(60.0)
    assert within(correlation_time(errors, p.rate_hz), 60.0)
    assert within(float(np.std(errors[:, 0])), p.horizontal_sigma_m)
    assert within(float(np.std(errors[:, 2])), p.vertical_sigma_m)


def test_the_autocorrelation_check_fails_on_a_wrong_time_constant():
    errors, p = gnss_errors(90.0)
    assert not within(correlation_time(errors, p.rate_hz), 60.0)


def test_a_fix_is_the_antennas_position_and_comes_out_after_its_latency():
    p = replace(GnssParams(), horizontal_sigma_m=0.0, vertical_sigma_m=0.0, white_sigma_m=0.0,
                velocity_sigma_mps=0.0)
    fix = Gnss(p, rng(), 31.0, 121.0).sample(still_truth(t_s=2.0, altitude_origin_m=1000.0, psi=math.pi / 2))
    assert fix.altitude_m == pytest.approx(1000.0 - p.position_frd_m[2], abs=1e-6)      # antenna on top
    assert fix.ready_s == pytest.approx(2.0 + p.latency_s) and fix.fix_type == 3


# --- the barometer ---------------------------------------------------------------------------------------
def baro_readings(altitude_m, params=BaroParams(), n=4000):
    b = Baro(params, rng(7))
    truth = still_truth(altitude_origin_m=altitude_m + params.position_frd_m[2])  # the barometer at altitude_m
    return np.array([b.sample(truth).pressure_pa for _ in range(n)])


def reads_isa(readings, altitude_m, params=BaroParams()):
    """The mean within 4 sigma of the ISA (the drift's sigma: it is shared by every reading of a short run)."""
    return abs(float(np.mean(readings)) - isa(altitude_m).pressure_pa) <= 4.0 * math.hypot(
        params.drift_sigma_pa, params.noise_sigma_pa / math.sqrt(len(readings)))


@pytest.mark.parametrize("altitude_m", [0.0, 20_000.0])
def test_a_still_barometer_reads_the_isa_pressure_within_its_noise(altitude_m):
    readings = baro_readings(altitude_m)
    assert reads_isa(readings, altitude_m)
    # the white part from successive differences (the drift hardly moves from one sample to the next)
    assert within(float(np.std(np.diff(readings))) / math.sqrt(2.0), BaroParams().noise_sigma_pa)


def test_the_barometer_check_fails_with_an_offset():
    assert not reads_isa(baro_readings(0.0) + 40.0, 0.0)           # 40 Pa: about 3.3 m at sea level
    assert not reads_isa(baro_readings(20_000.0), 20_060.0)           # 60 m off at 20 km: 52 Pa


@pytest.mark.parametrize("altitude_m", [-4000.0, 0.0, 11_000.0, 20_000.0, 32_000.0, 47_000.0, 60_000.0])
def test_the_closed_form_atmosphere_is_ambiances(altitude_m):
    t, p = isa_temperature_pressure(altitude_m)
    ref = isa(altitude_m)
    assert t == pytest.approx(ref.temperature_k, abs=1e-6) and p == pytest.approx(ref.pressure_pa, rel=1e-5)
    assert isa_temperature_pressure(altitude_m + 10.0)[1] != pytest.approx(ref.pressure_pa, rel=1e-5)


# --- the magnetometer ------------------------------------------------------------------------------------
def test_the_dipole_field_has_the_inclination_of_its_latitude():
    b = dipole_field_ned_t(45.0)
    assert math.degrees(math.atan2(b[2], b[0])) == pytest.approx(math.degrees(math.atan(2.0)), abs=1e-9)
    assert dipole_field_ned_t(0.0)[2] == pytest.approx(0.0, abs=1e-15)


def heading_error_deg(field_frd, psi_deg):
    heading = math.degrees(math.atan2(-field_frd[1], field_frd[0]))
    return abs((heading - psi_deg + 180.0) % 360.0 - 180.0)


@pytest.mark.parametrize("psi_deg", [0.0, 90.0, 200.0])
def test_the_magnetometer_gives_the_heading(psi_deg):
    p = replace(MagParams(), hard_iron_frd_t=(0.0, 0.0, 0.0))
    m = Mag(p, rng(), 31.0, 0.0)
    r = m.sample(still_truth(psi=math.radians(psi_deg)))
    assert heading_error_deg(r.field_frd_t, psi_deg) < 2.0
    biased = Mag(replace(p, hard_iron_frd_t=(1.5e-5, 1.5e-5, 0.0)), rng(), 31.0, 0.0).sample(
        still_truth(psi=math.radians(psi_deg)))
    assert heading_error_deg(biased.field_frd_t, psi_deg) > 10.0


# --- the suite: seeds, lock-step, faults, non-finite input -----------------------------------------------
def engine_with_sensors(config=SensorConfig()):
    e = SimEngine(AerostatParams())
    e.attach_sensors(SensorSuite(config, e.params.altitude_m, e.params.gravity_mps2))
    return e


def run(e, steps, chunk):
    out = []
    for _ in range(steps // chunk):
        e.step(chunk)
        out += e.sensors.take_ready(e.t_s)
    return out


def flat(readings):
    """Each sensor's readings as (stamp, every number), by sensor."""
    out = {}
    for n, r in readings:
        out.setdefault(n, []).append(tuple(np.concatenate([np.atleast_1d(getattr(r, f)) for f in r.__dataclass_fields__
                                                           if isinstance(getattr(r, f), (float, np.ndarray))])))
    return out


def test_readings_repeat_bit_for_bit_whatever_the_chunks_and_differ_with_the_seed():
    a = flat(run(engine_with_sensors(), 400, 4))
    b = flat(run(engine_with_sensors(), 400, 100))
    assert a == b and len(a["imu"]) == 101            # 0 .. 2 s at 50 Hz
    c = flat(run(engine_with_sensors(SensorConfig(seed=1)), 400, 4))
    assert {n: len(v) for n, v in c.items()} == {n: len(v) for n, v in a.items()}
    assert all(c[n] != a[n] for n in SENSORS)


def test_each_sensor_samples_at_its_rate_on_sim_time():
    readings = run(engine_with_sensors(), 2000, 4)                 # 10 s
    for name in SENSORS:
        stamps = [r.t_s for n, r in readings if n == name]
        rate = getattr(SensorConfig(), name).rate_hz
        assert np.allclose(np.diff(stamps), 1.0 / rate), name
    assert len([1 for n, _ in readings if n == "gnss"]) == 50     # 0.0 .. 9.8 s: the last is still in its latency


def test_a_sensor_switched_off_stops_and_the_others_go_on():
    e = engine_with_sensors()
    run(e, 200, 4)
    t_off = e.t_s
    e.sensors.configure(replace(e.sensors.config, enabled=("imu",)), e.t_s)
    later = run(e, 200, 4)
    assert {n for n, r in later if r.t_s > t_off} == {"imu"}


def test_with_every_sensor_off_the_engine_steps_on_in_one_chunk():
    e = engine_with_sensors(SensorConfig(enabled=()))
    assert e.step(1000) == 1000 and e.sensors.take_ready(e.t_s) == []


def test_a_dropout_withholds_and_counts_then_ends():
    e = engine_with_sensors()
    e.sensors.inject(SensorFault.make("gnss", "dropout", 0.0, 2.0))
    readings = run(e, 1000, 4)                                   # 5 s
    stamps = [r.t_s for n, r in readings if n == "gnss"]
    assert stamps and min(stamps) >= 2.0
    c = e.sensors.counters("gnss")
    assert c.dropped == 10 and c.faults == 1


def test_stuck_bias_and_jump_faults():
    e = engine_with_sensors()
    run(e, 200, 4)
    e.sensors.inject(SensorFault.make("baro", "stuck", e.t_s))
    e.sensors.inject(SensorFault.make("imu", "bias", e.t_s, 0.0, (0.0, 0.0, 5.0, 0.0, 0.0, 0.0)))
    e.sensors.inject(SensorFault.make("gnss", "jump", e.t_s, 0.0, (50.0, 0.0, 0.0)))
    readings = run(e, 400, 4)
    baro = {r.pressure_pa for n, r in readings if n == "baro"}
    assert len(baro) == 1
    accel_z = [r.accel_frd_mps2[2] for n, r in readings if n == "imu"]
    assert np.mean(accel_z) == pytest.approx(-G0 + 5.0, abs=0.05)
    north = [r.position_ned_m[0] for n, r in readings if n == "gnss" and r.t_s >= 1.1]
    assert np.mean(north) > 40.0


@pytest.mark.parametrize("bad", [
    dict(sensor="gps", kind="dropout"), dict(sensor="gnss", kind="bias"), dict(sensor="imu", kind="melt"),
    dict(sensor="imu", kind="bias", offset=(math.nan,) * 6), dict(sensor="imu", kind="bias", offset=(1.0,) * 3),
    dict(sensor="mag", kind="bias", offset=(1.0, 0.0, 0.0)), dict(sensor="baro", kind="dropout", duration_s=-1.0),
    dict(sensor="baro", kind="dropout", duration_s=math.inf), dict(sensor="baro", kind="dropout", duration_s=math.nan),
])
def test_a_fault_that_cannot_be_is_refused_by_name(bad):
    with pytest.raises(FaultRejected):
        SensorFault.make(start_s=0.0, **bad)


def test_a_non_finite_state_publishes_nothing_and_is_counted():
    suite = SensorSuite(SensorConfig(), 0.0, G0)
    suite.sample(0.0, np.full(STATE_SIZE, math.nan), lambda: np.full(STATE_SIZE, math.nan))
    assert suite.take_ready(10.0) == []
    assert all(suite.counters(n).invalid == 1 for n in SENSORS)
    suite.sample(0.2, make_state(), lambda: np.zeros(STATE_SIZE))           # and a good state is read again
    assert {n for n, _ in suite.take_ready(10.0)} == set(SENSORS)


def test_an_altitude_outside_the_atmosphere_is_withheld():
    suite = SensorSuite(with_sensor(SensorConfig(), "baro", rate_hz=10.0), 1.0e6, G0)
    suite.sample(0.0, make_state(), lambda: np.zeros(STATE_SIZE))
    assert "baro" not in {n for n, _ in suite.take_ready(1.0)} and suite.counters("baro").invalid == 1


PERFECT_IMU = replace(ImuParams(), position_frd_m=(0.0, 0.0, 0.0), gyro_noise_density_radps_rthz=0.0,
                      accel_noise_density_mps2_rthz=0.0, gyro_bias_instability_radps=0.0,
                      accel_bias_instability_mps2=0.0, gyro_random_walk_radps2_rthz=0.0,
                      accel_random_walk_mps3_rthz=0.0)


def turbulent_flight(seconds=20.0):
    """A drifting vehicle in light turbulence with a perfect IMU at the hull centre: its readings and the truth's
    earth-frame velocity, at the IMU's 200 Hz."""
    from aerostat_ros.model.dynamics import rotation_body_to_earth
    from aerostat_ros.model.state import PHI, THETA
    from aerostat_ros.model.wind import WindConfig

    e = SimEngine(AerostatParams(), 200.0, wind=WindConfig(mean_ned_mps=(0.0, -1.5, 0.0), turbulence="light",
                                                           seed=1))
    e.attach_sensors(SensorSuite(SensorConfig(imu=replace(PERFECT_IMU, rate_hz=200.0), enabled=("imu",)),
                                 e.params.altitude_m, e.params.gravity_mps2))
    accel, velocity, still_wind = [], [], []
    for _ in range(int(seconds * 200)):
        e.step(1)
        R = rotation_body_to_earth(e.x[PHI], e.x[THETA], e.x[PSI])
        _, r = e.sensors.take_ready(e.t_s)[-1]            # the sample at this instant
        accel.append(R @ r.accel_frd_mps2 + np.array([0.0, 0.0, e.params.gravity_mps2]))
        velocity.append(R @ e.x[VELOCITY])
        x_dot = e.model.derivative(e.x, e.wrench, e.t_s)        # the model's own wind: held, not accelerating
        still_wind.append(R @ (x_dot[VELOCITY] + np.cross(e.x[RATES], e.x[VELOCITY])))
    return np.array(accel), np.gradient(np.array(velocity), 1.0 / 200.0, axis=0), np.array(still_wind)


def test_in_turbulence_the_imu_reads_the_acceleration_the_vehicle_has():
    accel, numeric, _ = turbulent_flight()
    err = np.sqrt(np.mean((accel - numeric)[5:-5] ** 2, axis=0))
    assert (np.sqrt(np.mean(numeric ** 2, axis=0)) > 0.05).any()      # the turbulence does shake it
    assert (err < 0.01).all(), err


def test_without_the_winds_acceleration_the_same_check_fails():
    _, numeric, still_wind = turbulent_flight()
    err = np.sqrt(np.mean((still_wind - numeric)[5:-5] ** 2, axis=0))
    assert (err > 0.03).any(), err
