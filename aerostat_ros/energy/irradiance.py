"""The sunlight that reaches the vehicle (docs/energy.md §2), one small compiled function per formula, so that the
sim, a study and the Gymnasium batch share them.  Sources: the top-of-atmosphere irradiance with the Earth-Sun
distance (the inverse square law, the distance from SPA); the air mass and its transmittance of Kreith & Kreider
("Numerical prediction of the performance of high altitude balloons", NCAR-TN/STR-65, 1974, Eqs. 37-38), the
diffuse sky and the albedo as Farley's BalloonAscent uses them (AIAA 2005-7412, Eqs. 25-26; the diffuse form
after Dai et al. 2012, Eq. 6); the isotropic sky of Liu & Jordan (1963) for a tilted surface."""

import math

from numba import njit

SEA_LEVEL_PRESSURE_PA = 101_325.0


@njit(cache=True)
def extraterrestrial_w_m2(solar_constant_w_m2, distance_au):
    """I0 = S / R^2: the irradiance on a surface facing the sun above the atmosphere, R the distance in AU."""
    return solar_constant_w_m2 / (distance_au * distance_au)


@njit(cache=True)
def air_mass(sin_elevation, pressure_pa):
    """Kreith-Kreider Eq. 38: AM = (p / p0) [sqrt(1229 + (614 sin el)^2) - 614 sin el], the optical path above a
    point at pressure p relative to the zenith path at sea level (1 at sea level with the sun overhead)."""
    s = 614.0 * sin_elevation
    return pressure_pa / SEA_LEVEL_PRESSURE_PA * (math.sqrt(1229.0 + s * s) - s)


@njit(cache=True)
def transmittance(air_mass_value):
    """Kreith-Kreider Eq. 37: tau = 0.5 [exp(-0.65 AM) + exp(-0.095 AM)], the direct beam's share that the air
    above lets through."""
    return 0.5 * (math.exp(-0.65 * air_mass_value) + math.exp(-0.095 * air_mass_value))


@njit(cache=True)
def diffuse_w_m2(extraterrestrial, sin_elevation, tau):
    """Farley Eq. 25 (Dai et al. 2012 Eq. 6): I_diff = 0.5 I0 sin(el) (1 - tau) / (1 - 1.4 ln tau), the scattered
    sky light on a surface facing the whole sky; none with the sun below the local horizontal."""
    if sin_elevation <= 0.0 or tau <= 0.0:
        return 0.0
    return 0.5 * extraterrestrial * sin_elevation * (1.0 - tau) / (1.0 - 1.4 * math.log(tau))


@njit(cache=True)
def albedo_w_m2(extraterrestrial, sin_elevation, tau, albedo):
    """Farley Eq. 26: I_alb = a tau I0 sin(el), the sunlight the Earth reflects up, on a surface facing the whole
    Earth; none with the sun below the local horizontal."""
    if sin_elevation <= 0.0:
        return 0.0
    return albedo * tau * extraterrestrial * sin_elevation


@njit(cache=True)
def sun_visible(sin_elevation, dip_rad):
    """The sun is above the visible horizon: its elevation above minus the horizon's dip."""
    return sin_elevation > -math.sin(dip_rad)


@njit(cache=True)
def direct_normal_w_m2(extraterrestrial, sin_elevation, pressure_pa, dip_rad):
    """The direct beam on a surface facing the sun: tau(AM) I0 while the sun is above the visible horizon, else 0
    (below the local horizontal the air mass of Eq. 38 still holds: the grazing path is long, tau small)."""
    if not sun_visible(sin_elevation, dip_rad):
        return 0.0
    return transmittance(air_mass(sin_elevation, pressure_pa)) * extraterrestrial


@njit(cache=True)
def sky_light(solar_constant_w_m2, distance_au, sin_elevation, pressure_pa, dip_rad, ground_albedo):
    """(direct normal, diffuse, albedo) W/m^2 at a point in the air: the functions above in their order, with the
    transmittance of the direct beam's own air mass for the diffuse sky and the albedo."""
    i0 = extraterrestrial_w_m2(solar_constant_w_m2, distance_au)
    direct = direct_normal_w_m2(i0, sin_elevation, pressure_pa, dip_rad)
    tau = direct / i0 if i0 > 0.0 else 0.0
    return direct, diffuse_w_m2(i0, sin_elevation, tau), albedo_w_m2(i0, sin_elevation, tau, ground_albedo)
