"""The magnetometer (docs/sensors.md §6): a constant Earth field at home, from a centred dipole for its latitude,
read in the body frame with a hard-iron offset and white noise.  Defaults: an ST LIS3MDL (3.2 mgauss RMS noise in
its +-4 gauss range); the residual hard iron is an assumption of a calibrated installation."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aerostat_ros.param import defaults_from, from_param

from .params import PARAMS, frd
from .truth import Truth

DIPOLE_EQUATOR_FIELD_T = 3.0e-5       # the geomagnetic dipole's field at the equator's surface, about 30 uT
EARTH_MEAN_RADIUS_M = 6_371_200.0     # the reference radius of the IGRF


def dipole_field_ned_t(latitude_deg: float, altitude_m: float = 0.0, declination_deg: float = 0.0,
                       equator_field_t: float = DIPOLE_EQUATOR_FIELD_T) -> np.ndarray:
    """The field of a centred dipole along the spin axis, NED, tesla: horizontal B0 cos(lat), down 2 B0 sin(lat)
    (inclination atan(2 tan lat)), scaled by (a / (a + h))^3, the horizontal part turned by the declination."""
    lat = math.radians(latitude_deg)
    b0 = equator_field_t * (EARTH_MEAN_RADIUS_M / (EARTH_MEAN_RADIUS_M + altitude_m)) ** 3
    horizontal, down = b0 * math.cos(lat), 2.0 * b0 * math.sin(lat)
    d = math.radians(declination_deg)
    return np.array([horizontal * math.cos(d), horizontal * math.sin(d), down])


@dataclass(frozen=True)
@defaults_from(PARAMS)
class MagParams:
    """A magnetometer's figures, SI (LIS3MDL: 3.2 mgauss = 0.32 uT RMS noise)."""
    rate_hz: float = from_param("mag_rate_hz")
    noise_sigma_t: float = from_param("mag_noise_sigma_t")
    hard_iron_frd_t: tuple = from_param("mag_hard_iron_t", frd)
    declination_deg: float = from_param("mag_declination_deg")


@dataclass
class MagReading:
    """One magnetometer sample in the body frame (FRD)."""
    t_s: float
    field_frd_t: np.ndarray


class Mag:
    """A magnetometer reading the Earth field at home: ``sample(truth)``."""
    def __init__(self, params: MagParams, rng: np.random.Generator, home_lat_deg: float, home_altitude_m: float):
        self.rng = rng
        self.home = (home_lat_deg, home_altitude_m)
        self.configure(params)

    def configure(self, params: MagParams):
        self.params = params
        self.earth_field_ned_t = dipole_field_ned_t(self.home[0], self.home[1], params.declination_deg)
        self.hard_iron_frd_t = np.asarray(params.hard_iron_frd_t, float)

    def sample(self, truth: Truth) -> MagReading:
        p = self.params
        field = (truth.rotation.T @ self.earth_field_ned_t + self.hard_iron_frd_t
                 + p.noise_sigma_t * self.rng.standard_normal(3))
        return MagReading(truth.t_s, field)
