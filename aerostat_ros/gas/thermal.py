"""Farley's two-node thermal model of a balloon envelope (AIAA 2005-7412, as EarthSHAB implements it), for the
saucer hull: the film's and the gas's temperatures, the heat that reaches the film and the heat it passes on.
One function per formula; docs/gas.md §2 gives each with its source.

The film absorbs sunlight (direct, diffuse from the sky, reflected by the Earth) and infrared (from the Earth and
the sky), emits infrared, and exchanges heat with the air outside by convection (natural or forced, whichever is
larger) and with the gas inside.  The gas (helium and the ballonet's air, one temperature) is heated only by the
film: helium is transparent, so the sunlight the film lets through reaches the far side of the film, which is why
the film's absorptivity counts its internal reflections (BLE's alpha_tot)."""

from __future__ import annotations

import math
from dataclasses import dataclass

STEFAN_BOLTZMANN = 5.670374419e-8          # W/(m^2 K^4), CODATA 2018
GAS_CONSTANT = 8.3144621                   # J/(mol K), BLE's
MOLAR_MASS_AIR = 0.02896492                # kg/mol, BLE's
MOLAR_MASS_HELIUM = 0.004002602            # kg/mol, BLE's
R_AIR = GAS_CONSTANT / MOLAR_MASS_AIR      # J/(kg K)
R_HELIUM = GAS_CONSTANT / MOLAR_MASS_HELIUM
CV_AIR = 2.5 * R_AIR                       # a diatomic ideal gas
CP_AIR = 3.5 * R_AIR
CV_HELIUM = 1.5 * R_HELIUM                 # a monatomic one
GRAVITY = 9.80665


# --- the air's properties (BLE thermal.py, after Sutherland) ----------------------------------------------------
def air_viscosity_pa_s(t_k: float) -> float:
    """Sutherland's law: mu = 1.458e-6 T^1.5 / (T + 110.4)."""
    return 1.458e-6 * t_k ** 1.5 / (t_k + 110.4)


def air_conductivity_w_mk(t_k: float) -> float:
    """k = 0.0241 (T / 273.15)^0.9."""
    return 0.0241 * (t_k / 273.15) ** 0.9


def air_prandtl(t_k: float) -> float:
    """Pr = 0.804 - 3.25e-4 T."""
    return 0.804 - 3.25e-4 * t_k


def air_density_kgpm3(pressure_pa: float, t_k: float) -> float:
    """The ideal gas: rho = p / (R T)."""
    return pressure_pa / (R_AIR * t_k)


# --- convection -------------------------------------------------------------------------------------------------
def natural_nusselt(rayleigh: float) -> float:
    """Farley, free convection about a sphere: Nu = 2 + 0.6 Ra^(1/4) below Ra = 1.5e8, 0.1 Ra^0.34 above."""
    return 2.0 + 0.6 * rayleigh ** 0.25 if rayleigh < 1.5e8 else 0.1 * rayleigh ** 0.34


def forced_nusselt(reynolds: float, prandtl: float) -> float:
    """Farley, forced convection about a sphere: Nu = 2 + 0.47 Re^(1/2) Pr^(1/3) below Re = 5e4, (0.0262 Re^0.8 -
    615) Pr^(1/3) above (EarthSHAB's code; its docstring's Re^0.34 is a slip)."""
    if reynolds < 5e4:
        return 2.0 + 0.47 * math.sqrt(reynolds) * prandtl ** (1.0 / 3.0)
    return (0.0262 * reynolds ** 0.8 - 615.0) * prandtl ** (1.0 / 3.0)


def external_h_w_m2k(film_k: float, air_k: float, pressure_pa: float, airspeed_mps: float, length_m: float) -> float:
    """The film's convection to the air outside: the larger of natural and forced, h = Nu k / D, the properties at
    the film's mean temperature T_m = (T_s + T_a)/2 for the natural one (Ra = Pr g |T_s - T_a| D^3 / (T_m nu^2),
    nu = mu / rho_m) and at the air's for the forced one (Re = rho_a V D / mu_a)."""
    t_m = 0.5 * (film_k + air_k)
    mu_m, rho_m = air_viscosity_pa_s(t_m), air_density_kgpm3(pressure_pa, t_m)
    nu_m = mu_m / rho_m
    rayleigh = air_prandtl(t_m) * GRAVITY * abs(film_k - air_k) * length_m ** 3 / (t_m * nu_m * nu_m)
    natural = natural_nusselt(rayleigh) * air_conductivity_w_mk(t_m) / length_m
    mu_a = air_viscosity_pa_s(air_k)
    reynolds = air_density_kgpm3(pressure_pa, air_k) * abs(airspeed_mps) * length_m / mu_a
    forced = forced_nusselt(reynolds, air_prandtl(air_k)) * air_conductivity_w_mk(air_k) / length_m
    return max(natural, forced)


def internal_h_w_m2k(film_k: float, gas_k: float, pressure_pa: float) -> float:
    """The film's convection to the gas inside, Farley's Nu = 0.13 Ra^(1/3), in which the length cancels:
    h_i = 0.13 k (rho^2 g |T_s - T_g| Pr / (T_g mu^2))^(1/3), the properties of air at the gas's temperature, as
    Farley's model has them, with the dynamic viscosity mu (EarthSHAB's code puts the kinematic one there, which
    makes h_i five times smaller at 20 km: docs/gas.md §2)."""
    rho, mu = air_density_kgpm3(pressure_pa, gas_k), air_viscosity_pa_s(gas_k)
    ra_per_l3 = rho * rho * GRAVITY * abs(film_k - gas_k) * air_prandtl(gas_k) / (gas_k * mu * mu)
    return 0.13 * air_conductivity_w_mk(gas_k) * ra_per_l3 ** (1.0 / 3.0)


# --- radiation --------------------------------------------------------------------------------------------------
def effective_absorptivity(absorptivity: float, reflectivity: float) -> float:
    """A translucent film absorbs again what it lets through, after the reflections inside (BLE thermal.py):
    alpha_tot = alpha [1 + tau / (1 - rho)], tau = 1 - alpha - rho its transmissivity."""
    tau = max(0.0, 1.0 - absorptivity - reflectivity)
    return absorptivity * (1.0 + tau / (1.0 - reflectivity))


def ir_absorptivity(at_210k: float, per_k: float, film_k: float) -> float:
    """The film's infrared absorptivity (its emissivity) at its temperature: alpha_IR(T) = alpha_210 + d (T - 210),
    kept within [0, 1] (BLE's PE01 fit)."""
    return min(1.0, max(0.0, at_210k + per_k * (film_k - 210.0)))


@dataclass(frozen=True)
class Light:
    """What shines on the hull: the direct beam (W/m^2 normal to it), the diffuse sky and the albedo (W/m^2 on a
    surface facing the whole sky or the whole Earth), and cos of the sun's angle from the hull's polar axis."""
    direct_w_m2: float = 0.0
    diffuse_w_m2: float = 0.0
    albedo_w_m2: float = 0.0
    sun_cos_axis: float = 1.0


def absorbed_solar_w(alpha_tot: float, light: Light, projected_m2: float, area_m2: float, view_earth: float) -> float:
    """Farley: Q_sun = alpha_tot [I_dir A_proj + I_diff (1 - F) A_s + I_alb F A_s]."""
    return alpha_tot * (light.direct_w_m2 * projected_m2 + light.diffuse_w_m2 * (1.0 - view_earth) * area_m2
                        + light.albedo_w_m2 * view_earth * area_m2)


def absorbed_ir_w(alpha_ir_tot: float, earth_ir_w_m2: float, sky_ir_w_m2: float, area_m2: float,
                  view_earth: float) -> float:
    """Farley: Q_IR = eps [q_E F A_s + q_sky (1 - F) A_s], the film's infrared absorptivity as eps."""
    return alpha_ir_tot * area_m2 * (earth_ir_w_m2 * view_earth + sky_ir_w_m2 * (1.0 - view_earth))


def emitted_ir_w(alpha_ir_tot: float, film_k: float, area_m2: float) -> float:
    """The film's own infrared: eps sigma T_s^4 A_s."""
    return alpha_ir_tot * STEFAN_BOLTZMANN * film_k ** 4 * area_m2
