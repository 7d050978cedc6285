"""A SensorConfig from the sim's sensor parameters (aerostat_ros/parameters/sensors.py): names mapped to each
model's figures, mounts and offsets from base_link (FLU) to the body frame (FRD)."""

from __future__ import annotations

from dataclasses import replace

from aerostat_ros.frames import enu_to_ned, flu_to_frd

from .suite import SENSORS, SensorConfig


def _frd(values) -> tuple:
    return tuple(float(v) for v in flu_to_frd(values))


def config_from_parameters(values: dict, seed_offset: int = 0) -> SensorConfig:
    """The configuration of a vehicle (vehicle k of a fleet: seed_offset k) from parameter values by name."""
    v = values
    c = SensorConfig()
    imu = replace(c.imu, rate_hz=v["imu_rate_hz"], position_frd_m=_frd(v["imu_position_m"]),
                  gyro_noise_density_radps_rthz=v["imu_gyro_noise_density"],
                  accel_noise_density_mps2_rthz=v["imu_accel_noise_density"],
                  gyro_bias_instability_radps=v["imu_gyro_bias_instability"],
                  accel_bias_instability_mps2=v["imu_accel_bias_instability"],
                  bias_correlation_time_s=v["imu_bias_correlation_time_s"],
                  gyro_random_walk_radps2_rthz=v["imu_gyro_random_walk"],
                  accel_random_walk_mps3_rthz=v["imu_accel_random_walk"],
                  gyro_range_radps=v["imu_gyro_range"], accel_range_mps2=v["imu_accel_range"],
                  scale_error=tuple(v["imu_scale_error"]), misalignment_rad=_frd(v["imu_misalignment_rad"]))
    gnss = replace(c.gnss, rate_hz=v["gnss_rate_hz"], latency_s=v["gnss_latency_s"],
                   position_frd_m=_frd(v["gnss_position_m"]), horizontal_sigma_m=v["gnss_horizontal_sigma_m"],
                   vertical_sigma_m=v["gnss_vertical_sigma_m"], correlation_time_s=v["gnss_correlation_time_s"],
                   white_sigma_m=v["gnss_white_sigma_m"], velocity_sigma_mps=v["gnss_velocity_sigma_mps"],
                   satellites=v["gnss_satellites"], hdop=v["gnss_hdop"], vdop=v["gnss_vdop"])
    baro = replace(c.baro, rate_hz=v["baro_rate_hz"], position_frd_m=_frd(v["baro_position_m"]),
                   noise_sigma_pa=v["baro_noise_sigma_pa"], drift_sigma_pa=v["baro_drift_sigma_pa"],
                   drift_correlation_time_s=v["baro_drift_correlation_time_s"],
                   temperature_sigma_k=v["baro_temperature_sigma_k"])
    mag = replace(c.mag, rate_hz=v["mag_rate_hz"], noise_sigma_t=v["mag_noise_sigma_t"],
                  hard_iron_frd_t=_frd(v["mag_hard_iron_t"]), declination_deg=v["mag_declination_deg"])
    enabled = tuple(name for name in SENSORS if v[f"{name}_enabled"])
    return SensorConfig(imu, gnss, baro, mag, enabled, v["home_lat_deg"], v["home_lon_deg"],
                        v["sensor_seed"] + seed_offset)


def offset_frd(sensor: str, offset_flu) -> tuple:
    """A fault's offset, given as its parameter says (FLU, ENU for the GNSS), in the model's frames (FRD, NED)."""
    o = [float(x) for x in offset_flu]
    if sensor == "imu":
        return _frd(o[:3]) + _frd(o[3:])
    if sensor == "mag":
        return _frd(o)
    if sensor == "gnss":
        return tuple(float(x) for x in enu_to_ned(o))
    return tuple(o)
