"""The energy models (aerostat_ros.energy) against published values: NREL SPA's test case and BLE's solar cases,
Kreith-Kreider's transmittance at 20 km, the horizon's dip, the array's power from the hull's geometry, the
battery's charge over a cycle, momentum theory's power, and the thrust an empty battery allows.  Each check has a
case it must fail: the same comparison against a value the model must not give."""

import math
from datetime import datetime, timezone

import numpy as np
import pytest

from aerostat_ros.energy.array import (array_incident_w, array_power_w, cell_temperature_c, hull_array,
                                       plane_of_array_w)
from aerostat_ros.energy.battery import Battery, curve_refusal
from aerostat_ros.energy.clock import iso_utc, start_time_unix_s
from aerostat_ros.energy.config import EnergyConfig, energy_config_from, value_refusal
from aerostat_ros.energy.irradiance import (air_mass, albedo_w_m2, diffuse_w_m2, direct_normal_w_m2,
                                            extraterrestrial_w_m2, transmittance)
from aerostat_ros.energy.params import OCV_CELL_V, OCV_SOC, PARAMS
from aerostat_ros.energy.propulsion import (axial_inflow_mps, electrical_power_w, ideal_power_w,
                                            thrust_scale_for_power, thrusters_power_w)
from aerostat_ros.energy.sun import horizon_dip_rad, solar_position, sun_at, sun_table
from aerostat_ros.energy.system import PowerSystem
from aerostat_ros.model.atmosphere import isa
from aerostat_ros.model.params import preset
from aerostat_ros.sim.engine import SimEngine

US76_20KM_PA = 5529.31          # the pressure the reference sheet's 20 km figures are for


def unix(*parts):
    return datetime(*parts, tzinfo=timezone.utc).timestamp()


# --- the sun ------------------------------------------------------------------------------------------------------
def test_spa_reference_case_of_reda_and_andreas():
    # 2003-10-17 12:30:30 MST (-7 h), Golden, CO; 820 mbar, 11 C, delta T 67 s: zenith 50.11162, azimuth 194.340241
    el, az, r = solar_position([unix(2003, 10, 17, 19, 30, 30)], 39.742476, -105.1786, 1830.14, 82_000.0, 284.15,
                               delta_t_s=67.0)
    assert 90.0 - el[0] == pytest.approx(50.11162, abs=1e-5)
    assert az[0] == pytest.approx(194.340241, abs=1e-5)
    assert r[0] == pytest.approx(0.9965422974, abs=1e-7)
    assert 90.0 - el[0] != pytest.approx(50.11162 + 1e-3, abs=1e-5)       # the case it must fail


@pytest.mark.parametrize("lat, lon, t, el, az, flux", [
    (0.0, 0.0, 1357041600, 67.03, 177.84, 1413.17),
    (37.3861, -122.0828, 1374188880, 49.14, 258.56, 1320.16),
    (-70.0, -105.0, 1358237160, 1.93, 166.82, 1412.20),
    (0.0, 180.0, 1357041600, -67.02, 182.16, 1413.17),
])
def test_ble_solar_cases(lat, lon, t, el, az, flux):
    # BLE's solar_test (NOAA's spreadsheet algorithm, S = 1366 W/m^2): SPA agrees to 0.02 degree; the flux with the
    # same solar constant and SPA's distance to 0.25 % (BLE's distance factor is the first-order 1 + 2 e cos M)
    e, a, r = solar_position([t], lat, lon, 0.0, 101_325.0, 283.15)
    assert e[0] == pytest.approx(el, abs=0.02)
    assert a[0] == pytest.approx(az, abs=0.02)
    assert extraterrestrial_w_m2(1366.0, r[0]) == pytest.approx(flux, rel=2.5e-3)
    assert extraterrestrial_w_m2(1366.0, 1.0) != pytest.approx(flux, rel=2.5e-3)   # without the distance: fails


def test_the_horizon_dips_4_53_degrees_at_20_km():
    assert math.degrees(horizon_dip_rad(20_000.0)) == pytest.approx(4.534, abs=1e-3)
    assert math.degrees(horizon_dip_rad(17_500.0)) == pytest.approx(4.242, abs=1e-3)     # BLE's horizon
    assert horizon_dip_rad(0.0) == 0.0


def test_sunrise_at_20_km_comes_before_the_ground_s():
    # at (0, 0) around the September equinox the sun rises at 20 km (elevation above -4.53 deg) about 18 minutes
    # (4.53 deg at 15 deg an hour) before it crosses the local horizontal
    t0 = unix(2013, 9, 22, 5, 0)
    t = t0 + 20.0 * np.arange(5 * 180)
    el, _, _ = solar_position(t, 0.0, 0.0, 20_000.0, US76_20KM_PA, 216.65)
    up_20km = t[np.argmax(el > -math.degrees(horizon_dip_rad(20_000.0)))]
    up_flat = t[np.argmax(el > 0.0)]
    assert (up_flat - up_20km) / 60.0 == pytest.approx(4.534 / 15.0 * 60.0, abs=1.0)
    assert up_20km < up_flat


def angle_rad(u, v):
    return math.acos(min(1.0, float(np.dot(u, v)) / (np.linalg.norm(u) * np.linalg.norm(v))))


def spa_enu(t, lat, lon):
    el, az, _ = solar_position([t], lat, lon, 20_000.0, US76_20KM_PA, 216.65)
    e, a = np.radians(el[0]), np.radians(az[0])
    return np.array([math.cos(e) * math.sin(a), math.cos(e) * math.cos(a), math.sin(e)])


def test_the_tabulated_sun_is_spa_between_its_nodes():
    t0 = unix(2026, 6, 21, 0, 0)             # at a solstice the sun's path is a small circle: chords show
    table = sun_table(t0, 3600.0, 31.0, 121.4, 20_000.0, US76_20KM_PA, 216.65)
    out = np.zeros(3)
    worst = 0.0
    for t in t0 + np.linspace(0.0, 3600.0, 97):
        sun_at(table.unix_s, table.enu, table.distance_au, t, out)
        worst = max(worst, angle_rad(out, spa_enu(t, 31.0, 121.4)))
    assert worst < 1e-5
    coarse = sun_table(t0, 3600.0, 31.0, 121.4, 20_000.0, US76_20KM_PA, 216.65, spacing_s=3600.0)
    sun_at(coarse.unix_s, coarse.enu, coarse.distance_au, t0 + 1800.0, out)
    assert angle_rad(out, spa_enu(t0 + 1800.0, 31.0, 121.4)) > 1e-4       # nodes an hour apart: the chord shows


# --- the light through the air ----------------------------------------------------------------------------------
@pytest.mark.parametrize("zenith_deg, tau", [(0.0, 0.97999), (30.0, 0.97696), (60.0, 0.96069), (90.0, 0.56110)])
def test_kreith_kreider_transmittance_at_20_km(zenith_deg, tau):
    got = transmittance(air_mass(math.cos(math.radians(zenith_deg)), US76_20KM_PA))
    assert got == pytest.approx(tau, abs=1e-5)
    assert transmittance(air_mass(math.cos(math.radians(zenith_deg)), 101_325.0)) < tau - 0.2   # sea level: not


def test_direct_diffuse_and_albedo_follow_the_sun():
    i0 = 1361.0
    dip = horizon_dip_rad(20_000.0)
    overhead = direct_normal_w_m2(i0, 1.0, US76_20KM_PA, dip)
    assert overhead == pytest.approx(0.97999 * i0, rel=1e-5)
    assert direct_normal_w_m2(i0, math.sin(math.radians(-4.0)), US76_20KM_PA, dip) > 0.0      # above the dip
    assert direct_normal_w_m2(i0, math.sin(math.radians(-5.0)), US76_20KM_PA, dip) == 0.0     # below it
    tau = overhead / i0
    assert diffuse_w_m2(i0, 1.0, tau) == pytest.approx(0.5 * i0 * (1 - tau) / (1 - 1.4 * math.log(tau)))
    assert diffuse_w_m2(i0, -0.01, tau) == 0.0
    assert albedo_w_m2(i0, 0.5, tau, 0.2) == pytest.approx(0.2 * tau * i0 * 0.5)


# --- the array on the hull --------------------------------------------------------------------------------------
UP = np.array([0.0, 0.0, -1.0])


def direct_only(arr, sun_frd):
    return plane_of_array_w(arr.area_m2, arr.normal_frd, np.asarray(sun_frd, float), UP, 1.0, 0.0, 0.0)


def test_a_flat_panel_facing_the_sun_gives_flux_times_area_times_efficiency():
    a = 10.0
    flat = hull_array(a, 1e-3 * a, 1.0)                 # a saucer squashed flat: a disc facing up
    assert flat.total_area_m2 == pytest.approx(math.pi * a * a, rel=1e-3)
    incident = plane_of_array_w(flat.area_m2, flat.normal_frd, UP, UP, 1300.0, 0.0, 0.0)
    power = array_power_w(incident, flat.total_area_m2, 0.2, -0.004, 25.0, 1.0)
    assert power == pytest.approx(1300.0 * math.pi * a * a * 0.2, rel=2e-3)
    assert array_power_w(incident, flat.total_area_m2, 0.2, -0.004, 50.0, 1.0) == pytest.approx(power * 0.9)


@pytest.mark.parametrize("pitch_deg", [10.0, 30.0, 60.0])
def test_a_hull_pitched_away_from_the_sun_loses_what_the_cosine_says(pitch_deg):
    a = 10.0
    flat = hull_array(a, 1e-3 * a, 1.0)
    th = math.radians(pitch_deg)
    sun = np.array([math.sin(th), 0.0, -math.cos(th)])           # the sun overhead, the hull pitched by th
    level = direct_only(flat, UP)
    assert direct_only(flat, sun) == pytest.approx(level * math.cos(th), rel=2e-3)
    assert direct_only(flat, sun) != pytest.approx(level, rel=2e-3)      # the case it must fail


def test_a_sun_on_the_rim_lights_what_the_geometry_says():
    # the stratospheric hull's upper half, the sun in its equatorial plane: the lit half of the upper surface shows
    # the sun half an ellipse, pi a c / 2; overhead, the whole disc, pi a^2
    a, c = 17.98, 7.19
    upper = hull_array(a, c, 1.0)
    assert direct_only(upper, [1.0, 0.0, 0.0]) == pytest.approx(math.pi * a * c / 2.0, rel=1e-3)
    assert direct_only(upper, UP) == pytest.approx(math.pi * a * a, rel=1e-3)
    assert direct_only(upper, [0.0, 0.0, 1.0]) == 0.0              # from below: the lower surface's own shade
    crown = hull_array(a, c, 0.1)                                   # cells near the crown see a low sun less
    assert direct_only(crown, [1.0, 0.0, 0.0]) < 0.1 * direct_only(upper, [1.0, 0.0, 0.0])


@pytest.mark.parametrize("coverage", [0.1, 1.0])
def test_the_arrays_tables_give_its_patch_sum_for_any_sun_and_attitude(coverage):
    a, c = 17.98, 7.19
    arr = hull_array(a, c, coverage)
    rng = np.random.default_rng(1)
    full_sun = 1300.0 * arr.total_area_m2

    def both(table, sun, up):
        summed = plane_of_array_w(arr.area_m2, arr.normal_frd, sun, up, 1300.0, 60.0, 90.0)
        looked_up = array_incident_w(table.direct_response, table.total_area_m2, table.normal_sum_frd, sun, up,
                                     1300.0, 60.0, 90.0)
        return summed, looked_up

    for _ in range(500):
        sun, up = (v / np.linalg.norm(v) for v in rng.normal(size=(2, 3)))
        summed, looked_up = both(arr, sun, up)
        assert looked_up == pytest.approx(summed, abs=1e-4 * full_sun)
    # the failing case: another coverage's tables
    other = hull_array(a, c, 0.5 if coverage < 0.5 else 0.3)
    summed, looked_up = both(other, np.array([0.6, 0.0, -0.8]), UP)
    assert abs(looked_up - summed) > 0.05 * full_sun


def test_the_coverage_is_a_share_of_the_upper_surface():
    a, c = 17.98, 7.19
    e = math.sqrt(1.0 - (c / a) ** 2)
    half_area = math.pi * a * a * (1.0 + (1.0 - e * e) / e * math.atanh(e))      # half an oblate spheroid's area
    assert hull_array(a, c, 1.0).total_area_m2 == pytest.approx(half_area, rel=1e-3)
    assert hull_array(a, c, 0.37).total_area_m2 == pytest.approx(0.37 * half_area, rel=1e-3)
    assert hull_array(a, c, 0.0).total_area_m2 == 0.0
    with pytest.raises(ValueError, match="coverage"):
        hull_array(a, c, 1.5)
    with pytest.raises(ValueError, match="semi-axes"):
        hull_array(-1.0, c, 0.5)


def test_ross_cell_temperature():
    assert cell_temperature_c(-56.5, 800.0, 45.0) == pytest.approx(-56.5 + 25.0)
    assert cell_temperature_c(20.0, 0.0, 45.0) == 20.0


# --- the battery ----------------------------------------------------------------------------------------------------
def battery(**changes):
    c = energy_config_from(changes)
    return Battery(c.battery_capacity_wh, c.battery_cells_series, c.battery_ocv_soc, c.battery_ocv_cell_v,
                   c.battery_internal_resistance_ohm, c.battery_max_charge_c, c.battery_max_discharge_c,
                   c.battery_round_trip_efficiency, c.battery_initial_soc)


def test_the_voltage_curve_is_ardupilots_sitl_table_with_the_sag():
    b = battery(battery_cells_series=3, battery_capacity_wh=100.0, battery_internal_resistance_ohm=0.01)
    assert b.open_circuit_v(1.0) == pytest.approx(3 * 4.173)
    assert b.open_circuit_v(0.5) == pytest.approx(3 * 3.742)
    b.reset(0.5)
    b.step(-b.open_circuit_v() * 10.0 + 1.0, 1.0)           # about 10 A out
    assert b.terminal_v == pytest.approx(b.open_circuit_v() + b.current_a * 0.01, rel=1e-9)
    assert b.current_a == pytest.approx(-10.0, rel=1e-2)
    assert b.terminal_v < b.open_circuit_v()


def test_coulomb_counting_conserves_charge_over_a_cycle():
    b = battery(battery_capacity_wh=1000.0, battery_initial_soc=0.5, battery_round_trip_efficiency=0.9)
    q0 = b.charge_ah
    charged_ah = discharged_ah = 0.0
    for k in range(3600):
        p = 300.0 if k < 1800 else -280.0
        b.step(p, 1.0)
        if b.current_a > 0:
            charged_ah += b.current_a / 3600.0
        else:
            discharged_ah -= b.current_a / 3600.0
    assert b.charge_ah - q0 == pytest.approx(0.9 * charged_ah - discharged_ah, rel=1e-9, abs=1e-12)
    assert b.charge_ah - q0 != pytest.approx(charged_ah - discharged_ah, rel=1e-3)     # the efficiency shows
    c = b.counters
    assert c.energy_in_wh == pytest.approx(150.0, rel=1e-9)
    assert c.energy_out_wh == pytest.approx(140.0, rel=1e-9)


def test_a_full_discharge_at_no_resistance_gives_back_the_capacity():
    b = battery(battery_capacity_wh=500.0, battery_initial_soc=1.0, battery_internal_resistance_ohm=0.0,
                battery_max_discharge_c=100.0)
    for _ in range(20000):
        b.step(-100.0, 1.0)
        if b.empty:
            break
    assert b.counters.energy_out_wh == pytest.approx(500.0, rel=2e-3)
    assert b.soc == 0.0 and b.counters.clamped_empty >= 1 and b.counters.unserved_wh > 0.0


def test_a_full_battery_curtails_and_counts():
    b = battery(battery_capacity_wh=100.0, battery_initial_soc=1.0)
    taken = b.step(500.0, 10.0)
    assert taken == 0.0 and b.soc == 1.0
    assert b.counters.curtailed_wh == pytest.approx(500.0 * 10.0 / 3600.0)
    assert b.counters.clamped_full == 1


def test_the_current_limits_hold():
    b = battery(battery_capacity_wh=1000.0, battery_initial_soc=0.5, battery_max_charge_c=0.5,
                battery_max_discharge_c=1.0)
    b.step(1e6, 1.0)
    assert b.current_a == pytest.approx(b.max_charge_a)
    b.step(-1e6, 1.0)
    assert -b.current_a <= b.max_discharge_a + 1e-12
    assert b.max_discharge_w() <= b.open_circuit_v() * b.max_discharge_a


# --- the propellers -------------------------------------------------------------------------------------------------
RHO_20KM = 0.08891
DISC = math.pi * 2.0 ** 2


@pytest.mark.parametrize("inflow, ideal", [(0.0, 669.0), (5.0, 964.2), (10.0, 1335.2), (25.0, 2667.8)])
def test_momentum_theory_power_with_the_inflow(inflow, ideal):
    assert ideal_power_w(100.0, RHO_20KM, DISC, inflow) == pytest.approx(ideal, abs=0.1)
    assert electrical_power_w(100.0, RHO_20KM, DISC, inflow, 0.6) == pytest.approx(ideal / 0.6, abs=0.2)


def test_static_power_is_t_to_the_1_5_over_sqrt_2_rho_a_and_a_wind_costs_more():
    static = 100.0 ** 1.5 / math.sqrt(2.0 * RHO_20KM * DISC)
    assert ideal_power_w(100.0, RHO_20KM, DISC, 0.0) == pytest.approx(static, rel=1e-12)
    assert ideal_power_w(100.0, RHO_20KM, DISC, 10.0) > 1.9 * static      # the static form would be wrong here
    assert ideal_power_w(100.0, RHO_20KM, DISC, -5.0) == ideal_power_w(100.0, RHO_20KM, DISC, 0.0)
    assert ideal_power_w(0.0, RHO_20KM, DISC, 10.0) == 0.0


def test_a_thruster_pushing_into_the_wind_sees_it_as_inflow():
    tilt = np.array([math.pi / 2, 0.0, 0.0, 0.0])       # thruster 1 (at the nose, e_t = +y) pushes along +y
    inflow = axial_inflow_mps(tilt, [0.0, 7.0, 0.0])    # the hull moving +y through the air at 7 m/s
    assert inflow[0] == pytest.approx(7.0)
    assert inflow[1:] == pytest.approx([0.0, 0.0, 0.0], abs=1e-12)


def test_the_thrust_scale_meets_the_power_available():
    thrust, inflow = np.full(4, 80.0), np.full(4, 5.0)
    full = thrusters_power_w(thrust, inflow, 1.0, RHO_20KM, DISC, 0.6)
    k = thrust_scale_for_power(thrust, inflow, 0.5 * full, RHO_20KM, DISC, 0.6)
    assert thrusters_power_w(thrust, inflow, k, RHO_20KM, DISC, 0.6) == pytest.approx(0.5 * full, rel=1e-9)
    assert 0.0 < k < 1.0
    assert thrust_scale_for_power(thrust, inflow, 2.0 * full, RHO_20KM, DISC, 0.6) == 1.0
    assert thrust_scale_for_power(thrust, inflow, 0.0, RHO_20KM, DISC, 0.6) == 0.0


# --- the parameters --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name, value, says", [
    ("start_time_utc", "yesterday", "ISO 8601"),
    ("start_time_utc", "2026-03-20T00:00:00", "time zone"),
    ("start_time_utc", "", "ISO 8601"),
    ("battery_capacity_wh", math.nan, "finite"),
    ("solar_cell_efficiency", 0.0, "above 0"),
    ("motor_efficiency", math.nan, "finite"),
    ("battery_ocv_cell_v", [3.0, 4.0, 3.9, 4.1, 4.2, 4.3, 4.4, 4.5, 4.6, 4.7, 4.8, 4.9], "rise"),
    ("battery_ocv_soc", [0.0, 1.0], "as many"),
])
def test_bad_values_are_refused_naming_the_parameter(name, value, says):
    reason = value_refusal(name, value, {p.name: p.default for p in PARAMS})
    assert name in reason and says in reason
    with pytest.raises(ValueError, match=name):
        energy_config_from({name: value})


def test_good_values_pass():
    assert value_refusal("start_time_utc", "2026-06-21T12:00:00+08:00") == ""
    assert start_time_unix_s("2026-06-21T12:00:00+08:00") == unix(2026, 6, 21, 4, 0)
    assert iso_utc(unix(2026, 6, 21, 4, 0)) == "2026-06-21T04:00:00Z"
    assert curve_refusal(OCV_SOC, OCV_CELL_V) == ""
    assert energy_config_from({}) == EnergyConfig()


# --- a vehicle's power system and the sim's engine ---------------------------------------------------------------
def stratospheric_system(**changes):
    p = preset("stratospheric")
    return PowerSystem(energy_config_from(changes), p.hull_semi_axis_a_m, p.hull_semi_axis_c_m,
                       p.derived.density_kgpm3, (31.0, 121.4, p.altitude_m))


def test_noon_and_midnight_at_the_equinox():
    ps = stratospheric_system(start_time_utc="2026-03-20T04:00:00Z")          # about local noon at 121.4 E
    zero, still = np.zeros(3), np.zeros(4)
    noon = ps.step(0.0, zero, zero, zero, zero, still, still, still)
    assert noon.sun_elevation_deg == pytest.approx(90.0 - 31.0, abs=0.7)
    assert noon.sun_visible and noon.solar_w > 0.0 and noon.hotel_w == ps.config.hotel_day_w
    night = ps.step(12 * 3600.0, zero, zero, zero, zero, still, still, still)
    assert not night.sun_visible and night.solar_w == 0.0 and night.hotel_w == ps.config.hotel_night_w
    assert night.battery_w == pytest.approx(-night.hotel_w)


def test_an_empty_battery_limits_the_thrust_at_night():
    params = preset("stratospheric")
    engine = SimEngine(params, 50.0, command_timeout_s=1e6, start_armed=True)
    ps = stratospheric_system(start_time_utc="2026-03-20T16:00:00Z", battery_capacity_wh=50.0,   # midnight at 121 E
                              battery_initial_soc=1.0, battery_reserve_soc=0.0, battery_max_discharge_c=100.0)
    engine.attach_power(ps)
    engine.command(engine.joint_names, [0.0] * 4, [60.0] * 4)
    engine.step(50)
    assert ps.report.thrust_scale == 1.0 and engine.actuators.thrust_n[0] > 50.0
    for _ in range(60):
        engine.step(50 * 10)
        if ps.battery.empty:
            break
    assert ps.battery.empty
    engine.step(100)
    assert ps.report.limit_binding and ps.report.thrust_scale == 0.0     # no sun, no charge: no thrust
    assert np.all(engine.actuators.thrust_n < 1e-3)
    assert ps.battery.counters.unserved_wh > 0.0
    assert np.isfinite(ps.battery.soc) and ps.battery.soc == 0.0


def test_a_battery_with_charge_leaves_the_thrust_alone():
    params = preset("stratospheric")
    engine = SimEngine(params, 50.0, command_timeout_s=1e6, start_armed=True)
    engine.attach_power(stratospheric_system(start_time_utc="2026-03-20T16:00:00Z"))
    engine.command(engine.joint_names, [0.0] * 4, [60.0] * 4)
    engine.step(500)
    assert engine.power.report.thrust_scale == 1.0
    assert engine.actuators.thrust_n == pytest.approx([60.0] * 4, rel=1e-3)
    assert engine.power.report.thrusters_w > 0.0


def test_an_unlimited_bus_leaves_the_thrust_and_counts_what_the_battery_could_not_give():
    params = preset("stratospheric")
    engine = SimEngine(params, 50.0, command_timeout_s=1e6, start_armed=True)
    ps = stratospheric_system(start_time_utc="2026-03-20T16:00:00Z", battery_capacity_wh=1.0,
                              battery_max_discharge_c=100.0, power_limits_thrust=False)
    engine.attach_power(ps)
    engine.command(engine.joint_names, [0.0] * 4, [60.0] * 4)
    engine.step(5000)
    assert ps.battery.empty and ps.report.thrust_scale == 1.0
    assert engine.actuators.thrust_n == pytest.approx([60.0] * 4, rel=1e-3)
    assert ps.battery.counters.unserved_wh > 0.0


def test_the_battery_starts_again_on_reset():
    params = preset("stratospheric")
    engine = SimEngine(params, 50.0, command_timeout_s=1e6, start_armed=True)
    engine.attach_power(stratospheric_system(start_time_utc="2026-03-20T16:00:00Z", battery_capacity_wh=100.0))
    engine.command(engine.joint_names, [0.0] * 4, [60.0] * 4)
    engine.step(2000)
    assert engine.power.battery.soc < 0.8
    engine.reset()
    assert engine.power.battery.soc == pytest.approx(0.8)
    assert engine.power.next_due_s == 0.0


def test_isa_density_at_20_km_is_the_reference_sheets():
    assert isa(20_000.0).density_kgpm3 == pytest.approx(RHO_20KM, rel=1e-3)


def test_the_thrust_cap_is_what_the_budget_lets_all_four_make():
    ps = stratospheric_system(start_time_utc="2026-03-20T16:00:00Z", battery_capacity_wh=1000.0,
                              battery_max_discharge_c=1.0, battery_reserve_soc=0.0)     # 1 kW at most, at night
    zero = np.zeros(3)
    r = ps.step(0.0, zero, zero, zero, zero, np.zeros(4), np.zeros(4), np.zeros(4))
    assert 0.0 < r.thrust_cap_n < ps.thrust_max_n
    p = preset("stratospheric")
    at_cap = thrusters_power_w(np.full(4, r.thrust_cap_n), np.zeros(4), 1.0, p.derived.density_kgpm3,
                               ps.disc_area_m2, ps.config.chain_efficiency)
    assert at_cap == pytest.approx(r.available_w, rel=1e-6)
    ample = stratospheric_system(start_time_utc="2026-03-20T16:00:00Z")
    assert ample.step(0.0, zero, zero, zero, zero, np.zeros(4), np.zeros(4), np.zeros(4)).thrust_cap_n == \
        ample.thrust_max_n
