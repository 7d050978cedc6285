"""Where the sun is (docs/energy.md §2): NREL's Solar Position Algorithm (Reda & Andreas 2004) as pvlib keeps it,
at nodes a minute apart over a span, and one compiled lookup between them that the sim and a study both call.

pvlib's ``spa`` module runs on numpy here (its numba build is chosen by an environment variable when it is
imported, which a library must not set for its caller).  A node costs about 10 us in a batch of an hour's 61; the
sun moves 0.25 degree a minute, so the direction between nodes, linear and normalised, is within 1e-5 rad of SPA's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

EARTH_MEAN_RADIUS_M = 6_371_000.0      # IUGG mean radius, for the horizon's dip
NODE_SPACING_S = 60.0
REFRACTION_AT_HORIZON_DEG = 0.5667     # SPA's refraction at sunrise and sunset (pvlib's default, Reda & Andreas 2004)


def horizon_dip_rad(altitude_m: float) -> float:
    """How far below the horizontal the visible horizon lies at an altitude: acos(R_E / (R_E + h)) (a sphere of
    the mean radius; 4.53 degrees at 20 km).  The sun is up while its elevation is above minus this."""
    h = max(float(altitude_m), 0.0)
    return math.acos(EARTH_MEAN_RADIUS_M / (EARTH_MEAN_RADIUS_M + h))


def solar_position(unix_s, latitude_deg: float, longitude_deg: float, altitude_m: float, pressure_pa: float,
                   temperature_k: float, delta_t_s: float | None = None):
    """(apparent elevation deg, azimuth deg clockwise from north, Earth-Sun distance AU) at Unix times (UTC), from
    pvlib's SPA: topocentric, refracted by the air at the place (its pressure and temperature), with ``delta_t_s``
    (TT - UT1; None: pvlib's estimate for the year and month)."""
    import pvlib.spa as spa                     # imported here: pvlib costs about a second at import

    t = np.atleast_1d(np.asarray(unix_s, dtype=float))
    year_month = np.datetime64(int(t[0]), "s").astype(object)
    delta_t = (float(spa.calculate_deltat(year_month.year, year_month.month)) if delta_t_s is None
               else float(delta_t_s))
    args = (t, float(latitude_deg), float(longitude_deg), float(altitude_m), float(pressure_pa) / 100.0,
            float(temperature_k) - 273.15, delta_t, REFRACTION_AT_HORIZON_DEG)
    _, _, elevation, _, azimuth, _ = spa.solar_position(*args, numthreads=1)
    (distance,) = spa.solar_position(*args, numthreads=1, esd=True)
    return np.asarray(elevation, float), np.asarray(azimuth, float), np.asarray(distance, float)


def enu_of(elevation_deg, azimuth_deg) -> np.ndarray:
    """(n, 3) unit vectors toward the sun, east-north-up, from its elevation and azimuth (clockwise from north)."""
    el, az = np.radians(elevation_deg), np.radians(azimuth_deg)
    return np.stack([np.cos(el) * np.sin(az), np.cos(el) * np.cos(az), np.sin(el)], axis=-1)


@dataclass(frozen=True)
class SunTable:
    """The sun at nodes: Unix times (s), ENU unit vectors toward it, and its distance (AU); at one place."""
    unix_s: np.ndarray
    enu: np.ndarray
    distance_au: np.ndarray
    latitude_deg: float
    longitude_deg: float

    def covers(self, unix_s: float) -> bool:
        return self.unix_s[0] <= unix_s <= self.unix_s[-1]


def sun_table(start_unix_s: float, span_s: float, latitude_deg: float, longitude_deg: float, altitude_m: float,
              pressure_pa: float, temperature_k: float, spacing_s: float = NODE_SPACING_S) -> SunTable:
    """The sun over [start, start + span] at nodes ``spacing_s`` apart (the last at or past the end), at a place."""
    n = max(2, int(math.ceil(span_s / spacing_s)) + 1)
    t = start_unix_s + spacing_s * np.arange(n)
    elevation, azimuth, distance = solar_position(t, latitude_deg, longitude_deg, altitude_m, pressure_pa,
                                                  temperature_k)
    return SunTable(t, np.ascontiguousarray(enu_of(elevation, azimuth)), distance, float(latitude_deg),
                    float(longitude_deg))


@njit(cache=True)
def sun_at(nodes_unix_s, enu, distance_au, unix_s, out_enu):
    """The sun at a Unix time from a table's nodes: the direction linear between the two nodes around it and
    normalised (into ``out_enu``), and the distance (returned), held at the table's ends."""
    n = nodes_unix_s.shape[0]
    spacing = (nodes_unix_s[n - 1] - nodes_unix_s[0]) / (n - 1)
    s = (unix_s - nodes_unix_s[0]) / spacing
    s = min(max(s, 0.0), n - 1.0)
    i = min(int(s), n - 2)
    f = s - i
    norm = 0.0
    for k in range(3):
        out_enu[k] = enu[i, k] + f * (enu[i + 1, k] - enu[i, k])
        norm += out_enu[k] * out_enu[k]
    norm = math.sqrt(norm)
    for k in range(3):
        out_enu[k] /= norm
    return distance_au[i] + f * (distance_au[i + 1] - distance_au[i])
