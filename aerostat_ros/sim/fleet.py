"""The vehicles of one sim, without ROS: the ``vehicles`` parameter's entries
(NAMESPACE[:PRESET_OR_YAML][@EAST,NORTH[,UP]]) parsed into specs, each with its namespace, frame prefix, model
and start position, or one vehicle in the node's own namespace when there are none."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from aerostat_ros import frames
from aerostat_ros.model.params import ParameterError, load_params, preset
from aerostat_ros.model.state import POSITION, zero_state
from aerostat_ros.validation import MAX_POSITION_M

VEHICLE_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")


@dataclass(frozen=True)
class VehicleSpec:
    """One vehicle of the sim: its namespace (None: the node's own), frame prefix, model and start position."""
    namespace: str | None
    frame_prefix: str
    params: object
    initial_state: np.ndarray


def parse_vehicles(entries, default_params, frame_prefix="") -> list:
    """The vehicles parameter as VehicleSpecs; ParameterError naming the bad entry."""
    if not entries:
        return [VehicleSpec(None, frame_prefix, default_params, zero_state())]
    out, seen = [], set()
    for entry in entries:
        text = str(entry).strip()
        where = ""
        if "@" in text:
            text, where = text.split("@", 1)
        name, _, model = text.partition(":")
        if not VEHICLE_NAME.fullmatch(name) or name in seen:
            raise ParameterError("vehicles", f"{entry!r}: a vehicle needs a unique name of letters, digits and _ "
                                             "(starting with a letter)")
        seen.add(name)
        if not model:
            params = default_params
        elif model.endswith((".yaml", ".yml")):
            params = load_params(model)
        else:
            params = preset(model)
        x = zero_state()
        if where:
            try:
                enu = [float(v) for v in where.split(",")]
            except ValueError:
                raise ParameterError("vehicles", f"{entry!r}: the start position is EAST,NORTH[,UP] in m") from None
            if len(enu) not in (2, 3) or not all(math.isfinite(v) and abs(v) <= MAX_POSITION_M for v in enu):
                raise ParameterError("vehicles", f"{entry!r}: the start position is EAST,NORTH[,UP] in m, finite")
            x[POSITION] = frames.enu_to_ned(enu + [0.0] * (3 - len(enu)))
        out.append(VehicleSpec(name, f"{name}/", params, x))
    return out
