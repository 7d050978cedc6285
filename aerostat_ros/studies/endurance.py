"""The designer's question (docs/studies.md, "Endurance"): can this hull, array and battery hold station through
the night, at this latitude and date, in this wind?  One flight is the stratospheric preset (or any parameter set)
held over its station by the reference controller (control/, its gain schedule as the controller node designs it)
through the constrained allocator, its power system stepped on the engine's clock (aerostat_ros.energy): the sun,
the array, the loads and the battery, the energy left limiting the thrust.  A sweep flies one such flight for each
wind speed and date, on the process pool or Dask, and says which held and where the night's reserve ran out."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from aerostat_ros.control.controller import ControllerParams, PositionSetpoint, StationKeepingController
from aerostat_ros.control.design import design, max_forward_speed
from aerostat_ros.energy.config import energy_config_from
from aerostat_ros.energy.system import PowerSystem
from aerostat_ros.model.dynamics import Model
from aerostat_ros.model.params import AerostatParams
from aerostat_ros.model.state import X_N, Y_E
from aerostat_ros.model.wind import WindConfig, wind_ned_from_meteorological
from aerostat_ros.param import by_name
from aerostat_ros.parameters.controller import PARAMS as CONTROLLER_PARAMS
from aerostat_ros.sim.closed_loop import fly

from .parallel import SerialExecutor, run_all

PHYSICS_RATE_HZ = 50.0          # the stratospheric hull's slowest mode is tens of seconds: 50 Hz holds RK4's error
CONTROL_RATE_HZ = 10.0          # the controller node's rate
RECORD_S = 60.0                 # one sample a minute is kept
HOLD_RADIUS_M = 100.0           # a flight that stays within this of its station held it
CSV_COLUMNS = ("t_h", "state_of_charge", "solar_w", "thrusters_w", "hotel_w", "curtailed_w", "sun_elevation_deg",
               "distance_m", "thrust_scale", "solar_wh", "thrusters_wh", "hotel_wh")   # the last three: from the start
SWEEP_COLUMNS = ("date_utc", "wind_speed_mps", "hours", "held", "max_distance_m", "min_state_of_charge",
                 "reserve_reached_h", "solar_kwh", "thrusters_kwh", "hotel_kwh", "curtailed_kwh")


@dataclass(frozen=True)
class EnduranceTask:
    """One flight: the vehicle, its place and start, the wind, how long, and the energy figures that differ from the
    defaults (name -> value, energy/params.py)."""
    params: AerostatParams
    latitude_deg: float
    longitude_deg: float
    date_utc: str                       # ISO 8601: the start time
    wind_speed_mps: float
    wind_from_deg: float = 270.0
    hours: float = 48.0
    energy: dict = field(default_factory=dict)


@dataclass(frozen=True)
class EnduranceRun:
    """A flight's time histories (a sample a minute) and its key figures."""
    task: EnduranceTask
    series: np.ndarray                  # (n, len(CSV_COLUMNS)), the columns of CSV_COLUMNS
    reserve_soc: float
    fault: str = ""

    def column(self, name: str) -> np.ndarray:
        return self.series[:, CSV_COLUMNS.index(name)]

    def energy_kwh(self, name: str) -> float:
        """The energy of a power over the flight, kWh: the power system's own count for the array, the thrusters and
        the hotel loads (every step of it); for another, its mean over the minutes kept, over the flight."""
        values = self.column(name.replace("_w", "_wh")) if name.replace("_w", "_wh") in CSV_COLUMNS else None
        if values is not None:
            return float(values[-1]) / 1000.0 if values.size else 0.0
        values = self.column(name)
        return float(np.mean(values)) * self.task.hours / 1000.0 if values.size else 0.0

    @property
    def reserve_reached_h(self) -> float:
        """When the state of charge first fell to the reserve (NaN: never)."""
        below = np.flatnonzero(self.column("state_of_charge") <= self.reserve_soc + 1e-9)
        return float(self.column("t_h")[below[0]]) if below.size else math.nan

    @property
    def max_distance_m(self) -> float:
        return float(np.max(self.column("distance_m")))

    @property
    def held(self) -> bool:
        return not self.fault and self.max_distance_m <= HOLD_RADIUS_M

    def summary(self) -> dict:
        return {"date_utc": self.task.date_utc, "wind_speed_mps": self.task.wind_speed_mps, "hours": self.task.hours,
                "held": self.held,
                "max_distance_m": self.max_distance_m,
                "min_state_of_charge": float(np.min(self.column("state_of_charge"))),
                "reserve_reached_h": self.reserve_reached_h,
                "solar_kwh": self.energy_kwh("solar_w"), "thrusters_kwh": self.energy_kwh("thrusters_w"),
                "hotel_kwh": self.energy_kwh("hotel_w"), "curtailed_kwh": self.energy_kwh("curtailed_w")}


def reference_controller(params: AerostatParams) -> StationKeepingController:
    """The controller node's: its gain schedule over the trims the thrusters can hold, its default figures."""
    table = by_name(CONTROLLER_PARAMS)
    model = Model(params)
    speeds = np.linspace(0.0, max_forward_speed(model, table["max_forward_force_n"].default),
                         table["schedule_points"].default)
    return StationKeepingController(design(model, speeds), ControllerParams())


def endurance_flight(task: EnduranceTask) -> EnduranceRun:
    """Fly one task (a process pool's unit of work)."""
    p = task.params
    config = energy_config_from({**task.energy, "start_time_utc": task.date_utc})
    power = PowerSystem(config, p.hull_semi_axis_a_m, p.hull_semi_axis_c_m, p.derived.density_kgpm3,
                        (task.latitude_deg, task.longitude_deg, p.altitude_m), p.thrust_max_n)
    controller = reference_controller(p)
    controller.set_position(PositionSetpoint((0.0, 0.0, 0.0), 0.0))
    wind = WindConfig(mean_ned_mps=tuple(wind_ned_from_meteorological(task.wind_speed_mps, task.wind_from_deg)))
    f = fly(p, controller, task.hours * 3600.0, wind=wind, physics_rate_hz=PHYSICS_RATE_HZ,
            control_rate_hz=CONTROL_RATE_HZ, power=power, record_every=int(round(RECORD_S * CONTROL_RATE_HZ)))
    rows = [(t / 3600.0, r.soc, r.solar_w, r.thrusters_w, r.hotel_w, r.curtailed_w, r.sun_elevation_deg,
             math.hypot(x[X_N], x[Y_E]), r.thrust_scale, r.solar_wh, r.thrusters_wh, r.hotel_wh)
            for t, x, r in zip(f.t, f.states, f.power)
            if not math.isnan(r.soc)]                   # the first sample comes before the first power step
    series = np.array(rows, dtype=float).reshape(-1, len(CSV_COLUMNS))
    fault = "" if len(f.t) * RECORD_S >= task.hours * 3600.0 - RECORD_S else "the model faulted"
    return EnduranceRun(task, series, config.battery_reserve_soc, fault)


def sweep(params: AerostatParams, latitude_deg: float, longitude_deg: float, dates, winds_mps, hours: float,
          energy: dict | None = None, executor=None, progress: bool = False) -> list:
    """One flight per (date, wind), dates outer; the runs in that order."""
    tasks = [EnduranceTask(params, latitude_deg, longitude_deg, d, float(w), hours=hours, energy=dict(energy or {}))
             for d in dates for w in winds_mps]
    return run_all(executor or SerialExecutor(), endurance_flight, tasks, progress=progress, label="endurance")


def largest_wind_held(runs) -> dict:
    """date -> the strongest wind of the sweep held through the whole flight (NaN: none held)."""
    out = {}
    for r in runs:
        best = out.setdefault(r.task.date_utc, math.nan)
        if r.held and not (r.task.wind_speed_mps <= best):
            out[r.task.date_utc] = r.task.wind_speed_mps
    return out
