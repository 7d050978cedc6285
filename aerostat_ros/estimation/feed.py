"""What the estimator takes: one reading type per sensor (the sensor suite's readings have the same fields, so
they go in as they are), the bounds a reading must keep, the order readings of one instant are fused in, and which
update each sensor makes.  The one routing rule the estimator node, the closed loop and the tests share."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .ekf import NavFilter

RANK = {"imu": 0, "gnss": 1, "baro": 2, "mag": 3}     # readings of the same instant: the IMU's first

MAX_SPECIFIC_FORCE_MPS2 = 2000.0     # beyond any MEMS accelerometer's range
MAX_RATE_RADPS = 100.0
MAX_POSITION_M = 1.0e7               # NED about home: beyond the Earth
MAX_VELOCITY_MPS = 1000.0
MAX_SIGMA = 1.0e4
MAX_PRESSURE_PA = 2.0e5
MAX_FIELD_T = 1.0e-2                 # the Earth's field is ~5e-5 T


@dataclass(frozen=True)
class ImuSample:
    """An IMU sample: specific force and rates in the IMU's axes (FRD, as base_link's)."""
    t_s: float
    accel_frd_mps2: tuple
    gyro_frd_radps: tuple


@dataclass(frozen=True)
class GnssFix:
    """A fix for the instant t_s (it arrives a latency later), with its accuracy."""
    t_s: float
    position_ned_m: tuple              # the antenna, NED about home
    velocity_ned_mps: tuple
    horizontal_sigma_m: float
    vertical_sigma_m: float
    velocity_sigma_mps: float


@dataclass(frozen=True)
class PressureSample:
    """A barometer's static pressure."""
    t_s: float
    pressure_pa: float


@dataclass(frozen=True)
class FieldSample:
    """A magnetometer's field in its axes (FRD)."""
    t_s: float
    field_frd_t: tuple


def _floats(values) -> list | None:
    """The numbers of a vector as Python floats (numpy's reductions cost microseconds on arrays this small)."""
    if isinstance(values, np.ndarray):
        return values.tolist() if values.ndim == 1 else None
    if isinstance(values, (str, bytes)):
        return None
    try:
        return [float(v) for v in values]
    except (TypeError, ValueError):
        return None


def _vector_bad(values, bound, n=3) -> bool:
    """Not n finite numbers within +-bound (NaN fails every comparison)."""
    v = _floats(values)
    if v is None or len(v) != n:
        return True
    try:
        return not all(abs(x) <= bound for x in v)
    except TypeError:
        return True


def _scalar_bad(value, low, high) -> bool:
    """Not a finite number in (low, high]."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        return True
    return not (math.isfinite(v) and low < v <= high)


def _imu_fine(r) -> bool:
    """An IMU sample whose stamp and six numbers are plainly good (anything else takes the full check)."""
    try:
        t, a, g = r.t_s, r.accel_frd_mps2, r.gyro_frd_radps
        if not (type(a) is type(g) is np.ndarray and a.shape == g.shape == (3,) and 0.0 <= t < math.inf):
            return False
        (a0, a1, a2), (g0, g1, g2) = a.tolist(), g.tolist()
    except (AttributeError, TypeError, ValueError):
        return False
    fa, fr = MAX_SPECIFIC_FORCE_MPS2, MAX_RATE_RADPS
    return abs(a0) <= fa and abs(a1) <= fa and abs(a2) <= fa and abs(g0) <= fr and abs(g1) <= fr and abs(g2) <= fr


def beyond_range(r: ImuSample, accel_range_mps2: float, gyro_range_radps: float) -> bool:
    """An IMU sample (checked by check_reading) that reads past the part's range on an axis: forged or broken,
    since a part saturates there (1e-9 of slack for a sample clipped at its range)."""
    fa, fr = accel_range_mps2 * (1.0 + 1e-9), gyro_range_radps * (1.0 + 1e-9)
    a0, a1, a2 = _floats(r.accel_frd_mps2)
    g0, g1, g2 = _floats(r.gyro_frd_radps)
    return not (abs(a0) <= fa and abs(a1) <= fa and abs(a2) <= fa and abs(g0) <= fr and abs(g1) <= fr
                and abs(g2) <= fr)


def check_reading(sensor: str, r) -> str:
    """Why a reading cannot be used ('' if it can): an unknown sensor, a stamp not finite or negative, a value not
    finite, of the wrong size or beyond what the sensor could read."""
    if sensor == "imu" and _imu_fine(r):           # the common case, checked at the least cost
        return ""
    if sensor not in RANK:
        return "unknown sensor"
    try:
        t = float(r.t_s)
    except (AttributeError, TypeError, ValueError):
        return "no stamp"
    if not (math.isfinite(t) and t >= 0.0):
        return "stamp not finite or negative"
    try:
        if sensor == "imu":
            if _vector_bad(r.accel_frd_mps2, MAX_SPECIFIC_FORCE_MPS2) or _vector_bad(r.gyro_frd_radps, MAX_RATE_RADPS):
                return "IMU sample not finite, not 3 axes, or beyond range"
        elif sensor == "gnss":
            if _vector_bad(r.position_ned_m, MAX_POSITION_M) or _vector_bad(r.velocity_ned_mps, MAX_VELOCITY_MPS):
                return "GNSS fix not finite, not 3 axes, or beyond range"
            if any(_scalar_bad(s, 0.0, MAX_SIGMA) for s in (r.horizontal_sigma_m, r.vertical_sigma_m,
                                                              r.velocity_sigma_mps)):
                return "GNSS accuracy not finite or not positive"
        elif sensor == "baro":
            if _scalar_bad(r.pressure_pa, 0.0, MAX_PRESSURE_PA):
                return "pressure not finite, not positive, or beyond range"
        elif _vector_bad(r.field_frd_t, MAX_FIELD_T) or not any(_floats(r.field_frd_t)):
            return "magnetic field not finite, not 3 axes, zero, or beyond range"
    except AttributeError:
        return f"not a {sensor} reading"
    return ""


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
