"""The sim's sensor parameters in one table (docs/sensors.md), as control/params.py holds the controller's: which
sensors are on, their rates and error figures (each part's datasheet, or the assumption it is), where they are
mounted, and the faults to inject.  ImuParams, GnssParams, BaroParams and MagParams take their defaults from here
(``from_param``: mounts given in base_link, FLU, as /tf_static shows them, are kept in the body frame, FRD); the
sim node declares this table (parameters/sensors.py), and the estimator's figures for the sensors are these
(estimation/params.py).  All but home (parameters/common.py, shared with the estimator, the bridge and the
viewer, and set at start only) may be set while the sim runs, and act on every vehicle of a fleet."""

import math

from aerostat_ros.frames import flu_to_frd
from aerostat_ros.model.atmosphere import G0
from aerostat_ros.param import Param
from aerostat_ros.parameters.common import HOME

_DEG = math.pi / 180.0


def frd(flu) -> tuple:
    """A mount or a vector given in base_link (FLU) as the sensors keep it, in the body frame (FRD)."""
    return tuple(float(v) + 0.0 for v in flu_to_frd(flu))        # + 0.0: no -0.0 where FLU had 0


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
    # IMU: ICM-42688-P (DS-000347: gyro 2.8 mdps/sqrt(Hz), accelerometer 70 ug/sqrt(Hz)); bias instability, random
    # walk and correlation time are assumptions typical of a consumer MEMS part's Allan deviation (docs/sensors.md)
    Param("imu_enabled", True, "publish imu/data"),
    Param("imu_rate_hz", 50.0, "IMU sample rate (sim time; at most physics_rate_hz)",
          unit="Hz", low=1.0, high=1000.0),
    Param("imu_position_m", [0.3, 0.0, -2.5], "IMU mount in base_link (FLU)", unit="m",
          low=-1000.0, high=1000.0),
    Param("imu_gyro_noise_density", 2.8e-3 * _DEG, "gyro white noise density",
          unit="rad/s/sqrt(Hz)", low=0.0, high=1.0),
    Param("imu_accel_noise_density", 70e-6 * G0, "accelerometer white noise density",
          unit="m/s^2/sqrt(Hz)", low=0.0, high=10.0),
    Param("imu_gyro_bias_instability", 5.0 * _DEG / 3600.0, "gyro bias instability",
          unit="rad/s", low=0.0, high=1.0),
    Param("imu_accel_bias_instability", 40e-6 * G0, "accelerometer bias instability",
          unit="m/s^2", low=0.0, high=10.0),
    Param("imu_bias_correlation_time_s", 300.0, "correlation time of the bias "
          "instability", unit="s", low=0.1, high=1.0e5),
    Param("imu_gyro_random_walk", 2e-6, "gyro bias random walk",
          unit="rad/s^2/sqrt(Hz)", low=0.0, high=1.0),
    Param("imu_accel_random_walk", 1e-5, "accelerometer bias random walk",
          unit="m/s^3/sqrt(Hz)", low=0.0, high=10.0),
    Param("imu_gyro_range", 2000.0 * _DEG, "gyro saturation", unit="rad/s", low=0.1, high=100.0),
    Param("imu_accel_range", 16.0 * G0, "accelerometer saturation", unit="m/s^2", low=1.0,
          high=2000.0),
    Param("imu_scale_error", [0.0, 0.0, 0.0], "scale error per axis (fraction)", low=-0.5, high=0.5),
    Param("imu_misalignment_rad", [0.0, 0.0, 0.0], "small rotation of the sensor axes (x, y, z)", unit="rad",
          low=-0.2, high=0.2),
    # GNSS: u-blox NEO-M9N (2.0 m CEP horizontal: sigma 1.7 m per axis; 0.05 m/s; up to 25 Hz); the correlation
    # time, latency and vertical sigma are assumptions
    Param("gnss_enabled", True, "publish gnss/fix and gnss/velocity"),
    Param("gnss_rate_hz", 5.0, "GNSS fix rate (sim time)", unit="Hz", low=0.1, high=25.0),
    Param("gnss_latency_s", 0.1, "a fix goes out this long after the instant it is for",
          unit="s", low=0.0, high=2.0),
    Param("gnss_position_m", [0.0, 0.0, 3.0], "antenna in base_link (FLU)", unit="m",
          low=-1000.0, high=1000.0),
    Param("gnss_horizontal_sigma_m", 1.6, "horizontal error (Gauss-Markov), per axis",
          unit="m", low=0.0, high=1000.0),
    Param("gnss_vertical_sigma_m", 3.0, "vertical error (Gauss-Markov)", unit="m",
          low=0.0, high=1000.0),
    Param("gnss_correlation_time_s", 60.0, "correlation time of the position error",
          unit="s", low=0.1, high=1.0e5),
    Param("gnss_white_sigma_m", 0.3, "white position noise on top, per axis", unit="m",
          low=0.0, high=100.0),
    Param("gnss_velocity_sigma_mps", 0.05, "velocity noise, per axis", unit="m/s",
          low=0.0, high=100.0),
    Param("gnss_satellites", 20, "satellites used", low=0, high=64),
    Param("gnss_hdop", 0.9, "horizontal dilution of precision reported", low=0.1, high=99.0),
    Param("gnss_vdop", 1.4, "vertical dilution of precision reported", low=0.1, high=99.0),
    # barometer: MS5611 (0.012 mbar = 1.2 Pa resolution at OSR 4096)
    Param("baro_enabled", True, "publish baro/pressure and baro/temperature"),
    Param("baro_rate_hz", 10.0, "barometer rate (sim time)", unit="Hz", low=0.1, high=200.0),
    Param("baro_position_m", [0.3, 0.0, -2.5], "barometer in base_link (FLU)", unit="m",
          low=-1000.0, high=1000.0),
    Param("baro_noise_sigma_pa", 1.2, "pressure white noise", unit="Pa", low=0.0, high=1000.0),
    Param("baro_drift_sigma_pa", 5.0, "slow pressure drift (Gauss-Markov)", unit="Pa",
          low=0.0, high=1000.0),
    Param("baro_drift_correlation_time_s", 600.0, "correlation time of the drift",
          unit="s", low=0.1, high=1.0e5),
    Param("baro_temperature_sigma_k", 0.1, "temperature noise", unit="K", low=0.0,
          high=100.0),
    # magnetometer: LIS3MDL (3.2 mgauss = 0.32 uT RMS noise)
    Param("mag_enabled", True, "publish mag/field"),
    Param("mag_rate_hz", 10.0, "magnetometer rate (sim time)", unit="Hz", low=0.1, high=200.0),
    Param("mag_noise_sigma_t", 3.2e-7, "field white noise, per axis", unit="T", low=0.0, high=1e-4),
    Param("mag_hard_iron_t", [2e-06, 1e-06, -3e-06], "hard-iron offset in base_link (FLU)", unit="T",
          low=-1e-3, high=1e-3),
    Param("mag_declination_deg", 0.0, "declination of the Earth field at home", unit="deg",
          low=-180.0, high=180.0),
) + (_fault("imu", ("dropout", "stuck", "bias"), 6, "accel x y z (m/s^2) then gyro x y z (rad/s), FLU", 1000.0)
     + _fault("gnss", ("dropout", "stuck", "jump"), 3, "position east north up (m)", 1.0e5)
     + _fault("baro", ("dropout", "stuck", "bias"), 1, "pressure (Pa)", 1.0e5)
     + _fault("mag", ("dropout", "stuck", "bias"), 3, "field x y z (T), FLU", 1.0e-3))

NAMES = tuple(p.name for p in PARAMS)
FAULTS = tuple(p.name for p in PARAMS if p.name.endswith("_fault"))
