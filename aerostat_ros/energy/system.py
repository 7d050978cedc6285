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

from numba import njit

from aerostat_ros.frames import ned_to_geodetic
from aerostat_ros.model.atmosphere import isa_temperature_pressure
from aerostat_ros.model.kernel import rotation

from .array import array_incident_w, array_power_w, cell_temperature_c, hull_array
from .battery import BC_CAPACITY_AH, BS_CHARGE_AH, Battery, battery_step, max_discharge_w
from .config import EnergyConfig
from .irradiance import sky_light, sun_visible
from .propulsion import axial_inflow_into, thrust_scale_for_power, thrusters_power_w
from .sun import horizon_dip_rad, sun_at, sun_table

SUN_TABLE_SPAN_S = 3600.0          # the sun is tabulated an hour ahead, at the vehicle's place then
KELVIN_AT_0_C = 273.15

# the figures the compiled step reads (pack_figures), and what it gives back (a PowerReport's, by these indices)
(F_SOLAR_CONSTANT_W_M2, F_GROUND_ALBEDO, F_CELL_EFFICIENCY, F_GAMMA_PER_K, F_NOCT_C, F_MPPT_EFFICIENCY, F_HOTEL_DAY_W,
 F_HOTEL_NIGHT_W, F_DENSITY_KGPM3, F_DISC_AREA_M2, F_CHAIN_EFFICIENCY, F_RESERVE_SOC, F_LIMITS_THRUST,
 F_THRUST_MAX_N) = range(14)
F_SIZE = 14
(R_SUN_VISIBLE, R_DIRECT_W_M2, R_DIFFUSE_W_M2, R_ALBEDO_W_M2, R_INCIDENT_W, R_CELL_C, R_SOLAR_W, R_HOTEL_W,
 R_THRUSTERS_W, R_BATTERY_W, R_CURTAILED_W, R_UNSERVED_W, R_AVAILABLE_W, R_THRUST_SCALE, R_THRUST_CAP_N) = range(15)
R_SIZE = 15
STEP_WORK_SIZE = 10          # power_step's scratch: the up direction and the airspeed (body frame), four thrusts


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
        self.battery = battery_of(c)
        if soc is not None:
            self.battery.reset(soc)
            self.battery.counters = counters
        self.period_s = 1.0 / c.power_rate_hz
        self.figures = pack_figures(c, self.density_kgpm3, self.thrust_max_n)

    def reset(self):
        """The battery back to its initial charge, the counts to zero, the limit off, the sun looked up again."""
        self.battery.reset()
        self.battery.counters = type(self.battery.counters)()
        self.report = PowerReport()
        self.next_due_s = 0.0
        self._table = None
        self._sun_enu = np.zeros(3)
        self._inflow = np.zeros(4)
        self._sun_frd = np.zeros(3)
        self._out = np.zeros(R_SIZE)
        self._work = np.zeros(STEP_WORK_SIZE)

    def restart_clock(self, t_s: float = 0.0):
        """The next step is due at ``t_s`` (a sim whose clock went back)."""
        self.next_due_s = t_s
        self._table = None

    @property
    def disc_area_m2(self) -> float:
        """Each propeller's actuator disc."""
        return float(self.figures[F_DISC_AREA_M2])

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
        b = self.battery
        dt = self.period_s
        hours = dt / 3600.0
        alt = self.home[2] - float(position_ned_m[2])                  # the model's flat Earth, as its air
        temperature_k, pressure_pa = isa_temperature_pressure(min(max(alt, -4000.0), 79000.0))
        unix_s = self.start_unix_s + t_s
        sun_enu, distance = self._sun(unix_s, position_ned_m, alt, pressure_pa, temperature_k)
        out, sun_frd = self._out, self._sun_frd
        a = self.array
        power_step(self.figures, a.direct_response, a.total_area_m2, a.normal_sum_frd, b.constants, b.soc_nodes,
                   b.cell_v_nodes, b.state, b._tally, np.ascontiguousarray(euler_rad, dtype=float),
                   np.ascontiguousarray(velocity_frd_mps, dtype=float), np.ascontiguousarray(wind_ned_mps, dtype=float),
                   np.ascontiguousarray(tilt_rad, dtype=float), np.ascontiguousarray(thrust_n, dtype=float),
                   np.ascontiguousarray(commanded_thrust_n, dtype=float), sun_enu, distance, horizon_dip_rad(alt),
                   pressure_pa, temperature_k, dt, self._inflow, sun_frd, self._work, out)
        b.counters.add(b._tally)
        last = self.report
        solar, hotel, thrusters = float(out[R_SOLAR_W]), float(out[R_HOTEL_W]), float(out[R_THRUSTERS_W])
        scale = float(out[R_THRUST_SCALE])
        self.report = PowerReport(
            unix_s=unix_s, sun_frd=tuple(sun_frd.tolist()),
            sun_elevation_deg=math.degrees(math.asin(min(max(float(sun_enu[2]), -1.0), 1.0))),
            sun_visible=bool(out[R_SUN_VISIBLE]), direct_w_m2=float(out[R_DIRECT_W_M2]),
            diffuse_w_m2=float(out[R_DIFFUSE_W_M2]), albedo_w_m2=float(out[R_ALBEDO_W_M2]),
            incident_w=float(out[R_INCIDENT_W]), cell_temperature_c=float(out[R_CELL_C]), solar_w=solar,
            hotel_w=hotel, thrusters_w=thrusters, battery_w=float(out[R_BATTERY_W]),
            curtailed_w=float(out[R_CURTAILED_W]), unserved_w=float(out[R_UNSERVED_W]),
            available_w=float(out[R_AVAILABLE_W]), thrust_scale=scale, limit_binding=scale < 1.0,
            thrust_cap_n=float(out[R_THRUST_CAP_N]), soc=b.soc, solar_wh=last.solar_wh + solar * hours,
            hotel_wh=last.hotel_wh + hotel * hours, thrusters_wh=last.thrusters_wh + thrusters * hours)
        self.next_due_s = t_s + dt
        return self.report


def battery_of(config: EnergyConfig) -> Battery:
    """The battery a config describes, at its initial charge."""
    c = config
    return Battery(c.battery_capacity_wh, c.battery_cells_series, c.battery_ocv_soc, c.battery_ocv_cell_v,
                   c.battery_internal_resistance_ohm, c.battery_max_charge_c, c.battery_max_discharge_c,
                   c.battery_round_trip_efficiency, c.battery_initial_soc)


def pack_figures(config: EnergyConfig, density_kgpm3: float, thrust_max_n: float) -> np.ndarray:
    """The figures ``power_step`` reads (F_*), from a config, the air's density and the thrusters' largest thrust."""
    f = np.zeros(F_SIZE)
    f[F_SOLAR_CONSTANT_W_M2] = config.solar_constant_w_m2
    f[F_GROUND_ALBEDO] = config.ground_albedo
    f[F_CELL_EFFICIENCY] = config.solar_cell_efficiency
    f[F_GAMMA_PER_K] = config.solar_temperature_coefficient_per_k
    f[F_NOCT_C] = config.solar_noct_c
    f[F_MPPT_EFFICIENCY] = config.mppt_efficiency
    f[F_HOTEL_DAY_W] = config.hotel_day_w
    f[F_HOTEL_NIGHT_W] = config.hotel_night_w
    f[F_DENSITY_KGPM3] = density_kgpm3
    f[F_DISC_AREA_M2] = math.pi * config.propeller_diameter_m ** 2 / 4.0
    f[F_CHAIN_EFFICIENCY] = config.chain_efficiency
    f[F_RESERVE_SOC] = config.battery_reserve_soc
    f[F_LIMITS_THRUST] = 1.0 if config.power_limits_thrust else 0.0
    f[F_THRUST_MAX_N] = thrust_max_n
    return f


@njit(cache=True)
def power_step(figures, direct_response, array_area_m2, normal_sum_frd, constants, soc_nodes, cell_v_nodes, state,
               tally, euler_rad, velocity_frd_mps, wind_ned_mps, tilt_rad, thrust_n, commanded_thrust_n, sun_enu,
               distance_au, dip_rad, pressure_pa, temperature_k, dt_s, inflow, sun_frd, work, out):
    """One step of the power system over dt_s, the state at its start held (the module's docstring): the sun's
    direction into ``sun_frd``, the thrusters' axial inflows into ``inflow``, the battery's ``state`` and the step's
    ``tally`` in place, the figures into ``out`` (R_*); ``work`` is scratch (STEP_WORK_SIZE: no allocation, since a
    batch calls it for each of its flights).  The sim's PowerSystem and the Gymnasium batch both call it."""
    cph, sph = math.cos(euler_rad[0]), math.sin(euler_rad[0])
    cth, sth = math.cos(euler_rad[1]), math.sin(euler_rad[1])
    cps, sps = math.cos(euler_rad[2]), math.sin(euler_rad[2])
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation(cph, sph, cth, sth, cps, sps)      # body -> NED
    sn, se, sd = sun_enu[1], sun_enu[0], -sun_enu[2]
    sun_frd[0] = r00 * sn + r10 * se + r20 * sd                                                # R^T s
    sun_frd[1] = r01 * sn + r11 * se + r21 * sd
    sun_frd[2] = r02 * sn + r12 * se + r22 * sd
    up_frd, airspeed, full = work[0:3], work[3:6], work[6:10]
    up_frd[0], up_frd[1], up_frd[2] = -r20, -r21, -r22                                         # R^T (0, 0, -1)
    sin_el = sun_enu[2]
    visible = sun_visible(sin_el, dip_rad)
    direct, diffuse, albedo = sky_light(figures[F_SOLAR_CONSTANT_W_M2], distance_au, sin_el, pressure_pa, dip_rad,
                                        figures[F_GROUND_ALBEDO])
    incident = array_incident_w(direct_response, array_area_m2, normal_sum_frd, sun_frd, up_frd, direct, diffuse,
                                albedo)
    cell_c = cell_temperature_c(temperature_k - KELVIN_AT_0_C, incident / array_area_m2 if array_area_m2 > 0 else 0.0,
                                figures[F_NOCT_C])
    solar = array_power_w(incident, array_area_m2, figures[F_CELL_EFFICIENCY], figures[F_GAMMA_PER_K], cell_c,
                          figures[F_MPPT_EFFICIENCY])
    hotel = figures[F_HOTEL_DAY_W] if visible else figures[F_HOTEL_NIGHT_W]
    wn, we, wd = wind_ned_mps[0], wind_ned_mps[1], wind_ned_mps[2]
                                                                  # the airspeed v - R^T w, body frame
    airspeed[0] = velocity_frd_mps[0] - (r00 * wn + r10 * we + r20 * wd)
    airspeed[1] = velocity_frd_mps[1] - (r01 * wn + r11 * we + r21 * wd)
    airspeed[2] = velocity_frd_mps[2] - (r02 * wn + r12 * we + r22 * wd)
    axial_inflow_into(tilt_rad, airspeed, inflow)
    rho, disc, chain = figures[F_DENSITY_KGPM3], figures[F_DISC_AREA_M2], figures[F_CHAIN_EFFICIENCY]
    thrusters = thrusters_power_w(thrust_n, inflow, 1.0, rho, disc, chain)
    net = solar - hotel - thrusters
    battery_w = battery_step(constants, soc_nodes, cell_v_nodes, state, net, dt_s, tally)
    spare = solar - hotel
    soc = state[BS_CHARGE_AH] / constants[BC_CAPACITY_AH]
    available = (spare + max_discharge_w(constants, soc_nodes, cell_v_nodes, state)
                 if soc > figures[F_RESERVE_SOC] else max(spare, 0.0))
    f_max = figures[F_THRUST_MAX_N]
    scale, cap = 1.0, f_max
    if figures[F_LIMITS_THRUST] != 0.0:
        scale = thrust_scale_for_power(commanded_thrust_n, inflow, available, rho, disc, chain)
        full[:] = f_max
        cap = f_max * thrust_scale_for_power(full, inflow, available, rho, disc, chain)
    out[R_SUN_VISIBLE] = 1.0 if visible else 0.0
    out[R_DIRECT_W_M2], out[R_DIFFUSE_W_M2], out[R_ALBEDO_W_M2] = direct, diffuse, albedo
    out[R_INCIDENT_W], out[R_CELL_C], out[R_SOLAR_W] = incident, cell_c, solar
    out[R_HOTEL_W], out[R_THRUSTERS_W], out[R_BATTERY_W] = hotel, thrusters, battery_w
    out[R_CURTAILED_W], out[R_UNSERVED_W] = max(net - battery_w, 0.0), max(battery_w - net, 0.0)
    out[R_AVAILABLE_W], out[R_THRUST_SCALE], out[R_THRUST_CAP_N] = available, scale, cap
