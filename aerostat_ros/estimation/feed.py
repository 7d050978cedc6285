"""The sensor suite's readings (aerostat_ros.sensors) into the navigation filter: which update each sensor makes.
The one routing rule the estimator node, the closed loop and the tests share."""

from __future__ import annotations

from .ekf import NavFilter


def feed(nav: NavFilter, sensor: str, reading):
    """Predict on an IMU sample, update on the others; what the update returned (an Innovation, or None)."""
    if sensor == "imu":
        return nav.predict(reading.t_s, reading.accel_frd_mps2, reading.gyro_frd_radps)
    if sensor == "gnss":
        return nav.update_gnss(reading.position_ned_m, reading.velocity_ned_mps,
                               (reading.horizontal_sigma_m, reading.horizontal_sigma_m, reading.vertical_sigma_m),
                               reading.velocity_sigma_mps)
    if sensor == "baro":
        return nav.update_pressure(reading.pressure_pa)
    if sensor == "mag":
        return nav.update_heading(reading.field_frd_t)
    raise ValueError(f"unknown sensor {sensor!r}")
