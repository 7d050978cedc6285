"""Sensor faults for testing failsafes (docs/sensors.md §7): a dropout, a bias step, a stuck value, or a GNSS
position jump, each for a time or until cleared, applied to a sensor's readings after its model."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from enum import Enum

import numpy as np

from aerostat_ros.frames import ned_to_geodetic
from aerostat_ros.validation import checked_vector


class FaultKind(str, Enum):
    """The faults a sensor can be given."""
    DROPOUT = "dropout"      # no readings
    STUCK = "stuck"          # the last good reading, again and again (new stamps)
    BIAS = "bias"            # an offset on the measurement (not the GNSS)
    JUMP = "jump"            # an offset on the GNSS position (NED, m)


# what an offset holds, per sensor, and the largest magnitude taken
OFFSETS = {
    "imu": (6, 1000.0, "accel x y z m/s^2 then gyro x y z rad/s"),
    "baro": (1, 1.0e5, "pressure Pa"),
    "mag": (3, 1.0e-3, "field x y z T"),
    "gnss": (3, 1.0e5, "position north east down m"),
}
KINDS = {"imu": (FaultKind.DROPOUT, FaultKind.STUCK, FaultKind.BIAS),
         "baro": (FaultKind.DROPOUT, FaultKind.STUCK, FaultKind.BIAS),
         "mag": (FaultKind.DROPOUT, FaultKind.STUCK, FaultKind.BIAS),
         "gnss": (FaultKind.DROPOUT, FaultKind.STUCK, FaultKind.JUMP)}
MAX_FAULT_DURATION_S = 1.0e6


class FaultRejected(ValueError):
    """A fault that cannot be injected; the message names why."""


@dataclass(frozen=True)
class SensorFault:
    """One fault on one sensor from start_s, for duration_s (inf: until cleared)."""
    sensor: str
    kind: FaultKind
    start_s: float
    duration_s: float = math.inf
    offset: tuple = ()

    @classmethod
    def make(cls, sensor: str, kind: str, start_s: float, duration_s: float = 0.0, offset=()) -> "SensorFault":
        """A checked fault: a known sensor and kind, a duration in [0, 1e6] s (0 = until cleared), and for a bias or
        jump a finite offset of the sensor's size (FaultRejected otherwise)."""
        if sensor not in KINDS:
            raise FaultRejected(f"unknown sensor {sensor!r}; known: {', '.join(KINDS)}")
        try:
            kind = FaultKind(kind)
        except ValueError:
            raise FaultRejected(f"unknown fault {kind!r}; known: {', '.join(k.value for k in FaultKind)}") from None
        if kind not in KINDS[sensor]:
            raise FaultRejected(f"{sensor} takes {', '.join(k.value for k in KINDS[sensor])}, not {kind.value}")
        if not (isinstance(duration_s, (int, float)) and 0.0 <= duration_s <= MAX_FAULT_DURATION_S):
            raise FaultRejected(f"duration_s must be in [0, {MAX_FAULT_DURATION_S:g}] s (0: until cleared), "
                                f"got {duration_s!r}")
        size, bound, meaning = OFFSETS[sensor]
        values = ()
        if kind in (FaultKind.BIAS, FaultKind.JUMP):
            values = tuple(checked_vector(f"{sensor} {kind.value} offset ({meaning})", offset, size, bound,
                                          FaultRejected).tolist())
        return cls(sensor, kind, float(start_s), duration_s if duration_s > 0 else math.inf, values)

    def active(self, t_s: float) -> bool:
        return self.start_s <= t_s < self.start_s + self.duration_s

    def describe(self) -> str:
        until = "until cleared" if math.isinf(self.duration_s) else f"for {self.duration_s:g} s"
        offset = f" of {list(self.offset)}" if self.offset else ""
        return f"{self.kind.value}{offset} from t = {self.start_s:.3f} s {until}"


def with_offset(sensor: str, reading, offset, home=None):
    """A reading with a bias (or, for the GNSS, a position jump) added."""
    o = np.asarray(offset, float)
    if sensor == "imu":
        return replace(reading, accel_frd_mps2=reading.accel_frd_mps2 + o[:3],
                       gyro_frd_radps=reading.gyro_frd_radps + o[3:])
    if sensor == "baro":
        return replace(reading, pressure_pa=reading.pressure_pa + o[0])
    if sensor == "mag":
        return replace(reading, field_frd_t=reading.field_frd_t + o)
    position = reading.position_ned_m + o
    lat, lon, alt = ned_to_geodetic(position, home[0], home[1], home[2])
    return replace(reading, position_ned_m=position, latitude_deg=lat, longitude_deg=lon, altitude_m=alt)


def stuck_at(reading, last):
    """The last good reading again, stamped now (a GNSS fix keeps its latency)."""
    if hasattr(reading, "ready_s"):
        return replace(last, t_s=reading.t_s, ready_s=reading.ready_s)
    return replace(last, t_s=reading.t_s)
