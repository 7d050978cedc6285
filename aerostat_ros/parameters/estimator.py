"""The aerostat_estimator node's parameters (docs/estimation.md): the filter's noise model, gate and mounts, the
estimator's horizon and limits, where home is, and the frame it publishes.  The noise and mount defaults are the
simulated sensors' (parameters/sensors.py), so the stack's filter matches its sensors out of the box; the limits
and the gate may be changed while it runs, the rest is read at start."""

from aerostat_ros.estimation.ekf import FilterConfig
from aerostat_ros.estimation.estimator import EstimatorConfig
from aerostat_ros.frames import frd_to_flu
from aerostat_ros.param import Param

from .common import FRAME, HOME, MODEL

_F, _E = FilterConfig(), EstimatorConfig()


def _flu(frd):
    return [float(v) for v in frd_to_flu(frd)]


PARAMS = (
    *HOME,
    Param("mag_declination_deg", _F.declination_deg, "declination of the Earth field at home", unit="deg",
          low=-180.0, high=180.0, read_only=True),
    Param("mag_offsets_t", _flu(_F.mag_offsets_frd_t), "the magnetometer's hard iron as calibrated, taken off "
          "each reading (FLU; the sim's mag_hard_iron_t by default)", unit="T", low=-1e-3, high=1e-3, read_only=True),
    Param("imu_position_m", _flu(_F.imu_frd_m), "IMU mount in base_link (FLU)", unit="m", low=-1000.0, high=1000.0,
          read_only=True),
    Param("gnss_position_m", _flu(_F.gnss_antenna_frd_m), "GNSS antenna in base_link (FLU)", unit="m",
          low=-1000.0, high=1000.0, read_only=True),
    Param("baro_position_m", _flu(_F.baro_frd_m), "barometer in base_link (FLU)", unit="m", low=-1000.0,
          high=1000.0, read_only=True),
    Param("gyro_noise_density", _F.gyro_noise_density, "gyro white noise the filter assumes",
          unit="rad/s/sqrt(Hz)", low=1e-9, high=1.0, read_only=True),
    Param("accel_noise_density", _F.accel_noise_density, "accelerometer white noise the filter assumes",
          unit="m/s^2/sqrt(Hz)", low=1e-9, high=10.0, read_only=True),
    Param("gyro_bias_walk", _F.gyro_bias_walk, "how fast the filter lets the gyro bias move",
          unit="rad/s^2/sqrt(Hz)", low=1e-12, high=1.0, read_only=True),
    Param("accel_bias_walk", _F.accel_bias_walk, "how fast the filter lets the accelerometer bias move",
          unit="m/s^3/sqrt(Hz)", low=1e-12, high=10.0, read_only=True),
    Param("gnss_error_sigma_m", list(_F.gnss_error_sigma_m), "the receiver's slowly varying error (north, east, "
          "down), a Gauss-Markov state", unit="m", low=1e-3, high=1000.0, read_only=True),
    Param("gnss_error_time_s", _F.gnss_error_time_s, "its correlation time", unit="s", low=0.1, high=1e6,
          read_only=True),
    Param("baro_noise_sigma_pa", _F.baro_noise_sigma_pa, "barometer white noise", unit="Pa", low=1e-3,
          high=1e4, read_only=True),
    Param("heading_sigma_deg", 3.0, "the magnetometer heading's noise the filter assumes", unit="deg",
          low=0.01, high=180.0, read_only=True),
    Param("imu_rate_hz", _F.imu_rate_hz, "the IMU's sample rate (the rates' covariance; gaps are counted "
          "against it)", unit="Hz", low=1.0, high=1000.0, read_only=True),
    Param("innovation_gate", _F.gate, "an update is refused when its normalised innovation squared exceeds this "
          "(25: 5 sigma on one axis)", low=1.0, high=1e6),
    Param("fusion_delay_s", _E.fusion_delay_s, "the fusion horizon lags the newest IMU sample by this: at least "
          "the GNSS latency and one publishing period", unit="s", low=0.001, high=2.0, read_only=True),
    Param("max_future_s", _E.max_future_s, "a reading stamped further ahead of the node clock is refused",
          unit="s", low=0.001, high=60.0),
    Param("gnss_timeout_s", _E.gnss_timeout_s, "no fix fused for this long: coasting", unit="s",
          low=0.01, high=600.0),
    Param("gnss_glitch_reset_s", _E.gnss_glitch_reset_s, "fixes refused at the gate for this long: the position "
          "and velocity are reset to the fix (a jump the filter would otherwise refuse for ever)", unit="s",
          low=0.1, high=3600.0),
    Param("horizontal_sigma_limit_m", _E.horizontal_sigma_limit_m, "beyond this horizontal sigma the position is "
          "not good enough for position modes (the navigator's EKF failsafe)", unit="m", low=0.01, high=1e6),
    Param("vertical_sigma_limit_m", _E.vertical_sigma_limit_m, "the same, vertically", unit="m",
          low=0.01, high=1e6),
    Param("velocity_sigma_limit_mps", _E.velocity_sigma_limit_mps, "beyond this the velocity is flagged bad",
          unit="m/s", low=0.001, high=1e4),
    Param("child_frame_id", "base_link_estimate", "the frame the estimate is published as, under odom (/tf and "
          "odom/estimate); base_link on a vehicle with no ground truth publishing it", read_only=True),
    Param("publish_tf", True, "publish odom -> child_frame_id on /tf", read_only=True),
    Param("diagnostics_rate_hz", 2.0, "how often the status goes to /diagnostics (wall clock)", unit="Hz",
          low=0.1, high=100.0, read_only=True),
) + FRAME + MODEL

RUNTIME = ("innovation_gate", "max_future_s", "gnss_timeout_s", "gnss_glitch_reset_s", "horizontal_sigma_limit_m",
           "vertical_sigma_limit_m", "velocity_sigma_limit_mps")
