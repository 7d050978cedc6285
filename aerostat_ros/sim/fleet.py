"""The vehicles of one sim, without ROS: the ``vehicles`` parameter's entries
(NAMESPACE[:PRESET_OR_YAML][@EAST,NORTH[,UP]]) parsed into specs, each with its namespace, frame prefix, model
and start position, or one vehicle in the node's own namespace when there are none."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aerostat_ros import frames
from aerostat_ros.model.params import ParameterError, load_params, preset
from aerostat_ros.model.state import POSITION, zero_state
from aerostat_ros.validation import MAX_POSITION_M

VEHICLE_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")


@dataclass(frozen=True)
class VehicleSpec:
    """One vehicle of the sim: its namespace (None: the node's own), frame prefix, model (and where it came from:
    preset://NAME, file://PATH or the node's model parameters) and start state."""
    namespace: str | None
    frame_prefix: str
    params: object
    initial_state: np.ndarray
    model: str = "model parameters"


def model_label(model_file: str, preset_name: str) -> str:
    """Where a model came from, as a spawn names it: file://PATH or preset://NAME."""
    return f"file://{Path(model_file).resolve()}" if model_file else f"preset://{preset_name}"


def parse_vehicles(entries, default_params, frame_prefix="", default_model="model parameters") -> list:
    """The vehicles parameter as VehicleSpecs; ParameterError naming the bad entry."""
    if not entries:
        return [VehicleSpec(None, frame_prefix, default_params, zero_state(), default_model)]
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
            params, label = default_params, default_model
        elif model.endswith((".yaml", ".yml")):
            params, label = load_params(model), model_label(model, "")
        else:
            params, label = preset(model), model_label("", model)
        x = zero_state()
        if where:
            try:
                enu = [float(v) for v in where.split(",")]
            except ValueError:
                raise ParameterError("vehicles", f"{entry!r}: the start position is EAST,NORTH[,UP] in m") from None
            if len(enu) not in (2, 3) or not all(math.isfinite(v) and abs(v) <= MAX_POSITION_M for v in enu):
                raise ParameterError("vehicles", f"{entry!r}: the start position is EAST,NORTH[,UP] in m, finite")
            x[POSITION] = frames.enu_to_ned(enu + [0.0] * (3 - len(enu)))
        out.append(VehicleSpec(name, f"{name}/", params, x, label))
    return out
