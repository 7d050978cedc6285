"""One hull's gas and envelope stepped on its own clock: the film's and the gas's temperatures (thermal.py), the
superpressure (gas.py), the ballonet's air, the pump and the valve under their controller, the pump's power, the
lift the moved air changes, and the faults: a hull burst or slack, a state not finite.  docs/gas.md §5.

The state advances by classical Runge-Kutta at ``gas_rate_hz``, the ballonet's action decided at the start of
each step and held through it.  Beside the temperatures and the air, the integrator carries the heat and the mass
that crossed each boundary, so that the tests can close the balances: the air's mass changes by the flows, the
gas's internal energy by the heat from the film and the enthalpy the air carried in and out."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import geometry, pressure, thermal
from .config import GasConfig

FILM_K, GAS_K, AIR_KG, FILM_HEAT_J, GAS_HEAT_J, ENTHALPY_IN_J, ENTHALPY_OUT_J, AIR_IN_KG, AIR_OUT_KG = range(9)
STATE_SIZE = 9


@dataclass(frozen=True)
class Ambient:
    """The air around the hull: its temperature, its pressure and the hull's airspeed."""
    temperature_k: float
    pressure_pa: float
    airspeed_mps: float = 0.0


@dataclass
class GasReport:
    """The gas and envelope after a step, for the topics, the studies and the engine."""
    film_k: float
    gas_k: float
    superpressure_pa: float
    volume_m3: float
    helium_kg: float
    air_kg: float
    action: int                     # pressure.STAY, PUMP or VENT
    pump_w: float
    lift_change_n: float            # the buoyancy less the weight, against the start (air moved, a slack hull)
    warning: str                    # '' or the limit the superpressure is near
    fault: str                      # '' or the limit crossed, or a state not finite


class HullGas:
    """The gas and envelope of one hull (semi-axes a, c), trimmed at the start: the gas at the air's temperature, the
    ballonet's share of the volume and the superpressure the config gives, which fixes the helium."""

    def __init__(self, config: GasConfig, a_m: float, c_m: float, ambient: Ambient, altitude_m: float,
                 elasticity_m3_pa: float = 0.0):
        from aerostat_ros.energy.sun import horizon_dip_rad

        self.config = config
        self.a_m, self.c_m = a_m, c_m
        self.volume_m3 = geometry.spheroid_volume_m3(a_m, c_m)
        self.area_m2 = geometry.spheroid_area_m2(a_m, c_m)
        self.length_m = 2.0 * a_m                         # the diameter the air flows across
        self.view_earth = geometry.earth_view_factor(horizon_dip_rad(altitude_m))
        self.film_heat_capacity = config.film_areal_mass_kg_m2 * self.area_m2 * config.film_specific_heat_j_kgk
        self.elasticity_m3_pa = elasticity_m3_pa
        self.alpha_solar = thermal.effective_absorptivity(config.film_solar_absorptivity, config.film_reflectivity)
        t, p = ambient.temperature_k, ambient.pressure_pa
        n_total = (p + config.superpressure_initial_pa) * self.volume_m3 / (thermal.GAS_CONSTANT * t)
        f = config.ballonet_initial_fraction
        self.helium_kg = (1.0 - f) * n_total * thermal.MOLAR_MASS_HELIUM
        self.initial_air_kg = f * n_total * thermal.MOLAR_MASS_AIR
        self.reset(ambient)

    def reset(self, ambient: Ambient):
        self.y = np.zeros(STATE_SIZE)
        self.y[FILM_K] = self.y[GAS_K] = ambient.temperature_k
        self.y[AIR_KG] = self.initial_air_kg
        self.action = pressure.STAY
        self.valve_stuck_shut = False                     # a fault injected: the valve does not open
        self.report = self._report(ambient, pressure.STAY, 0.0)

    # --- the physics ---------------------------------------------------------------------------------------------
    def pressure(self, gas_k: float, air_kg: float, ambient_pa: float) -> tuple:
        """(volume m^3, superpressure Pa) of the gas at its temperature."""
        return pressure.superpressure(pressure.moles(self.helium_kg, air_kg), gas_k, ambient_pa, self.volume_m3,
                                 self.elasticity_m3_pa)

    def flows(self, action: int, y, ambient: Ambient) -> tuple:
        """(air in kg/s, air out kg/s, the pump's electrical power W) of an action at the state y."""
        c = self.config
        _, dp = self.pressure(y[GAS_K], y[AIR_KG], ambient.pressure_pa)
        if action == pressure.PUMP and c.ballonet_pump_max_w > 0.0:
            return (pressure.pump_flow_kg_s(c.ballonet_pump_max_w, dp, ambient.pressure_pa, ambient.temperature_k,
                                       c.ballonet_pump_efficiency), 0.0, c.ballonet_pump_max_w)
        if action == pressure.VENT and not self.valve_stuck_shut and y[AIR_KG] > 0.0:
            return (0.0, pressure.vent_flow_kg_s(dp, ambient.pressure_pa + dp, y[GAS_K], c.ballonet_valve_diameter_m,
                                            c.ballonet_valve_discharge_coefficient), 0.0)
        return 0.0, 0.0, 0.0

    def derivatives(self, y, action: int, ambient: Ambient, light: thermal.Light) -> np.ndarray:
        """dy/dt: Farley's film and gas equations, with the ballonet's air and the accumulated heat and mass.
        Film: C_f dT_s/dt = Q_sun + Q_IR - Q_emit - h_e A (T_s - T_a) - h_i A (T_s - T_g).
        Gas (helium and the ballonet's air at T_g, fixed volume): C_g dT_g/dt = Q_int + m'_in (c_p T_a - c_v T_g)
        - m'_out R T_g, from dU/dt = Q_int + c_p T_a m'_in - c_p T_g m'_out with U = C_g T_g."""
        c = self.config
        t_s, t_g, air = y[FILM_K], y[GAS_K], max(y[AIR_KG], 0.0)
        _, dp = self.pressure(t_g, air, ambient.pressure_pa)
        inside_pa = ambient.pressure_pa + dp
        alpha_ir = thermal.effective_absorptivity(
            thermal.ir_absorptivity(c.film_ir_absorptivity, c.film_ir_absorptivity_per_k, t_s), c.film_reflectivity)
        projected = geometry.projected_area_m2(self.a_m, self.c_m, light.sun_cos_axis)
        q_in = (thermal.absorbed_solar_w(self.alpha_solar, light, projected, self.area_m2, self.view_earth)
                + thermal.absorbed_ir_w(alpha_ir, c.earth_ir_w_m2, c.sky_ir_w_m2, self.area_m2, self.view_earth))
        q_out = (thermal.emitted_ir_w(alpha_ir, t_s, self.area_m2)
                 + thermal.external_h_w_m2k(t_s, ambient.temperature_k, ambient.pressure_pa, ambient.airspeed_mps,
                                            self.length_m) * self.area_m2 * (t_s - ambient.temperature_k))
        q_int = thermal.internal_h_w_m2k(t_s, t_g, inside_pa) * self.area_m2 * (t_s - t_g)
        m_in, m_out, _ = self.flows(action, y, ambient)
        gas_capacity = self.helium_kg * thermal.CV_HELIUM + air * thermal.CV_AIR
        enthalpy_in = m_in * thermal.CP_AIR * ambient.temperature_k
        enthalpy_out = m_out * thermal.CP_AIR * t_g
        d = np.zeros(STATE_SIZE)
        d[FILM_K] = (q_in - q_out - q_int) / self.film_heat_capacity
        d[GAS_K] = (q_int + enthalpy_in - enthalpy_out - thermal.CV_AIR * t_g * (m_in - m_out)) / gas_capacity
        d[AIR_KG] = m_in - m_out
        d[FILM_HEAT_J] = q_in - q_out - q_int
        d[GAS_HEAT_J] = q_int
        d[ENTHALPY_IN_J], d[ENTHALPY_OUT_J] = enthalpy_in, enthalpy_out
        d[AIR_IN_KG], d[AIR_OUT_KG] = m_in, m_out
        return d

    # --- stepping ------------------------------------------------------------------------------------------------
    def step(self, dt_s: float, ambient: Ambient, light: thermal.Light) -> GasReport:
        """Advance dt_s in steps of at most 1 / gas_rate_hz; the report after.  A state that would not be
        finite is not taken: the last good one stays and the report's fault says so."""
        h_max = 1.0 / self.config.gas_rate_hz
        n = max(1, math.ceil(dt_s / h_max - 1e-9))
        h = dt_s / n
        c = self.config
        pump_w = 0.0
        for _ in range(n):
            dp = self.report.superpressure_pa
            self.action = pressure.ballonet_action(self.action, dp, c.ballonet_pump_below_pa, c.ballonet_vent_above_pa,
                                              c.ballonet_hysteresis_pa)
            y = self.y
            k1 = self.derivatives(y, self.action, ambient, light)
            k2 = self.derivatives(y + 0.5 * h * k1, self.action, ambient, light)
            k3 = self.derivatives(y + 0.5 * h * k2, self.action, ambient, light)
            k4 = self.derivatives(y + h * k3, self.action, ambient, light)
            y_new = y + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            if not np.all(np.isfinite(y_new)) or y_new[FILM_K] <= 0.0 or y_new[GAS_K] <= 0.0:
                self.report.fault = "envelope state not finite: the last good one is kept"
                return self.report
            y_new[AIR_KG] = max(y_new[AIR_KG], 0.0)
            pump_w = self.flows(self.action, y, ambient)[2]
            self.y = y_new
            self.report = self._report(ambient, self.action, pump_w)
            if self.report.fault:
                break
        return self.report

    def _report(self, ambient: Ambient, action: int, pump_w: float) -> GasReport:
        c, y = self.config, self.y
        volume, dp = self.pressure(y[GAS_K], y[AIR_KG], ambient.pressure_pa)
        rho_a = pressure.air_density(ambient.pressure_pa, ambient.temperature_k)
        lift = (rho_a * (volume - self.volume_m3) - (y[AIR_KG] - self.initial_air_kg)) * thermal.GRAVITY
        fault = warning = ""
        if dp > c.superpressure_burst_pa:
            fault = f"hull burst: superpressure {dp:.0f} Pa above the burst limit {c.superpressure_burst_pa:g} Pa"
        elif dp < c.superpressure_min_pa:
            fault = f"hull slack: superpressure {dp:.0f} Pa below the minimum {c.superpressure_min_pa:g} Pa"
        elif dp > c.superpressure_burst_pa - c.superpressure_warn_margin_pa:
            warning = f"superpressure {dp:.0f} Pa near the burst limit {c.superpressure_burst_pa:g} Pa"
        elif dp < c.superpressure_min_pa + c.superpressure_warn_margin_pa:
            warning = f"superpressure {dp:.0f} Pa near the slack limit {c.superpressure_min_pa:g} Pa"
        return GasReport(float(y[FILM_K]), float(y[GAS_K]), float(dp), float(volume), self.helium_kg,
                              float(y[AIR_KG]), action, pump_w, float(lift), warning, fault)

    def internal_energy_j(self) -> float:
        """U = (m_He c_v,He + m_air c_v,air) T_g."""
        return (self.helium_kg * thermal.CV_HELIUM + self.y[AIR_KG] * thermal.CV_AIR) * self.y[GAS_K]
