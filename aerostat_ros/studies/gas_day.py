"""The envelope through a day (docs/gas.md §6): the stratospheric preset (or any parameter set) level on its
station, its gas and film stepped alone (aerostat_ros.gas) under the energy models' sun at a latitude and date, in
a steady wind: the superheat, the superpressure, the ballonet's air and the pump's power over the hours, and their
swings, which the docs quote."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aerostat_ros.energy.clock import start_time_unix_s
from aerostat_ros.energy.config import EnergyConfig
from aerostat_ros.energy.sun import horizon_dip_rad, sun_at, sun_table
from aerostat_ros.gas.config import GasConfig
from aerostat_ros.gas.light import light_on_hull
from aerostat_ros.gas.system import Ambient, HullGas
from aerostat_ros.model.atmosphere import isa
from aerostat_ros.model.params import AerostatParams

RECORD_S = 600.0                 # a sample every ten minutes
COLUMNS = ("t_h", "sun_elevation_deg", "superheat_k", "film_k", "gas_k", "superpressure_pa", "ballonet_air_kg",
           "pump_w", "lift_change_n")


@dataclass
class DaySwing:
    """What a designer reads off a day: the superheat's and the superpressure's range, the ballonet air's range,
    the pump's energy, and the first fault ('' when none)."""
    superheat_k: tuple
    superpressure_pa: tuple
    ballonet_air_kg: tuple
    pump_wh: float
    fault: str


def gas_day(params: AerostatParams, gas: GasConfig = GasConfig(), energy: EnergyConfig = EnergyConfig(),
            latitude_deg: float = 30.0, longitude_deg: float = 0.0, start_utc: str | None = None,
            hours: float = 48.0, wind_mps: float = 5.0):
    """(rows, swing): the envelope of a level hull over ``hours`` from ``start_utc`` (the energy table's start by
    default), a row of COLUMNS every RECORD_S; the swing over the last 24 h (the first day settles from the trimmed
    start)."""
    air = isa(params.altitude_m)
    ambient = Ambient(air.temperature_k, air.pressure_pa, wind_mps)
    hull = HullGas(gas, params.hull_semi_axis_a_m, params.hull_semi_axis_c_m, ambient, params.altitude_m)
    start = start_time_unix_s(start_utc or energy.start_time_utc)
    span = hours * 3600.0
    table = sun_table(start, span, latitude_deg, longitude_deg, params.altitude_m, air.pressure_pa,
                      air.temperature_k)
    dip = horizon_dip_rad(params.altitude_m)
    sun = np.empty(3)
    rows, pump_j = [], 0.0
    for k in range(int(math.ceil(span / RECORD_S)) + 1):
        t = k * RECORD_S
        distance = sun_at(table.unix_s, table.enu, table.distance_au, start + t, sun)
        if k:
            light = light_on_hull(sun, distance, air.pressure_pa, dip, energy.solar_constant_w_m2,
                                  energy.ground_albedo)
            r = hull.step(RECORD_S, ambient, light)
            if t > span - 24 * 3600.0:
                pump_j += r.pump_w * RECORD_S
        r = hull.report
        rows.append((t / 3600.0, math.degrees(math.asin(max(-1.0, min(1.0, sun[2])))), r.gas_k - air.temperature_k,
                     r.film_k, r.gas_k, r.superpressure_pa, r.air_kg, r.pump_w, r.lift_change_n))
        if r.fault:
            break
    last = np.array([row for row in rows if row[0] * 3600.0 >= span - 24 * 3600.0] or rows)
    span_of = lambda column: (float(last[:, column].min()), float(last[:, column].max()))   # noqa: E731
    return rows, DaySwing(span_of(2), span_of(5), span_of(6), pump_j / 3600.0, hull.report.fault)
