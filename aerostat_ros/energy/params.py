"""The energy models' parameters in one table (docs/energy.md), as sensors/params.py holds the sensors': the start
time that maps sim time to UTC, the sun's constants, the solar array on the hull, the battery, the loads and the
propellers.  ``EnergyConfig`` takes its defaults from here; the sim node declares the table (parameters/sim.py),
and every figure may be set while the sim runs except the start time (a new time of day is a reset)."""

from aerostat_ros.param import Param

# A LiPo cell's open-circuit voltage against its state of charge: rows of ArduPilot's SITL battery table
# (libraries/SITL/SIM_Battery.cpp), 0.01 % to 100 %
OCV_SOC = [0.0001, 0.01, 0.02, 0.0385, 0.1154, 0.1923, 0.3462, 0.50, 0.6538, 0.8077, 0.9615, 1.0]
OCV_CELL_V = [0.01, 2.1, 2.977, 3.091, 3.218, 3.379, 3.588, 3.742, 3.854, 3.987, 4.112, 4.173]

PARAMS = (
    Param("start_time_utc", "2026-03-20T00:00:00Z", "the UTC instant of sim time 0 (ISO 8601, with Z or an offset): "
          "the March equinox of 2026, 08:06 local solar time at the default home, so that runs repeat",
          read_only=True),
    Param("power_limits_thrust", True, "the energy left limits the thrust the thrusters draw (false: an unlimited "
          "bus, as the paper's model; the energy is still counted)"),
    Param("power_rate_hz", 2.0, "how often the energy models step and power/* go out (sim time; at most once a "
          "published frame); the power over a "
          "step is the one at its start", unit="Hz", low=0.1, high=100.0),
    # --- the sun (docs/energy.md §2) --------------------------------------------------------------------------
    Param("solar_constant_w_m2", 1361.0, "total solar irradiance at 1 AU (Kopp & Lean 2011, SORCE/TIM)",
          unit="W/m^2", low=1000.0, high=1500.0),
    Param("ground_albedo", 0.2, "the Earth's albedo under the vehicle (Farley 2005's default)", low=0.0, high=1.0),
    # --- the solar array on the hull (docs/energy.md §3) -------------------------------------------------------
    Param("solar_array_coverage", 0.1, "share of the hull's upper surface the cells cover, from its crown outward "
          "(0.1: 130 m^2 on the stratospheric hull, 35 kW at noon)",
          low=0.0, high=1.0),
    Param("solar_cell_efficiency", 0.227, "cell efficiency at 25 C and 1000 W/m^2 (SunPower back-contact "
          "mono-Si, the cells of Solar Impulse 2: 22.7 %)", low=0.0, high=1.0),
    Param("solar_temperature_coefficient_per_k", -0.0035, "relative change of the cells' power per kelvin above "
          "25 C (PVWatts' gamma; SunPower datasheets give -0.0029 to -0.0038)", unit="1/K", low=-0.02, high=0.0),
    Param("solar_noct_c", 45.0, "the cells' nominal operating temperature, for Ross's cell temperature "
          "(pvlib.temperature.ross)", unit="degC", low=20.0, high=100.0),
    Param("mppt_efficiency", 0.97, "the maximum-power-point tracker's efficiency", low=0.0, high=1.0),
    # --- the battery (docs/energy.md §4) --------------------------------------------------------------------
    Param("battery_capacity_wh", 30000.0, "the pack's energy when full (120 kg of cells at 250 Wh/kg)",
          unit="Wh", low=1.0, high=1.0e7),
    Param("battery_cells_series", 14, "cells in series (a 14 s pack: 58.4 V full, 52 V mean)", low=1, high=1000),
    Param("battery_ocv_soc", OCV_SOC, "the open-circuit voltage curve's states of charge, rising, 0..1",
          low=0.0, high=1.0, min_size=2),
    Param("battery_ocv_cell_v", OCV_CELL_V, "one cell's open-circuit voltage at those states of charge, "
          "rising (ArduPilot SITL's LiPo table)", unit="V", low=0.0, high=10.0, min_size=2),
    Param("battery_internal_resistance_ohm", 0.01, "the pack's internal resistance (terminal voltage = open-circuit "
          "voltage - current x this)", unit="ohm", low=0.0, high=100.0),
    Param("battery_max_charge_c", 0.5, "largest charging current, in capacities per hour (C)", unit="1/h",
          low=0.001, high=100.0),
    Param("battery_max_discharge_c", 2.0, "largest discharging current, in capacities per hour (C)", unit="1/h",
          low=0.001, high=100.0),
    Param("battery_round_trip_efficiency", 0.95, "the share of the charge put in that can be taken out again "
          "(coulombic, on charging; the internal resistance's loss comes on top)", low=0.0, high=1.0),
    Param("battery_initial_soc", 0.8, "state of charge at start and after a reset", low=0.0, high=1.0),
    Param("battery_reserve_soc", 0.1, "below this state of charge the battery serves the hotel loads alone: the "
          "thrusters get only the solar power left over", low=0.0, high=1.0),
    # --- the loads (docs/energy.md §5) ------------------------------------------------------------------------
    Param("hotel_day_w", 250.0, "avionics and payload by day (the sun above the visible horizon)", unit="W",
          low=0.0, high=1.0e6),
    Param("hotel_night_w", 300.0, "avionics, payload and heaters by night", unit="W", low=0.0, high=1.0e6),
    Param("propeller_diameter_m", 4.0, "each thruster's propeller diameter (its actuator disc)", unit="m",
          low=0.01, high=100.0),
    Param("propeller_efficiency", 0.7, "the propeller's power against momentum theory's ideal (figure of merit at "
          "rest, propulsive efficiency ratio in a flow)", low=0.0, high=1.0),
    Param("motor_efficiency", 0.9, "the motor's efficiency", low=0.0, high=1.0),
    Param("esc_efficiency", 0.97, "the speed controller's efficiency", low=0.0, high=1.0),
)

NAMES = tuple(p.name for p in PARAMS)
# the figures that must be above 0 (ROS's ranges are closed: 0 passes them)
POSITIVE = ("solar_cell_efficiency", "mppt_efficiency", "battery_round_trip_efficiency", "propeller_efficiency",
            "motor_efficiency", "esc_efficiency")
