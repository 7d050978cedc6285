"""A GasConfig from the gas parameters (gas/params.py), and the checks a set passes beyond each value's type and
range: an absorptivity and a reflectivity that leave a transmissivity of at least zero, and limits in order (the
slack limit below the band, the band below the burst)."""

from __future__ import annotations

from dataclasses import dataclass, fields

from aerostat_ros.param import by_name, defaults_from

from .params import PARAMS

TABLE = by_name(PARAMS)


@dataclass(frozen=True)
@defaults_from(PARAMS)
class GasConfig:
    """Every gas and envelope figure, by its parameter's name and unit (docs/gas.md)."""
    gas_rate_hz: float
    film_solar_absorptivity: float
    film_reflectivity: float
    film_ir_absorptivity: float
    film_ir_absorptivity_per_k: float
    film_areal_mass_kg_m2: float
    film_specific_heat_j_kgk: float
    earth_ir_w_m2: float
    sky_ir_w_m2: float
    superpressure_initial_pa: float
    ballonet_initial_fraction: float
    superpressure_burst_pa: float
    superpressure_min_pa: float
    superpressure_warn_margin_pa: float
    ballonet_valve_diameter_m: float
    ballonet_valve_discharge_coefficient: float
    ballonet_pump_max_w: float
    ballonet_pump_efficiency: float
    ballonet_pump_below_pa: float
    ballonet_vent_above_pa: float
    ballonet_hysteresis_pa: float

    def __post_init__(self):
        reason = config_refusal(vars(self))
        if reason:
            raise ValueError(reason)


def config_refusal(values: dict) -> str:
    """Why a set of envelope figures cannot describe an envelope, naming the parameter ('' when it can): a value
    not a finite number or outside its range (Param.value_refusal), light the film would have to make (alpha +
    rho > 1), or limits out of order (minimum < pump band < vent band < burst, the start between the limits)."""
    for name, value in values.items():
        reason = TABLE[name].value_refusal(value)      # its type, finite, within its range
        if reason:
            return reason
    v = values
    if v["film_solar_absorptivity"] + v["film_reflectivity"] > 1.0:
        return (f"film_solar_absorptivity: {v['film_solar_absorptivity']!r} with film_reflectivity "
                f"{v['film_reflectivity']!r} leaves less than nothing through the film (their sum is above 1)")
    if v["film_reflectivity"] >= 1.0:
        return "film_reflectivity: below 1 (a mirror takes no heat)"
    order = ("superpressure_min_pa", "ballonet_pump_below_pa", "ballonet_vent_above_pa", "superpressure_burst_pa")
    for low, high in zip(order, order[1:]):
        if not v[low] < v[high]:
            return f"{low}: {v[low]!r} Pa must be below {high} ({v[high]!r} Pa)"
    if not v["superpressure_min_pa"] < v["superpressure_initial_pa"] < v["superpressure_burst_pa"]:
        return (f"superpressure_initial_pa: {v['superpressure_initial_pa']!r} Pa must lie between "
                f"superpressure_min_pa and superpressure_burst_pa")
    return ""


NAMES = tuple(f.name for f in fields(GasConfig))
