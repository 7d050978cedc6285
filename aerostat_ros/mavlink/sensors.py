"""The sensors as the MAVLink vehicle sees them (no ROS): their last readings, checked at the edge, their health,
and the messages an autopilot sends from them: GPS_RAW_INT (the noisy fix, eph/epv, satellites), HIGHRES_IMU,
SCALED_PRESSURE, and SYS_STATUS's sensor bits.  A sensor is healthy while its readings are fresh on the vehicle's
clock, are not the same value again and again (stuck), and the sim reports no fault injected into it."""

from __future__ import annotations

import math

from aerostat_ros.validation import checked_vector

from . import mavlink2 as mav
from .telemetry import TelemetryRejected, check_time, float_field, int_field

SENSOR_BITS = {"imu": mav.MAV_SYS_STATUS_SENSOR_3D_GYRO | mav.MAV_SYS_STATUS_SENSOR_3D_ACCEL,
               "mag": mav.MAV_SYS_STATUS_SENSOR_3D_MAG, "baro": mav.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE,
               "gnss": mav.MAV_SYS_STATUS_SENSOR_GPS}
STALE_S = 1.5                  # no reading for this long (the vehicle's clock): unhealthy
STUCK_AFTER = 10               # this many readings in a row exactly alike: stuck (a live sensor's noise never repeats)
# HIGHRES_IMU fields_updated bits
ACCEL_BITS, GYRO_BITS, MAG_BITS, PRESSURE_BIT, TEMPERATURE_BIT = 0x7, 0x38, 0x1C0, 0x200, 0x1000
GAUSS_PER_TESLA = 1.0e4
# bounds at the edge
MAX_ACCEL_MPS2, MAX_GYRO_RADPS, MAX_FIELD_T, MAX_SPEED_MPS = 2000.0, 100.0, 1.0e-3, 300.0
MAX_ALTITUDE_M, MAX_PRESSURE_PA, MAX_ABS_TEMPERATURE_C, MAX_VARIANCE = 1.0e6, 2.0e5, 150.0, 1.0e12


def _vector(name, values, size, bound):
    return checked_vector(name, values, size, bound, TelemetryRejected)


def _scalar(name, value, low, high) -> float:
    v = float(value)
    if not (math.isfinite(v) and low <= v <= high):
        raise TelemetryRejected(f"{name} {v!r} outside [{low:g}, {high:g}]")
    return v


class SensorTelemetry:
    """The last good reading of each sensor, when it came, and how many came alike."""

    def __init__(self, clock):
        self.clock = clock
        self.readings, self.arrived, self.repeats = {}, {}, {}
        self.faults = {}                    # sensor -> the fault the sim reports injected ('' none)
        self.gnss_quality = {"satellites": 0, "hdop": math.nan, "vdop": math.nan}

    def _take(self, name, t_s, values: dict):
        flat = tuple(x for v in values.values() for x in (v if isinstance(v, tuple) else (v,)))
        same = self.readings.get(name, {}).get("values") == flat
        self.repeats[name] = self.repeats.get(name, 0) + 1 if same else 0
        self.readings[name] = {"t_s": t_s, **values, "values": flat}
        self.arrived[name] = self.clock()

    def take_imu(self, t_s, accel_frd_mps2, gyro_frd_radps):
        t = check_time(t_s)
        a = _vector("accelerometer", accel_frd_mps2, 3, MAX_ACCEL_MPS2)
        g = _vector("gyro", gyro_frd_radps, 3, MAX_GYRO_RADPS)
        self._take("imu", t, {"accel": tuple(a.tolist()), "gyro": tuple(g.tolist())})

    def take_gnss(self, t_s, lat_deg, lon_deg, alt_m, position_variance_m2, velocity_ned_mps=None):
        """A fix (and, when it comes with one, the velocity: gnss/velocity arrives as its own message)."""
        t = check_time(t_s)
        values = {"lat": _scalar("latitude", lat_deg, -90.0, 90.0),
                  "lon": _scalar("longitude", lon_deg, -180.0, 180.0),
                  "alt": _scalar("altitude", alt_m, -MAX_ALTITUDE_M, MAX_ALTITUDE_M),
                  "variance": tuple(_scalar("position variance", v, 0.0, MAX_VARIANCE) for v in position_variance_m2)}
        if len(values["variance"]) != 3:
            raise TelemetryRejected(f"position variance has {len(values['variance'])} values, expected 3")
        velocity = self.readings.get("gnss", {}).get("velocity", (0.0, 0.0, 0.0))
        self._take("gnss", t, values)
        self.readings["gnss"]["velocity"] = velocity

    def take_gnss_velocity(self, t_s, velocity_ned_mps, variance_m2ps2):
        check_time(t_s)
        v = _vector("GNSS velocity", velocity_ned_mps, 3, MAX_SPEED_MPS)
        var = _scalar("velocity variance", variance_m2ps2, 0.0, MAX_VARIANCE)
        if "gnss" in self.readings:
            self.readings["gnss"]["velocity"] = tuple(v.tolist())
            self.readings["gnss"]["velocity_variance"] = var

    def take_pressure(self, t_s, pressure_pa):
        t = check_time(t_s)
        self._take("baro", t, {"pressure_pa": _scalar("pressure", pressure_pa, 0.0, MAX_PRESSURE_PA),
                               "temperature_c": self.readings.get("baro", {}).get("temperature_c", math.nan)})

    def take_temperature(self, t_s, temperature_c):
        check_time(t_s)
        c = _scalar("temperature", temperature_c, -MAX_ABS_TEMPERATURE_C, MAX_ABS_TEMPERATURE_C)
        if "baro" in self.readings:
            self.readings["baro"]["temperature_c"] = c

    def take_mag(self, t_s, field_frd_t):
        t = check_time(t_s)
        self._take("mag", t, {"field": tuple(_vector("magnetic field", field_frd_t, 3, MAX_FIELD_T).tolist())})

    def take_status(self, values: dict):
        """The sim's sensor status (its /diagnostics values): the faults injected, the GNSS's satellites and DOPs."""
        for name in SENSOR_BITS:
            self.faults[name] = values.get(f"{name}_fault", "")
        try:
            self.gnss_quality = {"satellites": int(values.get("gnss_satellites", 0)),
                                 "hdop": float(values.get("gnss_hdop", "nan")),
                                 "vdop": float(values.get("gnss_vdop", "nan"))}
        except ValueError:
            raise TelemetryRejected(f"sensor status not numbers: {values}") from None

    # --- health -------------------------------------------------------------------------------------------
    def present(self, name) -> bool:
        return name in self.readings

    def healthy(self, name) -> bool:
        return (name in self.readings and self.clock() - self.arrived[name] < STALE_S
                and self.repeats.get(name, 0) < STUCK_AFTER and not self.faults.get(name))

    def status_bits(self) -> tuple:
        """(present, enabled, healthy) SYS_STATUS bits of the sensors seen."""
        present = healthy = 0
        for name, bits in SENSOR_BITS.items():
            if self.present(name):
                present |= bits
                healthy |= bits if self.healthy(name) else 0
        return present, present, healthy

    # --- messages -----------------------------------------------------------------------------------------
    def gps_raw_int(self, time_usec: int):
        """The last fix: 3D while the GNSS is healthy, NO_FIX (and no satellites) when its fixes stop or stick, NO_GPS
        before any."""
        g = self.readings.get("gnss")
        if g is None:
            return mav.MAVLink_gps_raw_int_message(time_usec, mav.GPS_FIX_TYPE_NO_GPS, 0, 0, 0, 65535, 65535, 65535,
                                                   65535, 255)
        ok = self.healthy("gnss")
        q = self.gnss_quality
        vn, ve, vd = g["velocity"]
        ground = math.hypot(vn, ve)
        cog = int_field(math.degrees(math.atan2(ve, vn)) % 360 * 100, "uint16") % 36000 if ground > 0.05 else 65535
        h_acc, v_acc = math.sqrt(g["variance"][0]), math.sqrt(g["variance"][2])
        return mav.MAVLink_gps_raw_int_message(
            time_usec, mav.GPS_FIX_TYPE_3D_FIX if ok else mav.GPS_FIX_TYPE_NO_FIX,
            int_field(g["lat"] * 1e7, "int32"), int_field(g["lon"] * 1e7, "int32"), int_field(g["alt"] * 1000, "int32"),
            int_field(q["hdop"] * 100, "uint16", 65535), int_field(q["vdop"] * 100, "uint16", 65535),
            int_field(ground * 100, "uint16", 65535), cog, q["satellites"] if ok else 0,
            int_field(g["alt"] * 1000, "int32"), int_field(h_acc * 1000, "uint32"), int_field(v_acc * 1000, "uint32"),
            int_field(math.sqrt(g.get("velocity_variance", 0.0)) * 1000, "uint32"))

    def highres_imu(self, time_usec: int):
        """The last IMU, magnetometer and barometer readings (FRD; gauss, hPa, degC), each flagged as updated when
        its sensor is healthy."""
        imu, mag, baro = (self.readings.get(n) for n in ("imu", "mag", "baro"))
        accel = imu["accel"] if imu else (math.nan,) * 3
        gyro = imu["gyro"] if imu else (math.nan,) * 3
        field = tuple(v * GAUSS_PER_TESLA for v in mag["field"]) if mag else (math.nan,) * 3
        pressure = baro["pressure_pa"] / 100.0 if baro else math.nan
        temperature = baro["temperature_c"] if baro else math.nan
        updated = ((ACCEL_BITS | GYRO_BITS if self.healthy("imu") else 0) | (MAG_BITS if self.healthy("mag") else 0)
                   | (PRESSURE_BIT | TEMPERATURE_BIT if self.healthy("baro") else 0))
        return mav.MAVLink_highres_imu_message(time_usec, *(float_field(v) for v in accel + gyro + field),
                                               float_field(pressure), 0.0, math.nan, float_field(temperature),
                                               updated)

    def scaled_pressure(self, time_boot_ms: int):
        baro = self.readings.get("baro")
        if baro is None:
            return mav.MAVLink_scaled_pressure_message(time_boot_ms, math.nan, 0.0, 0)
        return mav.MAVLink_scaled_pressure_message(time_boot_ms, float_field(baro["pressure_pa"] / 100.0), 0.0,
                                                   int_field(baro["temperature_c"] * 100, "int16"))
