"""The barometer (docs/sensors.md §5): the ISA static pressure at its altitude, with white noise and a slow drift
(a Gauss-Markov process), and its temperature.  Defaults: a TE MS5611 at its highest oversampling (0.012 mbar
resolution); the drift is an assumption of minutes-long thermal wander."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aerostat_ros.model.atmosphere import isa_temperature_pressure
from aerostat_ros.param import defaults_from, from_param

from .params import PARAMS, frd
from .noise import GaussMarkov
from .truth import Truth, point_altitude_m


@dataclass(frozen=True)
@defaults_from(PARAMS)
class BaroParams:
    """A barometer's figures, SI (MS5611: 0.012 mbar = 1.2 Pa resolution at OSR 4096)."""
    rate_hz: float = from_param("baro_rate_hz")
    position_frd_m: tuple = from_param("baro_position_m", frd)
    noise_sigma_pa: float = from_param("baro_noise_sigma_pa")
    drift_sigma_pa: float = from_param("baro_drift_sigma_pa")
    drift_correlation_time_s: float = from_param("baro_drift_correlation_time_s")
    temperature_sigma_k: float = from_param("baro_temperature_sigma_k")
    temperature_offset_k: float = 0.0


@dataclass
class BaroReading:
    """One barometer sample."""
    t_s: float
    pressure_pa: float
    temperature_k: float
    altitude_m: float                 # the true altitude it was read at (for tests and logs)


class Baro:
    """A barometer at its mount: ``sample(truth)``."""
    def __init__(self, params: BaroParams, rng: np.random.Generator):
        self.rng = rng
        self.params = None
        self.configure(params)

    def configure(self, params: BaroParams):
        """New figures; the drift carries on from where it is."""
        if self.params is None:
            self.drift = GaussMarkov(params.drift_sigma_pa, params.drift_correlation_time_s, 1.0 / params.rate_hz,
                                     self.rng, size=1)
        else:
            self.drift.retune(params.drift_sigma_pa, params.drift_correlation_time_s, 1.0 / params.rate_hz)
        self.params = params

    def sample(self, truth: Truth) -> BaroReading:
        p = self.params
        altitude = point_altitude_m(truth, p.position_frd_m)
        temperature, pressure = isa_temperature_pressure(altitude)
        noise = self.rng.standard_normal(2)
        return BaroReading(truth.t_s, pressure + float(self.drift.step(1)[0, 0]) + p.noise_sigma_pa * noise[0],
                           temperature + p.temperature_offset_k + p.temperature_sigma_k * noise[1], altitude)

    @property
    def pressure_variance_pa2(self) -> float:
        return self.params.noise_sigma_pa ** 2 + self.params.drift_sigma_pa ** 2
