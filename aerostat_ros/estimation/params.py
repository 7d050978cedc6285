"""The estimator's parameters in one table (docs/estimation.md): the filter's noise model, gate and mounts, the
estimator's horizon and limits.  ``FilterConfig`` (ekf.py) and ``EstimatorConfig`` (estimator.py) take their
defaults from here.  Where the filter models a sensor, its default is that sensor's figure in the sim's table
(sensors/params.py), so the stack's filter matches its sensors out of the box; the bias walks, the heading's noise,
the gate, the horizon and the limits are the filter's own.  The aerostat_estimator node declares this table
(parameters/estimator.py): the limits and the gate may be changed while it runs, the rest is read at start."""

from aerostat_ros.param import Param, by_name
from aerostat_ros.sensors.params import PARAMS as SENSOR_PARAMS

S = by_name(SENSOR_PARAMS)

PARAMS = (
    Param("mag_declination_deg", S["mag_declination_deg"].default, "declination of the Earth field at home",
          unit="deg", low=-180.0, high=180.0, read_only=True),
    Param("mag_offsets_t", S["mag_hard_iron_t"].default, "the magnetometer's hard iron as calibrated, taken off "
          "each reading (FLU; the sim's mag_hard_iron_t by default)", unit="T", low=-1e-3, high=1e-3, read_only=True),
    Param("imu_position_m", S["imu_position_m"].default, "IMU mount in base_link (FLU)", unit="m", low=-1000.0,
          high=1000.0, read_only=True),
    Param("gnss_position_m", S["gnss_position_m"].default, "GNSS antenna in base_link (FLU)", unit="m",
          low=-1000.0, high=1000.0, read_only=True),
    Param("baro_position_m", S["baro_position_m"].default, "barometer in base_link (FLU)", unit="m", low=-1000.0,
          high=1000.0, read_only=True),
    Param("gyro_noise_density", S["imu_gyro_noise_density"].default, "gyro white noise the filter assumes",
          unit="rad/s/sqrt(Hz)", low=1e-9, high=1.0, read_only=True),
    Param("accel_noise_density", S["imu_accel_noise_density"].default, "accelerometer white noise the filter assumes",
          unit="m/s^2/sqrt(Hz)", low=1e-9, high=10.0, read_only=True),
    Param("gyro_bias_walk", 5e-6, "how fast the filter lets the gyro bias move",
          unit="rad/s^2/sqrt(Hz)", low=1e-12, high=1.0, read_only=True),
    Param("accel_bias_walk", 5e-5, "how fast the filter lets the accelerometer bias move",
          unit="m/s^3/sqrt(Hz)", low=1e-12, high=10.0, read_only=True),
    Param("gnss_error_sigma_m", [S["gnss_horizontal_sigma_m"].default] * 2 + [S["gnss_vertical_sigma_m"].default],
          "the receiver's slowly varying error (north, east, down), a Gauss-Markov state", unit="m", low=1e-3,
          high=1000.0, read_only=True),
    Param("gnss_error_time_s", S["gnss_correlation_time_s"].default, "its correlation time", unit="s", low=0.1,
          high=1e6, read_only=True),
    Param("baro_noise_sigma_pa", S["baro_noise_sigma_pa"].default, "barometer white noise", unit="Pa", low=1e-3,
          high=1e4, read_only=True),
    Param("heading_sigma_deg", 3.0, "the magnetometer heading's noise the filter assumes", unit="deg",
          low=0.01, high=180.0, read_only=True),
    Param("imu_rate_hz", S["imu_rate_hz"].default, "the IMU's sample rate (the rates' covariance; gaps are counted "
          "against it)", unit="Hz", low=1.0, high=1000.0, read_only=True),
    Param("imu_accel_range_mps2", S["imu_accel_range"].default, "the accelerometer's range: a sample beyond it is "
          "refused (no part reads past its saturation)", unit="m/s^2", low=1.0, high=2000.0, read_only=True),
    Param("imu_gyro_range_radps", S["imu_gyro_range"].default, "the gyro's range: a sample beyond it is refused",
          unit="rad/s", low=0.1, high=100.0, read_only=True),
    Param("innovation_gate", 25.0, "an update is refused when its normalised innovation squared exceeds this "
          "(25: 5 sigma on one axis)", low=1.0, high=1e6),
    Param("fusion_delay_s", 0.15, "the fusion horizon lags the newest IMU sample by this: at least "
          "the GNSS latency and one publishing period", unit="s", low=0.001, high=2.0, read_only=True),
    Param("max_future_s", 0.5, "a reading stamped further ahead of the node clock is refused (a sensor "
          "stamps what it has sampled; the clock may trail its readings by the messages in flight)",
          unit="s", low=0.001, high=60.0),
    Param("gnss_timeout_s", 1.0, "no fix fused for this long: coasting", unit="s",
          low=0.01, high=600.0),
    Param("gnss_glitch_reset_s", 10.0, "fixes refused at the gate for this long: the position "
          "and velocity are reset to the fix (a jump the filter would otherwise refuse for ever)", unit="s",
          low=0.1, high=3600.0),
    Param("gnss_consistent_reset_fixes", 3, "fixes refused at the gate in a row, each consistent with the one "
          "before it (their step matches their velocities) since the last fix fused: the IMU, not the GNSS, is "
          "wrong, and the position and velocity are reset to the fix at once (0: only gnss_glitch_reset_s)",
          low=0, high=1000),
    Param("horizontal_sigma_limit_m", 5.0, "beyond this horizontal sigma the position is "
          "not good enough for position modes (the navigator's EKF failsafe)", unit="m", low=0.01, high=1e6),
    Param("vertical_sigma_limit_m", 5.0, "the same, vertically", unit="m",
          low=0.01, high=1e6),
    Param("velocity_sigma_limit_mps", 1.0, "beyond this the velocity is flagged bad",
          unit="m/s", low=0.001, high=1e4),
)

# the sensors' figures the filter models without a parameter of its own (FilterConfig's defaults)
SENSOR_FIGURES = tuple(S[name] for name in ("gnss_white_sigma_m", "baro_drift_sigma_pa",
                                            "baro_drift_correlation_time_s"))

RUNTIME = ("innovation_gate", "max_future_s", "gnss_timeout_s", "gnss_glitch_reset_s", "gnss_consistent_reset_fixes",
           "horizontal_sigma_limit_m", "vertical_sigma_limit_m", "velocity_sigma_limit_mps")
