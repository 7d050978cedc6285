"""The gas in the hull and the air the ballonet moves: the pressure from the gas laws, the superpressure, the
valve's and the pump's flows and the pump's power, and the controller that keeps the superpressure in its band.
One function per formula; docs/gas.md §3-4 gives each with its source."""

from __future__ import annotations

import math

from .thermal import GAS_CONSTANT, MOLAR_MASS_AIR, MOLAR_MASS_HELIUM, R_AIR

STAY, PUMP, VENT = 0, 1, 2                 # what the ballonet does


def moles(helium_kg: float, air_kg: float) -> float:
    """n = m_He / M_He + m_air / M_air."""
    return helium_kg / MOLAR_MASS_HELIUM + air_kg / MOLAR_MASS_AIR


def superpressure(n_mol: float, gas_k: float, ambient_pa: float, volume_m3: float, elasticity_m3_pa: float = 0.0):
    """(volume m^3, superpressure Pa) of n moles at T_g in a hull of design volume V0 (BLE's
    calculate_superpressure_and_volume).  V_u = n R T / p is the volume the gas would take at the ambient pressure:
    at or below V0 the hull is slack (V = V_u, dp = 0).  Above it the hull stretches, V = V0 + k dp, and
    p_gas = n R T / V; eliminating dp, V^2 - (V0 - k p) V - k p V_u = 0, its positive root, and dp = p V_u / V - p.
    A hull of fixed volume (k = 0) has V = V0 and dp = n R T / V0 - p, the ideal gas law itself."""
    v_free = n_mol * GAS_CONSTANT * gas_k / ambient_pa
    if v_free <= volume_m3:
        return v_free, 0.0
    k = elasticity_m3_pa
    if k <= 0.0:
        return volume_m3, ambient_pa * v_free / volume_m3 - ambient_pa
    b = volume_m3 - k * ambient_pa
    v = 0.5 * (b + math.sqrt(b * b + 4.0 * k * ambient_pa * v_free))
    return v, ambient_pa * v_free / v - ambient_pa


def vent_flow_kg_s(superpressure_pa: float, inside_pa: float, gas_k: float, diameter_m: float,
                   discharge_coefficient: float) -> float:
    """Air out through the valve, an orifice (BLE balloon.py): m' = C_d A sqrt(2 dp rho_in), rho_in = p_in / (R_air
    T_g); none at or below zero superpressure."""
    if superpressure_pa <= 0.0:
        return 0.0
    area = math.pi * diameter_m * diameter_m / 4.0
    return discharge_coefficient * area * math.sqrt(2.0 * superpressure_pa * inside_pa / (R_AIR * gas_k))


def pump_flow_kg_s(power_w: float, superpressure_pa: float, ambient_pa: float, air_k: float,
                   efficiency: float) -> float:
    """Air in, by the pump at an electrical power P: its air power, the volume flow times the pressure it raises
    the air by, is eta P, so m' = rho_a eta P / dp (a fan's power law; dp at least 1 Pa, so that a hull that is
    slack fills at a finite rate)."""
    return air_density(ambient_pa, air_k) * efficiency * power_w / max(superpressure_pa, 1.0)


def air_density(pressure_pa: float, t_k: float) -> float:
    return pressure_pa / (R_AIR * t_k)


def ballonet_action(previous: int, superpressure_pa: float, pump_below_pa: float, vent_above_pa: float,
                    hysteresis_pa: float) -> int:
    """The pressure controller: pump below the band, vent above it, each until the superpressure is the
    hysteresis inside the band; in the band, what it was doing, until that point is reached."""
    if superpressure_pa < pump_below_pa:
        return PUMP
    if superpressure_pa > vent_above_pa:
        return VENT
    if previous == PUMP and superpressure_pa < pump_below_pa + hysteresis_pa:
        return PUMP
    if previous == VENT and superpressure_pa > vent_above_pa - hysteresis_pa:
        return VENT
    return STAY
