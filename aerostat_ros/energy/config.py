"""An EnergyConfig from the energy parameters (energy/params.py), and the checks a value passes beyond its range:
the start time is ISO 8601, the efficiencies are above 0, the voltage curve rises."""

from __future__ import annotations

import math
from dataclasses import dataclass

from aerostat_ros.param import by_name, config_from, defaults_from

from .battery import curve_refusal
from .clock import start_time_unix_s
from .params import PARAMS, POSITIVE


@dataclass(frozen=True)
@defaults_from(PARAMS)
class EnergyConfig:
    """Every energy figure, by its parameter's name and unit (docs/energy.md)."""
    start_time_utc: str
    power_limits_thrust: bool
    power_rate_hz: float
    solar_constant_w_m2: float
    ground_albedo: float
    solar_array_coverage: float
    solar_cell_efficiency: float
    solar_temperature_coefficient_per_k: float
    solar_noct_c: float
    mppt_efficiency: float
    battery_capacity_wh: float
    battery_cells_series: int
    battery_ocv_soc: tuple
    battery_ocv_cell_v: tuple
    battery_internal_resistance_ohm: float
    battery_max_charge_c: float
    battery_max_discharge_c: float
    battery_round_trip_efficiency: float
    battery_initial_soc: float
    battery_reserve_soc: float
    hotel_day_w: float
    hotel_night_w: float
    propeller_diameter_m: float
    propeller_efficiency: float
    motor_efficiency: float
    esc_efficiency: float

    @property
    def start_unix_s(self) -> float:
        return start_time_unix_s(self.start_time_utc)

    @property
    def chain_efficiency(self) -> float:
        """eta_prop eta_motor eta_ESC: the share of a thruster's electrical power the air gets as ideal power."""
        return self.propeller_efficiency * self.motor_efficiency * self.esc_efficiency


def kind_refusal(name: str, value) -> str:
    """Why a value is not of its parameter's type or within its range ('' when it is): what ROS checks for the sim
    node's parameters, checked here for a study's and the Gymnasium task's values (Param.value_refusal)."""
    return by_name(PARAMS)[name].value_refusal(value)


def value_refusal(name: str, value, values: dict | None = None) -> str:
    """Why one energy parameter's value is refused beyond its range ('' when it is fine); ``values`` the others'
    (a curve is checked with its other half)."""
    values = values or {}
    if isinstance(value, float) and not math.isfinite(value):
        return f"{name} must be finite, got {value!r}"
    if name == "start_time_utc":
        try:
            start_time_unix_s(value)
        except ValueError as exc:
            return f"start_time_utc: {exc}"
        return ""
    if name in POSITIVE and not value > 0.0:
        return f"{name} must be above 0 (within (0, 1]), got {value!r}"
    if name in ("battery_ocv_soc", "battery_ocv_cell_v"):
        soc = value if name == "battery_ocv_soc" else values.get("battery_ocv_soc")
        cell_v = value if name == "battery_ocv_cell_v" else values.get("battery_ocv_cell_v")
        if soc is not None and cell_v is not None:
            reason = curve_refusal(soc, cell_v)
            return f"{name}: {reason}" if reason else ""
    return ""


def energy_config_from(values: dict, changed=None) -> EnergyConfig:
    """The config of parameter values by name (defaults for those not there); ValueError naming the parameter of a
    value that cannot be, those ``changed`` (default: those given) checked first, so a refusal names them."""
    merged = {p.name: values.get(p.name, p.default) for p in PARAMS}
    first = set(values if changed is None else changed)
    for name in sorted(merged, key=lambda n: n not in first):
        reason = kind_refusal(name, merged[name]) or value_refusal(name, merged[name], merged)
        if reason:
            raise ValueError(reason)
    return config_from(EnergyConfig, PARAMS, merged)
