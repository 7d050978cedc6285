"""The GNSS receiver (docs/sensors.md §4): antenna position with a first-order Gauss-Markov error plus white noise,
velocity with white noise, fix type, satellites and dilution, each fix reported a latency after the instant it is
valid for.  Defaults: a u-blox NEO-M9N (2.0 m CEP horizontal, 0.05 m/s velocity)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aerostat_ros.frames import ned_to_geodetic
from aerostat_ros.param import defaults_from, from_param

from .params import PARAMS, frd
from .noise import GaussMarkov
from .truth import Truth, point_position_ned, point_velocity_ned

CEP_PER_SIGMA = 1.1774          # a circular Gaussian's 50 % radius over its per-axis sigma: sqrt(2 ln 2)
FIX_3D = 3                       # GPS_FIX_TYPE_3D_FIX


@dataclass(frozen=True)
@defaults_from(PARAMS)
class GnssParams:
    """A receiver's figures, SI.  u-blox NEO-M9N product summary: 2.0 m CEP horizontal (sigma 1.7 m per axis),
    0.05 m/s velocity, up to 25 Hz; the correlation time, latency and vertical sigma are assumptions."""
    rate_hz: float = from_param("gnss_rate_hz")
    latency_s: float = from_param("gnss_latency_s")
    position_frd_m: tuple = from_param("gnss_position_m", frd)
    horizontal_sigma_m: float = from_param("gnss_horizontal_sigma_m")
    vertical_sigma_m: float = from_param("gnss_vertical_sigma_m")
    correlation_time_s: float = from_param("gnss_correlation_time_s")
    white_sigma_m: float = from_param("gnss_white_sigma_m")
    velocity_sigma_mps: float = from_param("gnss_velocity_sigma_mps")
    satellites: int = from_param("gnss_satellites")
    hdop: float = from_param("gnss_hdop")
    vdop: float = from_param("gnss_vdop")


@dataclass
class GnssReading:
    """One fix: valid at t_s, released at ready_s."""
    t_s: float
    ready_s: float
    latitude_deg: float
    longitude_deg: float
    altitude_m: float                # above the ellipsoid (the geoid is taken as the ellipsoid)
    position_ned_m: np.ndarray       # the same fix in the local frame
    velocity_ned_mps: np.ndarray
    horizontal_sigma_m: float
    vertical_sigma_m: float
    velocity_sigma_mps: float
    satellites: int
    fix_type: int
    hdop: float
    vdop: float


class Gnss:
    """A receiver whose local frame's origin is home (latitude, longitude) at the NED origin's altitude."""

    def __init__(self, params: GnssParams, rng: np.random.Generator, home_lat_deg: float, home_lon_deg: float):
        self.rng = rng
        self.home = (home_lat_deg, home_lon_deg)
        self.params = None
        self.configure(params)

    def configure(self, params: GnssParams):
        """New figures; the position error carries on from where it is."""
        sigma = (params.horizontal_sigma_m, params.horizontal_sigma_m, params.vertical_sigma_m)
        if self.params is None:
            self.error = GaussMarkov(sigma, params.correlation_time_s, 1.0 / params.rate_hz, self.rng)
        else:
            self.error.retune(sigma, params.correlation_time_s, 1.0 / params.rate_hz)
        self.params = params

    def position_errors(self, n: int) -> np.ndarray:
        """The next n position errors (NED, m): Gauss-Markov plus white; shape (n, 3)."""
        return self.error.step(n) + self.params.white_sigma_m * self.rng.standard_normal((n, 3))

    def sample(self, truth: Truth) -> GnssReading:
        p = self.params
        position = point_position_ned(truth, p.position_frd_m) + self.position_errors(1)[0]
        velocity = point_velocity_ned(truth, p.position_frd_m) + p.velocity_sigma_mps * self.rng.standard_normal(3)
        lat, lon, alt = ned_to_geodetic(position, self.home[0], self.home[1], truth.altitude_origin_m)
        h = float(np.hypot(p.horizontal_sigma_m, p.white_sigma_m))
        v = float(np.hypot(p.vertical_sigma_m, p.white_sigma_m))
        return GnssReading(truth.t_s, truth.t_s + p.latency_s, lat, lon, alt, position, velocity, h, v,
                           p.velocity_sigma_mps, p.satellites, FIX_3D, p.hdop, p.vdop)
