"""The sim's sensor parameters (docs/sensors.md): which sensors are on, their rates and error figures, where they
are mounted, and the faults to inject.  All but home (parameters/common.py, shared with the estimator, the
bridge and the viewer, and set at start only) may be set while the sim runs, and act on every vehicle of a fleet.
Mounts are in base_link (FLU), as /tf_static shows them; the defaults and the parts they come from are in
aerostat_ros.sensors."""

from aerostat_ros.frames import frd_to_flu
from aerostat_ros.param import Param
from aerostat_ros.parameters.common import HOME
from aerostat_ros.sensors.baro import BaroParams
from aerostat_ros.sensors.gnss import GnssParams
from aerostat_ros.sensors.imu import ImuParams
from aerostat_ros.sensors.mag import MagParams

_IMU, _GNSS, _BARO, _MAG = ImuParams(), GnssParams(), BaroParams(), MagParams()


def _flu(frd):
    return [float(v) for v in frd_to_flu(frd)]


def _fault(sensor, kinds, offset_size, offset_meaning, bound):
    return (
        Param(f"{sensor}_fault", "", f"inject a fault from now: '' (none: clears it), {', '.join(kinds)}; the "
              f"parameter goes back to '' when the fault ends", choices=("",) + kinds),
        Param(f"{sensor}_fault_duration_s", 0.0, "how long the next fault lasts (0: until cleared)",
              unit="s", low=0.0, high=1.0e6),
        Param(f"{sensor}_fault_offset", [0.0] * offset_size, f"the bias (or jump) of the next fault: "
              f"{offset_meaning}", low=-bound, high=bound),
    )


PARAMS = (
    Param("sensor_seed", 0, "seed of every sensor's noise (vehicle k of a fleet uses seed + k)",
          low=0, high=16777215),
    *HOME,
    # IMU: ICM-42688-P
    Param("imu_enabled", True, "publish imu/data"),
    Param("imu_rate_hz", _IMU.rate_hz, "IMU sample rate (sim time; at most physics_rate_hz)",
          unit="Hz", low=1.0, high=1000.0),
    Param("imu_position_m", _flu(_IMU.position_frd_m), "IMU mount in base_link (FLU)", unit="m",
          low=-1000.0, high=1000.0),
    Param("imu_gyro_noise_density", _IMU.gyro_noise_density_radps_rthz, "gyro white noise density",
          unit="rad/s/sqrt(Hz)", low=0.0, high=1.0),
    Param("imu_accel_noise_density", _IMU.accel_noise_density_mps2_rthz, "accelerometer white noise density",
          unit="m/s^2/sqrt(Hz)", low=0.0, high=10.0),
    Param("imu_gyro_bias_instability", _IMU.gyro_bias_instability_radps, "gyro bias instability",
          unit="rad/s", low=0.0, high=1.0),
    Param("imu_accel_bias_instability", _IMU.accel_bias_instability_mps2, "accelerometer bias instability",
          unit="m/s^2", low=0.0, high=10.0),
    Param("imu_bias_correlation_time_s", _IMU.bias_correlation_time_s, "correlation time of the bias "
          "instability", unit="s", low=0.1, high=1.0e5),
    Param("imu_gyro_random_walk", _IMU.gyro_random_walk_radps2_rthz, "gyro bias random walk",
          unit="rad/s^2/sqrt(Hz)", low=0.0, high=1.0),
    Param("imu_accel_random_walk", _IMU.accel_random_walk_mps3_rthz, "accelerometer bias random walk",
          unit="m/s^3/sqrt(Hz)", low=0.0, high=10.0),
    Param("imu_gyro_range", _IMU.gyro_range_radps, "gyro saturation", unit="rad/s", low=0.1, high=100.0),
    Param("imu_accel_range", _IMU.accel_range_mps2, "accelerometer saturation", unit="m/s^2", low=1.0,
          high=2000.0),
    Param("imu_scale_error", [0.0, 0.0, 0.0], "scale error per axis (fraction)", low=-0.5, high=0.5),
    Param("imu_misalignment_rad", [0.0, 0.0, 0.0], "small rotation of the sensor axes (x, y, z)", unit="rad",
          low=-0.2, high=0.2),
    # GNSS: u-blox NEO-M9N
    Param("gnss_enabled", True, "publish gnss/fix and gnss/velocity"),
    Param("gnss_rate_hz", _GNSS.rate_hz, "GNSS fix rate (sim time)", unit="Hz", low=0.1, high=25.0),
    Param("gnss_latency_s", _GNSS.latency_s, "a fix goes out this long after the instant it is for",
          unit="s", low=0.0, high=2.0),
    Param("gnss_position_m", _flu(_GNSS.position_frd_m), "antenna in base_link (FLU)", unit="m",
          low=-1000.0, high=1000.0),
    Param("gnss_horizontal_sigma_m", _GNSS.horizontal_sigma_m, "horizontal error (Gauss-Markov), per axis",
          unit="m", low=0.0, high=1000.0),
    Param("gnss_vertical_sigma_m", _GNSS.vertical_sigma_m, "vertical error (Gauss-Markov)", unit="m",
          low=0.0, high=1000.0),
    Param("gnss_correlation_time_s", _GNSS.correlation_time_s, "correlation time of the position error",
          unit="s", low=0.1, high=1.0e5),
    Param("gnss_white_sigma_m", _GNSS.white_sigma_m, "white position noise on top, per axis", unit="m",
          low=0.0, high=100.0),
    Param("gnss_velocity_sigma_mps", _GNSS.velocity_sigma_mps, "velocity noise, per axis", unit="m/s",
          low=0.0, high=100.0),
    Param("gnss_satellites", _GNSS.satellites, "satellites used", low=0, high=64),
    Param("gnss_hdop", _GNSS.hdop, "horizontal dilution of precision reported", low=0.1, high=99.0),
    Param("gnss_vdop", _GNSS.vdop, "vertical dilution of precision reported", low=0.1, high=99.0),
    # barometer: MS5611
    Param("baro_enabled", True, "publish baro/pressure and baro/temperature"),
    Param("baro_rate_hz", _BARO.rate_hz, "barometer rate (sim time)", unit="Hz", low=0.1, high=200.0),
    Param("baro_position_m", _flu(_BARO.position_frd_m), "barometer in base_link (FLU)", unit="m",
          low=-1000.0, high=1000.0),
    Param("baro_noise_sigma_pa", _BARO.noise_sigma_pa, "pressure white noise", unit="Pa", low=0.0, high=1000.0),
    Param("baro_drift_sigma_pa", _BARO.drift_sigma_pa, "slow pressure drift (Gauss-Markov)", unit="Pa",
          low=0.0, high=1000.0),
    Param("baro_drift_correlation_time_s", _BARO.drift_correlation_time_s, "correlation time of the drift",
          unit="s", low=0.1, high=1.0e5),
    Param("baro_temperature_sigma_k", _BARO.temperature_sigma_k, "temperature noise", unit="K", low=0.0,
          high=100.0),
    # magnetometer: LIS3MDL
    Param("mag_enabled", True, "publish mag/field"),
    Param("mag_rate_hz", _MAG.rate_hz, "magnetometer rate (sim time)", unit="Hz", low=0.1, high=200.0),
    Param("mag_noise_sigma_t", _MAG.noise_sigma_t, "field white noise, per axis", unit="T", low=0.0, high=1e-4),
    Param("mag_hard_iron_t", _flu(_MAG.hard_iron_frd_t), "hard-iron offset in base_link (FLU)", unit="T",
          low=-1e-3, high=1e-3),
    Param("mag_declination_deg", _MAG.declination_deg, "declination of the Earth field at home", unit="deg",
          low=-180.0, high=180.0),
) + (_fault("imu", ("dropout", "stuck", "bias"), 6, "accel x y z (m/s^2) then gyro x y z (rad/s), FLU", 1000.0)
     + _fault("gnss", ("dropout", "stuck", "jump"), 3, "position east north up (m)", 1.0e5)
     + _fault("baro", ("dropout", "stuck", "bias"), 1, "pressure (Pa)", 1.0e5)
     + _fault("mag", ("dropout", "stuck", "bias"), 3, "field x y z (T), FLU", 1.0e-3))

NAMES = tuple(p.name for p in PARAMS)
FAULTS = tuple(p.name for p in PARAMS if p.name.endswith("_fault"))
