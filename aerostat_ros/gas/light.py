"""The light on the hull for the thermal model, from the energy models' sun (energy/sun.py) and their irradiance
at altitude (energy/irradiance.py ``sky_light``): one source for the sunlight the array and the film see."""

from __future__ import annotations

import numpy as np

from aerostat_ros.energy.irradiance import sky_light

from .thermal import Light


def light_on_hull(sun_enu, distance_au: float, pressure_pa: float, dip_rad: float, solar_constant_w_m2: float,
                  ground_albedo: float, axis_enu=(0.0, 0.0, 1.0)) -> Light:
    """The Light at a point: the direct beam, the diffuse sky and the albedo, and cos of the sun's angle from the
    hull's polar axis (``axis_enu``, up for a level hull)."""
    sun = np.asarray(sun_enu, float)
    direct, diffuse, albedo = sky_light(solar_constant_w_m2, distance_au, float(sun[2]), pressure_pa, dip_rad,
                                        ground_albedo)
    return Light(float(direct), float(diffuse), float(albedo), float(np.dot(sun, np.asarray(axis_enu, float))))
