"""A day's energy budget of a hull at a place and date (docs/energy.md §7): what the array gives over the day on a
level hull, what the hotel loads take, what holding station in a steady wind costs, and the strongest wind a
full battery carries through the night.  Run ``python -m aerostat_ros.energy.budget`` for the table in the docs.

Station keeping here is the steady case: the hull level, its drag 1/2 rho V^2 C_D0 S_ref (docs/model.md §6.3)
carried by the two thrusters that point along the wind, each with the wind as its inflow.  A study
(aerostat-study endurance) flies the same question through the dynamics, the controller and the allocator."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from aerostat_ros.model.atmosphere import isa_temperature_pressure
from aerostat_ros.model.params import AerostatParams, preset

from .clock import start_time_unix_s
from .config import EnergyConfig
from .propulsion import electrical_power_w
from .system import PowerSystem

STEP_S = 60.0
DAY_S = 86_400.0
THRUSTERS_ALONG_THE_WIND = 2      # at azimuths 90 and 270 degrees, tilted a quarter turn (docs/model.md §9)


@dataclass(frozen=True)
class DayBudget:
    """One day from 00:00 UTC: the sun's hours above the visible horizon, the array's energy and peak, the hotel
    loads' energy (day and night figures by the sun)."""
    sun_hours: float
    solar_wh: float
    peak_solar_w: float
    hotel_wh: float


def day_budget(params: AerostatParams, config: EnergyConfig, latitude_deg: float, longitude_deg: float,
               date_utc: str) -> DayBudget:
    """The budget of a level hull at rest, a day from ``date_utc`` (ISO 8601), in steps of a minute."""
    c = replace(config, start_time_utc=date_utc, power_rate_hz=1.0 / STEP_S)
    ps = PowerSystem(c, params.hull_semi_axis_a_m, params.hull_semi_axis_c_m, params.derived.density_kgpm3,
                     (latitude_deg, longitude_deg, params.altitude_m))
    zero, still = np.zeros(3), np.zeros(4)
    solar, hotel, sun = [], [], []
    for t in np.arange(0.0, DAY_S, STEP_S):
        r = ps.step(float(t), zero, zero, zero, zero, still, still, still)
        solar.append(r.solar_w)
        hotel.append(r.hotel_w)
        sun.append(r.sun_visible)
    hours = STEP_S / 3600.0
    return DayBudget(sum(sun) * hours, sum(solar) * hours, max(solar), sum(hotel) * hours)


def station_keeping_power_w(params: AerostatParams, config: EnergyConfig, wind_mps: float) -> float:
    """The thrusters' electrical power holding a level hull against a steady wind."""
    rho = params.derived.density_kgpm3
    drag = 0.5 * rho * wind_mps ** 2 * params.drag_coefficient_cd0 * params.derived.s_ref_m2
    disc = math.pi * config.propeller_diameter_m ** 2 / 4.0
    each = drag / THRUSTERS_ALONG_THE_WIND
    return THRUSTERS_ALONG_THE_WIND * electrical_power_w(each, rho, disc, wind_mps, config.chain_efficiency)


def largest_wind_through_the_night(params: AerostatParams, config: EnergyConfig, budget: DayBudget) -> float:
    """The steady wind (m/s) whose station keeping and night hotel load a battery full at sunset carries down to its
    reserve through the night (its length from the budget), the thrust within the thrusters' limit; 0 when the
    hotel load alone empties it."""
    night_h = 24.0 - budget.sun_hours
    usable_wh = config.battery_capacity_wh * (1.0 - config.battery_reserve_soc)
    if night_h <= 0.0:
        return math.inf
    allowed_w = usable_wh / night_h - config.hotel_night_w
    if allowed_w <= 0.0:
        return 0.0
    rho = params.derived.density_kgpm3
    thrust_limited = math.sqrt(2.0 * THRUSTERS_ALONG_THE_WIND * params.thrust_max_n
                               / (rho * params.drag_coefficient_cd0 * params.derived.s_ref_m2))
    low, high = 0.0, thrust_limited
    if station_keeping_power_w(params, config, high) <= allowed_w:
        return high
    for _ in range(60):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if station_keeping_power_w(params, config, mid) <= allowed_w else (low, mid)
    return low


def budget_table(latitude_deg: float = 30.0, longitude_deg: float = 0.0,
                 dates=("2026-03-20T00:00:00Z", "2026-12-21T00:00:00Z")) -> str:
    """The docs' table: the stratospheric preset at 20 km, the default energy figures, per date."""
    params, config = preset("stratospheric"), EnergyConfig()
    t_k, p_pa = isa_temperature_pressure(params.altitude_m)
    rows = ["| date (UTC) | sun above the horizon | array energy | peak | hotel energy | station keeping at 5 m/s "
            "| strongest wind held through the night |", "|---|---|---|---|---|---|---|"]
    for date in dates:
        start_time_unix_s(date)
        b = day_budget(params, config, latitude_deg, longitude_deg, date)
        rows.append(f"| {date[:10]} | {b.sun_hours:.2f} h | {b.solar_wh / 1000:.1f} kWh | {b.peak_solar_w / 1000:.1f} "
                    f"kW | {b.hotel_wh / 1000:.2f} kWh | {station_keeping_power_w(params, config, 5.0):.0f} W "
                    f"| {largest_wind_through_the_night(params, config, b):.2f} m/s |")
    return (f"At {latitude_deg:g} deg N, {longitude_deg:g} deg E, {params.altitude_m / 1000:g} km "
            f"({p_pa:.0f} Pa, {t_k:.2f} K):\n\n" + "\n".join(rows))


if __name__ == "__main__":
    print(budget_table())
