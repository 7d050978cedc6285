"""One vehicle's power system (docs/energy.md): the sun where the vehicle is, the array on its hull, the hotel
loads and the thrusters' draw, the battery between them, and the thrust the energy left allows.  ROS-free: the
sim's engine steps it on its clock (sim/engine.py) and a study steps it alone.

Each step takes the state at its start and holds the power over its length (``power_rate_hz``: 2 Hz by default,
while the battery's charge changes by a part in 10^4 a second at most).  The thrust limit it leaves applies to the
thrusters until the next step:
- above the reserve, the thrusters may draw the array's power less the hotel loads plus the most the battery can
  give;
- at or below ``battery_reserve_soc``, only the array's power left over after the hotel loads (the battery keeps
  the avionics through the night);
- empty, the same, and a hotel load the array cannot carry is unserved (counted);
The same budget gives the allocator its thrust cap (``thrust_cap_n``): the largest thrust all four thrusters
may make at once within it, so that it shares out a request the energy can pay for (power/flow carries it).
- with ``power_limits_thrust`` false, never: the bus is unlimited, as the paper's model, and the energy drawn past
  what the battery can give is counted as unserved."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aerostat_ros.frames import ned_to_geodetic
from aerostat_ros.model.atmosphere import isa_temperature_pressure
from aerostat_ros.model.dynamics import rotation_body_to_earth

from .array import array_power_w, cell_temperature_c, hull_array, plane_of_array_w
from .battery import Battery
from .config import EnergyConfig
from .irradiance import albedo_w_m2, diffuse_w_m2, direct_normal_w_m2, extraterrestrial_w_m2, sun_visible
from .propulsion import axial_inflow_into, thrust_scale_for_power, thrusters_power_w
from .sun import horizon_dip_rad, sun_at, sun_table

SUN_TABLE_SPAN_S = 3600.0          # the sun is tabulated an hour ahead, at the vehicle's place then
KELVIN_AT_0_C = 273.15
FRD_UP = np.array([0.0, 0.0, -1.0])


@dataclass
class PowerReport:
    """The figures of the last step."""
    unix_s: float = math.nan
    sun_frd: tuple = (0.0, 0.0, 0.0)          # unit vector toward the sun, body frame
    sun_elevation_deg: float = math.nan
    sun_visible: bool = False
    direct_w_m2: float = 0.0                  # the beam on a surface facing the sun
    diffuse_w_m2: float = 0.0
    albedo_w_m2: float = 0.0
    incident_w: float = 0.0                   # the light on the cells
    cell_temperature_c: float = math.nan
    solar_w: float = 0.0                      # out of the tracker
    hotel_w: float = 0.0
    thrusters_w: float = 0.0
    battery_w: float = 0.0                    # at its terminals, > 0 charging
    curtailed_w: float = 0.0                  # the array's power no one took (battery full or at its limit)
    unserved_w: float = 0.0                   # loads the battery and the array could not carry
    available_w: float = math.inf             # what the thrusters may draw until the next step
    thrust_scale: float = 1.0                 # the share of each commanded thrust they get
    limit_binding: bool = False
    thrust_cap_n: float = math.inf            # the largest thrust all four may make at once within available_w
    soc: float = math.nan                     # the battery's state of charge after the step
    solar_wh: float = 0.0                     # the energies since the reset: the array's out of the tracker,
    hotel_wh: float = 0.0                     # the hotel loads', the thrusters'
    thrusters_wh: float = 0.0


class PowerSystem:
    """The energy models of one vehicle on a hull of semi-axes a, c, its NED origin at ``home`` (lat, lon, alt)."""

    def __init__(self, config: EnergyConfig, hull_a_m: float, hull_c_m: float, density_kgpm3: float, home,
                 thrust_max_n: float = 100.0):
        self.hull = (float(hull_a_m), float(hull_c_m))
        self.thrust_max_n = float(thrust_max_n)
        self.density_kgpm3 = float(density_kgpm3)
        self.home = tuple(float(v) for v in home)
        self.battery = None
        self.configure(config)
        self.reset()

    def configure(self, config: EnergyConfig):
        """New figures from now; the state of charge is kept (the battery's charge rescaled to a new capacity)."""
        soc = self.battery.soc if self.battery is not None else None
        counters = self.battery.counters if self.battery is not None else None
        self.config = c = config
        self.start_unix_s = c.start_unix_s
        self.array = hull_array(*self.hull, c.solar_array_coverage)
        self.disc_area_m2 = math.pi * c.propeller_diameter_m ** 2 / 4.0
        self.battery = Battery(c.battery_capacity_wh, c.battery_cells_series, c.battery_ocv_soc, c.battery_ocv_cell_v,
                               c.battery_internal_resistance_ohm, c.battery_max_charge_c, c.battery_max_discharge_c,
                               c.battery_round_trip_efficiency, c.battery_initial_soc)
        if soc is not None:
            self.battery.reset(soc)
            self.battery.counters = counters
        self.period_s = 1.0 / c.power_rate_hz

    def reset(self):
        """The battery back to its initial charge, the counts to zero, the limit off, the sun looked up again."""
        self.battery.reset()
        self.battery.counters = type(self.battery.counters)()
        self.report = PowerReport()
        self.next_due_s = 0.0
        self._table = None
        self._sun_enu = np.zeros(3)
        self._inflow = np.zeros(4)

    def restart_clock(self, t_s: float = 0.0):
        """The next step is due at ``t_s`` (a sim whose clock went back)."""
        self.next_due_s = t_s
        self._table = None

    @property
    def thrust_scale(self) -> float:
        return self.report.thrust_scale

    def _sun(self, unix_s, position_ned_m, alt, pressure_pa, temperature_k):
        """The sun now from the table, tabulated again (an hour ahead, where the vehicle is then) when it ends."""
        if self._table is None or not self._table.covers(unix_s):
            lat, lon, _ = ned_to_geodetic(position_ned_m, *self.home)
            self._table = sun_table(unix_s, SUN_TABLE_SPAN_S, lat, lon, alt, pressure_pa, temperature_k)
        t = self._table
        distance = sun_at(t.unix_s, t.enu, t.distance_au, unix_s, self._sun_enu)
        return self._sun_enu, distance

    def step(self, t_s, position_ned_m, euler_rad, velocity_frd_mps, wind_ned_mps, thrust_n, tilt_rad,
             commanded_thrust_n) -> PowerReport:
        """One step from sim time t_s, over the period to the next: the state then (position NED from home, Euler
        angles, body velocity, the wind, the actual thrusts and tilts), and the thrusts commanded (the limit is set
        for them)."""
        c, b = self.config, self.battery
        dt = self.period_s
        hours = dt / 3600.0
        alt = self.home[2] - float(position_ned_m[2])                  # the model's flat Earth, as its air
        temperature_k, pressure_pa = isa_temperature_pressure(min(max(alt, -4000.0), 79000.0))
        unix_s = self.start_unix_s + t_s
        sun_enu, distance = self._sun(unix_s, position_ned_m, alt, pressure_pa, temperature_k)
        r_bn = rotation_body_to_earth(*euler_rad).T                    # NED -> body
        sun_frd = r_bn @ np.array([sun_enu[1], sun_enu[0], -sun_enu[2]])
        up_frd = r_bn @ np.array([0.0, 0.0, -1.0])
        sin_el, dip = float(sun_enu[2]), horizon_dip_rad(alt)
        visible = sun_visible(sin_el, dip)
        i0 = extraterrestrial_w_m2(c.solar_constant_w_m2, distance)
        direct = direct_normal_w_m2(i0, sin_el, pressure_pa, dip)
        tau = direct / i0 if i0 > 0.0 else 0.0
        diffuse = diffuse_w_m2(i0, sin_el, tau)
        albedo = albedo_w_m2(i0, sin_el, tau, c.ground_albedo)
        incident = plane_of_array_w(self.array.area_m2, self.array.normal_frd, sun_frd, up_frd, direct, diffuse,
                                    albedo)
        area = self.array.total_area_m2
        cell_c = cell_temperature_c(temperature_k - KELVIN_AT_0_C, incident / area if area > 0 else 0.0,
                                    c.solar_noct_c)
        solar = array_power_w(incident, area, c.solar_cell_efficiency, c.solar_temperature_coefficient_per_k, cell_c,
                              c.mppt_efficiency)
        hotel = c.hotel_day_w if visible else c.hotel_night_w
        airspeed_frd = np.asarray(velocity_frd_mps, float) - r_bn @ np.asarray(wind_ned_mps, float)
        inflow = self._inflow
        axial_inflow_into(np.ascontiguousarray(tilt_rad, dtype=float), airspeed_frd, inflow)
        thrust = np.ascontiguousarray(thrust_n, dtype=float)
        thrusters = thrusters_power_w(thrust, inflow, 1.0, self.density_kgpm3, self.disc_area_m2, c.chain_efficiency)
        net = solar - hotel - thrusters
        battery_w = b.step(net, dt)
        curtailed = max(net - battery_w, 0.0)
        unserved = max(battery_w - net, 0.0)
        spare = solar - hotel
        available = spare + b.max_discharge_w() if b.soc > c.battery_reserve_soc else max(spare, 0.0)
        commanded = np.ascontiguousarray(commanded_thrust_n, dtype=float)
        scale = (thrust_scale_for_power(commanded, inflow, available, self.density_kgpm3, self.disc_area_m2,
                                        c.chain_efficiency) if c.power_limits_thrust else 1.0)
        full = np.full(4, self.thrust_max_n)
        cap = (self.thrust_max_n * thrust_scale_for_power(full, inflow, available, self.density_kgpm3,
                                                          self.disc_area_m2, c.chain_efficiency)
               if c.power_limits_thrust else self.thrust_max_n)
        last = self.report
        self.report = PowerReport(
            unix_s=unix_s, sun_frd=tuple(sun_frd.tolist()),
            sun_elevation_deg=math.degrees(math.asin(min(max(sin_el, -1.0), 1.0))), sun_visible=bool(visible),
            direct_w_m2=direct, diffuse_w_m2=diffuse, albedo_w_m2=albedo, incident_w=incident,
            cell_temperature_c=cell_c, solar_w=solar, hotel_w=hotel, thrusters_w=thrusters, battery_w=battery_w,
            curtailed_w=curtailed, unserved_w=unserved, available_w=available, thrust_scale=scale,
            limit_binding=scale < 1.0, thrust_cap_n=cap, soc=b.soc, solar_wh=last.solar_wh + solar * hours,
            hotel_wh=last.hotel_wh + hotel * hours, thrusters_wh=last.thrusters_wh + thrusters * hours)
        self.next_due_s = t_s + dt
        return self.report
