"""The sim's sensor parameters: the sensors' own table (aerostat_ros/sensors/params.py, docs/sensors.md), which the
sim node declares beside its own (parameters/sim.py)."""

from aerostat_ros.sensors.params import FAULTS, NAMES, PARAMS

__all__ = ["FAULTS", "NAMES", "PARAMS"]
