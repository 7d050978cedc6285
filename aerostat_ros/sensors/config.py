"""A SensorConfig from the sim's sensor parameters (aerostat_ros/sensors/params.py): each model's figures by the
parameters its fields name, mounts and offsets from base_link (FLU) to the body frame (FRD)."""

from __future__ import annotations

from aerostat_ros.frames import enu_to_ned, flu_to_frd
from aerostat_ros.param import config_from

from .baro import BaroParams
from .gnss import GnssParams
from .imu import ImuParams
from .mag import MagParams
from .params import PARAMS
from .suite import SENSORS, SensorConfig


def _frd(values) -> tuple:
    return tuple(float(v) for v in flu_to_frd(values))


def config_from_parameters(values: dict, seed_offset: int = 0) -> SensorConfig:
    """The configuration of a vehicle (vehicle k of a fleet: seed_offset k) from parameter values by name: each
    sensor's figures by the parameters its fields name (sensors/params.py), mounts from FLU to FRD."""
    v = values
    enabled = tuple(name for name in SENSORS if v[f"{name}_enabled"])
    return SensorConfig(config_from(ImuParams, PARAMS, v), config_from(GnssParams, PARAMS, v),
                        config_from(BaroParams, PARAMS, v), config_from(MagParams, PARAMS, v), enabled,
                        v["home_lat_deg"], v["home_lon_deg"], v["sensor_seed"] + seed_offset)


def offset_frd(sensor: str, offset_flu) -> tuple:
    """A fault's offset, given as its parameter says (FLU, ENU for the GNSS), in the model's frames (FRD, NED)."""
    o = [float(x) for x in offset_flu]
    if sensor == "imu":
        return _frd(o[:3]) + _frd(o[3:])
    if sensor == "mag":
        return _frd(o)
    if sensor == "gnss":
        return tuple(float(x) for x in enu_to_ned(o))
    return tuple(o)
