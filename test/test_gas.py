"""The hull's gas and envelope (aerostat_ros.gas, docs/gas.md): the hull's geometry, Farley's two-node thermal model,
the superpressure from the gas laws, the ballonet's valve, pump and controller; the balances of mass and energy
close; each check with a case that must fail."""

import math
from dataclasses import replace

import numpy as np
import pytest

from aerostat_ros.gas import geometry, pressure, thermal
from aerostat_ros.gas.config import GasConfig, config_refusal
from aerostat_ros.gas.system import (AIR_IN_KG, AIR_OUT_KG, ENTHALPY_IN_J, ENTHALPY_OUT_J, FILM_HEAT_J,
                                          GAS_HEAT_J, Ambient, HullGas)
from aerostat_ros.energy.sun import horizon_dip_rad
from aerostat_ros.model.atmosphere import isa
from aerostat_ros.model.params import preset

HULL = preset("stratospheric")
AIR = isa(HULL.altitude_m)
NOON = thermal.Light(direct_w_m2=1300.0, diffuse_w_m2=30.0, albedo_w_m2=120.0, sun_cos_axis=1.0)
DARK = thermal.Light()


def hull_gas(config=GasConfig(), airspeed_mps=5.0):
    ambient = Ambient(AIR.temperature_k, AIR.pressure_pa, airspeed_mps)
    return HullGas(config, HULL.hull_semi_axis_a_m, HULL.hull_semi_axis_c_m, ambient, HULL.altitude_m), ambient


# --- geometry --------------------------------------------------------------------------------------------------
def test_the_spheroid_is_a_sphere_when_round_and_shows_its_disc_from_above_and_its_edge_from_the_side():
    assert geometry.spheroid_area_m2(5.0, 5.0) == pytest.approx(4.0 * math.pi * 25.0)
    assert geometry.spheroid_volume_m3(5.0, 5.0) == pytest.approx(4.0 / 3.0 * math.pi * 125.0)
    a, c = 18.0, 7.2
    assert geometry.spheroid_area_m2(a, c) < geometry.spheroid_area_m2(a, a)        # flatter, less surface
    assert geometry.spheroid_area_m2(a, 1e-6) == pytest.approx(2.0 * math.pi * a * a, rel=1e-4)   # a disc's 2 sides
    assert geometry.projected_area_m2(a, c, 1.0) == pytest.approx(math.pi * a * a)
    assert geometry.projected_area_m2(a, c, 0.0) == pytest.approx(math.pi * a * c)
    tilted = geometry.projected_area_m2(a, c, math.cos(math.radians(45.0)))
    assert math.pi * a * c < tilted < math.pi * a * a


def test_the_earth_fills_0_4605_of_the_view_at_20_km_and_half_on_the_ground():
    """The reference sheet's figure (F(20 km) = 0.46047, 17.5 km 0.46302); the failing case is another altitude."""
    assert geometry.earth_view_factor(horizon_dip_rad(20_000.0)) == pytest.approx(0.46047, abs=2e-5)
    assert geometry.earth_view_factor(horizon_dip_rad(17_500.0)) == pytest.approx(0.46302, abs=2e-5)
    assert geometry.earth_view_factor(horizon_dip_rad(0.0)) == 0.5


# --- the gas ---------------------------------------------------------------------------------------------------
def test_the_superpressure_of_a_fixed_hull_is_the_ideal_gas_law_at_two_temperatures():
    """By hand: 38 000 mol in 9739 m^3 at 216.65 K and at 240 K, p = n R T / V, less the ambient 5529.29 Pa."""
    n, v, p = 38_000.0, 9739.0, 5529.29
    for t in (216.65, 240.0):
        by_hand = n * 8.3144621 * t / v - p
        volume, dp = pressure.superpressure(n, t, p, v)
        assert volume == v and dp == pytest.approx(by_hand, rel=1e-12)
    cold = pressure.superpressure(n, 216.65, p, v)[1]
    assert pressure.superpressure(n, 240.0, p, v)[1] - cold == pytest.approx(n * 8.3144621 * (240.0 - 216.65) / v)
    assert pressure.superpressure(20_000.0, 216.65, p, v) == pytest.approx((20_000 * 8.3144621 * 216.65 / p, 0.0))


def test_a_stretching_hull_gives_bles_volumes_and_superpressures():
    """The reference sheet's cases of BLE's quadratic (n_He 6830 mol, V0 1804 m^3, k 0.0199 m^3/Pa)."""
    for t, p, volume, dp in ((206.0, 6000.0, 1813.003, 452.43), (226.0, 6000.0, 1824.576, 1033.98),
                             (206.0, 5474.9, 1822.765, 942.98)):
        v, got = pressure.superpressure(6830.0, t, p, 1804.0, 0.0199)
        assert v == pytest.approx(volume, abs=1e-3) and got == pytest.approx(dp, abs=0.01)
        assert v - 1804.0 == pytest.approx(0.0199 * got)
    assert pressure.superpressure(6830.0, 206.0, 6000.0, 1804.0, 0.0)[1] != pytest.approx(452.43, abs=1.0)  # k matters


def test_the_valve_vents_what_an_orifice_passes_and_nothing_without_superpressure():
    """The reference sheet: dp 1000 Pa, p 6000 Pa, T_g 206 K: 0.0119881 kg/s through BLE's 4 cm valve."""
    assert pressure.vent_flow_kg_s(1000.0, 7000.0, 206.0, 0.04, 0.62) == pytest.approx(0.0119881, rel=1e-5)
    assert pressure.vent_flow_kg_s(4000.0, 10000.0, 206.0, 0.04, 0.62) > 2.0 * 0.0119881
    assert pressure.vent_flow_kg_s(0.0, 6000.0, 206.0, 0.04, 0.62) == 0.0


def test_the_pump_moves_more_air_against_less_pressure_and_the_controller_keeps_its_band():
    low = pressure.pump_flow_kg_s(400.0, 300.0, 5529.0, 216.65, 0.34)
    assert low == pytest.approx(5529.0 / (thermal.R_AIR * 216.65) * 0.34 * 400.0 / 300.0)
    assert pressure.pump_flow_kg_s(400.0, 1500.0, 5529.0, 216.65, 0.34) == pytest.approx(low / 5.0)
    band = dict(pump_below_pa=400.0, vent_above_pa=2000.0, hysteresis_pa=100.0)
    assert pressure.ballonet_action(pressure.STAY, 350.0, **band) == pressure.PUMP
    assert pressure.ballonet_action(pressure.PUMP, 450.0, **band) == pressure.PUMP          # on until 100 Pa inside
    assert pressure.ballonet_action(pressure.PUMP, 550.0, **band) == pressure.STAY
    assert pressure.ballonet_action(pressure.STAY, 450.0, **band) == pressure.STAY
    assert pressure.ballonet_action(pressure.STAY, 2050.0, **band) == pressure.VENT
    assert pressure.ballonet_action(pressure.VENT, 1950.0, **band) == pressure.VENT
    assert pressure.ballonet_action(pressure.VENT, 1850.0, **band) == pressure.STAY


# --- the thermal model -----------------------------------------------------------------------------------------
def test_the_internal_convection_is_farleys_consistent_form():
    """The reference sheet's case: T_s 235 K, T_g 230 K, p 5474.9 Pa gives 0.450 W/(m^2 K) with the dynamic
    viscosity (EarthSHAB's code, with the kinematic one, gives 0.089: the figure tells the two apart)."""
    assert thermal.internal_h_w_m2k(235.0, 230.0, 5474.9) == pytest.approx(0.450, rel=0.01)
    assert thermal.internal_h_w_m2k(235.0, 230.0, 5474.9) == pytest.approx(thermal.internal_h_w_m2k(225.0, 230.0,
                                                                                                    5474.9), rel=0.03)
    assert thermal.internal_h_w_m2k(230.0, 230.0, 5474.9) == 0.0


def test_a_translucent_film_absorbs_what_it_lets_through_again():
    """BLE's PE01: alpha 0.01435, rho 0.0291 -> alpha_tot = alpha (1 + tau / (1 - rho)) = 0.02849; an opaque film
    (tau = 0) keeps its alpha."""
    assert thermal.effective_absorptivity(0.01435, 0.0291) == pytest.approx(0.01435 * (1 + 0.95655 / 0.9709))
    assert thermal.effective_absorptivity(0.9, 0.1) == pytest.approx(0.9)


def test_in_the_dark_the_film_cools_with_the_time_constant_its_heat_capacity_and_convection_give():
    """No sun, no infrared, a 10 m/s wind (forced convection, a coefficient that does not depend on the
    temperatures): film and gas start 2 K above the air, so the film first loses heat only to the air, with
    tau_f = m'' c_f / h_e.  At tau_f / 5 its excess is e^(-1/5) of the start; with twice the film's mass (the case
    that must fail) it is e^(-1/10); after 12 h both are at the air's temperature."""
    dark = replace(GasConfig(), film_ir_absorptivity=0.0, film_ir_absorptivity_per_k=0.0, earth_ir_w_m2=0.0)
    heavy = replace(dark, film_areal_mass_kg_m2=2.0 * dark.film_areal_mass_kg_m2)
    excess = {}
    for name, config in (("film", dark), ("heavy", heavy)):
        env, ambient = hull_gas(config, airspeed_mps=10.0)
        env.y[0] = env.y[1] = AIR.temperature_k + 2.0
        h_e = thermal.external_h_w_m2k(AIR.temperature_k + 2.0, AIR.temperature_k, AIR.pressure_pa, 10.0,
                                       env.length_m)
        tau_f = dark.film_areal_mass_kg_m2 * dark.film_specific_heat_j_kgk / h_e
        excess[name] = env.step(tau_f / 5.0, ambient, DARK).film_k - AIR.temperature_k
        if name == "film":
            end = env.step(12 * 3600.0, ambient, DARK)
            assert abs(end.film_k - AIR.temperature_k) < 0.01 and abs(end.gas_k - AIR.temperature_k) < 0.01
    assert excess["film"] == pytest.approx(2.0 * math.exp(-0.2), rel=0.02)
    assert excess["heavy"] == pytest.approx(2.0 * math.exp(-0.1), rel=0.02)


def test_the_sun_warms_the_gas_and_raises_the_superpressure_and_the_night_cools_it():
    env, ambient = hull_gas()
    start = env.report.superpressure_pa
    day = env.step(4 * 3600.0, ambient, NOON)
    assert day.gas_k > AIR.temperature_k + 5.0 and day.superpressure_pa > start + 300.0 and not day.fault
    night = env.step(8 * 3600.0, ambient, DARK)
    assert night.gas_k < AIR.temperature_k and night.superpressure_pa < start and not night.fault


# --- the balances ----------------------------------------------------------------------------------------------
def hot_day_config():
    """A darker film (alpha 0.05), more superpressure and a larger ballonet and valve: the noon sun drives the
    superpressure past the vent band."""
    return replace(GasConfig(), film_solar_absorptivity=0.05, superpressure_initial_pa=1500.0,
                   ballonet_initial_fraction=0.3, ballonet_valve_diameter_m=0.3)


def test_mass_and_energy_are_conserved_through_venting_and_pumping():
    env, ambient = hull_gas(replace(hot_day_config(), ballonet_pump_below_pa=1700.0))   # pumps once cooled
    helium, air0, u0 = env.helium_kg, env.y[2], env.internal_energy_j()
    film0 = env.y[0]
    env.step(3 * 3600.0, ambient, NOON)                    # vents
    env.step(10 * 3600.0, ambient, DARK)                   # cools; pumps when below the band
    y = env.y
    assert y[AIR_OUT_KG] > 10.0 and y[AIR_IN_KG] > 0.0
    assert env.helium_kg == helium
    assert y[2] - air0 == pytest.approx(y[AIR_IN_KG] - y[AIR_OUT_KG], abs=1e-9)
    gas_balance = y[GAS_HEAT_J] + y[ENTHALPY_IN_J] - y[ENTHALPY_OUT_J]
    assert env.internal_energy_j() - u0 == pytest.approx(gas_balance, rel=1e-6, abs=1.0)
    assert env.film_heat_capacity * (y[0] - film0) == pytest.approx(y[FILM_HEAT_J], rel=1e-9, abs=1e-3)
    # the failing case: the enthalpy the air carried is part of the balance
    assert env.internal_energy_j() - u0 != pytest.approx(y[GAS_HEAT_J], rel=1e-3)


def test_a_valve_stuck_shut_at_noon_bursts_the_hull_and_a_working_controller_does_not():
    reports = {}
    for stuck in (False, True):
        env, ambient = hull_gas(hot_day_config())
        env.valve_stuck_shut = stuck
        highest = 0.0
        for _ in range(240):
            r = env.step(60.0, ambient, NOON)
            highest = max(highest, r.superpressure_pa)
            if r.fault:
                break
        reports[stuck] = (r, highest)
    working, highest = reports[False]
    assert not working.fault and highest < hot_day_config().superpressure_burst_pa
    assert working.air_kg < hull_gas(hot_day_config())[0].initial_air_kg and working.lift_change_n > 0.0  # vented
    burst, _ = reports[True]
    assert burst.fault.startswith("hull burst")


def test_a_cold_night_without_a_pump_leaves_the_hull_slack():
    config = replace(GasConfig(), superpressure_initial_pa=300.0, ballonet_pump_below_pa=250.0,
                     ballonet_pump_max_w=0.0, sky_ir_w_m2=0.0, earth_ir_w_m2=100.0)
    env, ambient = hull_gas(config)
    r = env.step(6 * 3600.0, ambient, DARK)
    assert r.fault.startswith("hull slack")
    pumped = hull_gas(replace(config, ballonet_pump_max_w=400.0))
    assert not pumped[0].step(6 * 3600.0, pumped[1], DARK).fault


# --- bad figures -----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name, value, words", [
    ("film_areal_mass_kg_m2", 0.0, "within"), ("film_specific_heat_j_kgk", -1.0, "within"),
    ("superpressure_burst_pa", math.nan, "finite"), ("ballonet_pump_efficiency", math.inf, "finite"),
    ("film_solar_absorptivity", 0.99, "less than nothing"), ("superpressure_min_pa", 3000.0, "below"),
    ("ballonet_vent_above_pa", 300.0, "below"), ("superpressure_initial_pa", 5000.0, "between"),
    ("ballonet_valve_diameter_m", True, "a number"), ("gas_rate_hz", "1", "a number"),
])
def test_a_figure_that_cannot_describe_an_envelope_is_refused_with_its_name(name, value, words):
    values = {**vars(GasConfig()), name: value}
    reason = config_refusal(values)
    assert name in reason and words in reason, reason
    with pytest.raises(ValueError, match=name):
        GasConfig(**values)
    assert config_refusal(vars(GasConfig())) == ""


def test_a_state_that_would_not_be_finite_is_a_fault_and_the_last_good_state_stays():
    env, ambient = hull_gas()
    before = env.y.copy()
    r = env.step(60.0, Ambient(math.nan, AIR.pressure_pa, 5.0), NOON)
    assert "not finite" in r.fault and np.array_equal(env.y, before)
    assert math.isfinite(r.superpressure_pa) and math.isfinite(r.gas_k)


# --- the light and a day -----------------------------------------------------------------------------------------
def test_the_light_on_the_hull_is_the_energy_models_sunlight():
    from aerostat_ros.energy.irradiance import sky_light
    from aerostat_ros.gas.light import light_on_hull

    dip = horizon_dip_rad(HULL.altitude_m)
    overhead = light_on_hull((0.0, 0.0, 1.0), 1.0, AIR.pressure_pa, dip, 1361.0, 0.2)
    assert (overhead.direct_w_m2, overhead.diffuse_w_m2, overhead.albedo_w_m2) == pytest.approx(
        sky_light(1361.0, 1.0, 1.0, AIR.pressure_pa, dip, 0.2))
    assert 1200.0 < overhead.direct_w_m2 < 1361.0 and overhead.sun_cos_axis == pytest.approx(1.0)
    low = light_on_hull((0.0, math.cos(0.2), math.sin(0.2)), 1.0, AIR.pressure_pa, dip, 1361.0, 0.2)
    assert low.sun_cos_axis == pytest.approx(math.sin(0.2)) and low.direct_w_m2 < overhead.direct_w_m2
    night = light_on_hull((0.0, 0.0, -1.0), 1.0, AIR.pressure_pa, dip, 1361.0, 0.2)
    assert (night.direct_w_m2, night.diffuse_w_m2, night.albedo_w_m2) == (0.0, 0.0, 0.0)


def test_a_day_at_30_north_warms_the_gas_by_noon_and_a_polar_night_does_not():
    from aerostat_ros.studies.gas_day import gas_day

    rows, swing = gas_day(HULL, hours=26.0)
    noon = max(rows, key=lambda row: row[2])
    assert swing.superheat_k[1] > 5.0 and swing.superheat_k[0] < 0.0 and noon[1] > 40.0
    assert swing.superpressure_pa[1] - swing.superpressure_pa[0] > 200.0 and not swing.fault
    _, polar = gas_day(HULL, latitude_deg=80.0, start_utc="2026-12-21T00:00:00Z", hours=26.0)
    assert polar.superheat_k[1] < 0.0                      # the failing case: no sun, no superheat
