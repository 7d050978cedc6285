"""A vehicle's sensor readings (aerostat_ros.sensors) as its sensor topics: imu/data, gnss/fix, gnss/velocity,
baro/pressure, baro/temperature and mag/field, prepared CDR bytes (nodes/cdr.py) stamped with each reading's own
sim time; the mounts on /tf_static, and the sensors' status for /diagnostics.  An adapter: names and frames from
msg_schemas/aerostat_sim.yaml, frame conversions from aerostat_ros.frames."""

from __future__ import annotations

import math

from diagnostic_msgs.msg import DiagnosticStatus

from aerostat_ros import frames
from aerostat_ros.nodes import cdr
from aerostat_ros.nodes.diagnostics import diagnostic_status
from aerostat_ros.nodes.topics import prefixed
from aerostat_ros.sensors.suite import SENSORS, SensorSuite

KELVIN_AT_0_DEGC = 273.15
NAVSAT_STATUS_FIX = 0
NAVSAT_SERVICE = 1 | 2 | 8                    # GPS | GLONASS | GALILEO
COVARIANCE_TYPE_DIAGONAL_KNOWN = 2
MOUNTS = {"imu": "imu", "gnss": "gnss", "baro": "baro", "mag": "imu"}   # whose mount each frame sits at


def _diagonal(n, values):
    out = [0.0] * (n * n)
    for i, v in enumerate(values):
        out[i * (n + 1)] = v
    return out


class SensorOutputs:
    """One vehicle's sensor topics over its suite (the publishers are the vehicle's, by contract key)."""

    def __init__(self, suite: SensorSuite, contract, frame_prefix: str, pubs: dict):
        self.suite, self.pubs = suite, pubs
        t = contract.topics
        self.frame_ids = {name: prefixed(frame_prefix, contract.frames[name]) for name in SENSORS}
        self.w = {"imu": cdr.imu(prefixed(frame_prefix, t["imu"].frame)),
                  "gnss_fix": cdr.nav_sat_fix(prefixed(frame_prefix, t["gnss_fix"].frame)),
                  "gnss_velocity": cdr.twist_with_covariance_stamped(prefixed(frame_prefix, t["gnss_velocity"].frame)),
                  "baro_pressure": cdr.scalar_stamped(prefixed(frame_prefix, t["baro_pressure"].frame)),
                  "baro_temperature": cdr.scalar_stamped(prefixed(frame_prefix, t["baro_temperature"].frame)),
                  "mag_field": cdr.magnetic_field(prefixed(frame_prefix, t["mag_field"].frame))}
        imu = self.w["imu"]
        imu.set("orientation", 0.0, 0.0, 0.0, 1.0)
        imu.set("orientation_covariance", -1.0, *[0.0] * 8)      # REP-145: no orientation
        fix = self.w["gnss_fix"]
        fix.set("status", NAVSAT_STATUS_FIX)
        fix.set("service", NAVSAT_SERVICE)
        fix.set("position_covariance_type", COVARIANCE_TYPE_DIAGONAL_KNOWN)
        self.covariances()

    def covariances(self):
        """The covariances each message carries, from the sensors' figures (again after they change)."""
        c = self.suite.config
        imu = self.suite.channels["imu"].model
        self.w["imu"].set("angular_velocity_covariance", *_diagonal(3, [imu.gyro_variance] * 3))
        self.w["imu"].set("linear_acceleration_covariance", *_diagonal(3, [imu.accel_variance] * 3))
        g = c.gnss
        h2 = g.horizontal_sigma_m ** 2 + g.white_sigma_m ** 2
        v2 = g.vertical_sigma_m ** 2 + g.white_sigma_m ** 2
        self.w["gnss_fix"].set("position_covariance", *_diagonal(3, [h2, h2, v2]))
        self.w["gnss_velocity"].set("covariance", *_diagonal(6, [g.velocity_sigma_mps ** 2] * 3 + [-1.0] * 3))
        self.w["mag_field"].set("covariance", *_diagonal(3, [c.mag.noise_sigma_t ** 2] * 3))
        self.pressure_variance = self.suite.channels["baro"].model.pressure_variance_pa2
        self.temperature_variance = c.baro.temperature_sigma_k ** 2

    def static_transforms(self):
        """(child frame id, translation in base_link (FLU)) of each sensor's mount."""
        c = self.suite.config
        return [(self.frame_ids[name], frames.frd_to_flu(getattr(c, MOUNTS[name]).position_frd_m).tolist())
                for name in SENSORS]

    def publish(self, t_s: float) -> int:
        """Every reading due out by t_s; returns how many."""
        ready = self.suite.take_ready(t_s)
        for sensor, r in ready:
            getattr(self, f"_{sensor}")(r, cdr.stamp_parts(r.t_s))
        return len(ready)

    def _imu(self, r, stamp):
        w = self.w["imu"]
        w.set("stamp", *stamp)
        w.set("angular_velocity", *frames.frd_to_flu(r.gyro_frd_radps).tolist())
        w.set("linear_acceleration", *frames.frd_to_flu(r.accel_frd_mps2).tolist())
        self.pubs["imu"].publish(w.data())

    def _gnss(self, r, stamp):
        w = self.w["gnss_fix"]
        w.set("stamp", *stamp)
        w.set("fix", r.latitude_deg, r.longitude_deg, r.altitude_m)
        self.pubs["gnss_fix"].publish(w.data())
        w = self.w["gnss_velocity"]
        w.set("stamp", *stamp)
        w.set("twist", *frames.ned_to_enu(r.velocity_ned_mps).tolist(), 0.0, 0.0, 0.0)
        self.pubs["gnss_velocity"].publish(w.data())

    def _baro(self, r, stamp):
        w = self.w["baro_pressure"]
        w.set("stamp", *stamp)
        w.set("value", r.pressure_pa, self.pressure_variance)
        self.pubs["baro_pressure"].publish(w.data())
        w = self.w["baro_temperature"]
        w.set("stamp", *stamp)
        w.set("value", r.temperature_k - KELVIN_AT_0_DEGC, self.temperature_variance)
        self.pubs["baro_temperature"].publish(w.data())

    def _mag(self, r, stamp):
        w = self.w["mag_field"]
        w.set("stamp", *stamp)
        w.set("field", *frames.frd_to_flu(r.field_frd_t).tolist())
        self.pubs["mag_field"].publish(w.data())

    def diagnostic_status(self, vehicle: str, t_s: float) -> DiagnosticStatus:
        """'aerostat_sim/sensors': per sensor on/off, rate, samples, dropped, invalid, faults and the one acting."""
        values, acting = {}, []
        c = self.suite.config
        for name in SENSORS:
            counters = self.suite.counters(name)
            fault = self.suite.channels[name].fault
            values.update({f"{name}_enabled": str(name in c.enabled).lower(),
                           f"{name}_rate_hz": f"{getattr(c, name).rate_hz:g}",
                           f"{name}_samples": str(counters.samples), f"{name}_dropped": str(counters.dropped),
                           f"{name}_invalid": str(counters.invalid), f"{name}_faults": str(counters.faults),
                           f"{name}_fault": fault.describe() if fault is not None and
                           t_s < fault.start_s + fault.duration_s else ""})
            if values[f"{name}_fault"]:
                acting.append(f"{name} {values[f'{name}_fault']}")
        values.update({"gnss_satellites": str(c.gnss.satellites), "gnss_hdop": f"{c.gnss.hdop:g}",
                       "gnss_vdop": f"{c.gnss.vdop:g}"})
        off = [name for name in SENSORS if name not in c.enabled]
        if acting:
            level, message = "warn", "fault injected: " + "; ".join(acting)
        else:
            level, message = "ok", "sensors running" + (f" ({', '.join(off)} off)" if off else "")
        return diagnostic_status("aerostat_sim/sensors", vehicle, level, message, values)


def fault_over(fault, t_s: float) -> bool:
    """A timed fault that has ended by t_s."""
    return fault is not None and not math.isinf(fault.duration_s) and t_s >= fault.start_s + fault.duration_s
