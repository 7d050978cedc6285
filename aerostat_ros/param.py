"""The one parameter type: a ``Param`` says a parameter's name, default, unit, range, meaning, whether it is
read-only and its MAVLink id where a ground station shows it (in the manner of ArduPilot's parameter tables).

Every node's table is a tuple of Params (aerostat_ros/parameters/, the controller's in control/params.py); the
ROS declarations, config/*.yaml, the MAVLink parameter protocol and the tables of docs/ros_interface.md come from
them or are checked against them (test_params_tables).  No ROS here."""

from __future__ import annotations

from dataclasses import dataclass

KINDS = {bool: "bool", int: "integer", float: "double", str: "string"}


@dataclass(frozen=True)
class Param:
    """One parameter.  ``low``/``high`` bound a number (None: unbounded); ``unit`` is SI ('' for none)."""
    name: str
    default: object
    description: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    read_only: bool = False
    mavlink_id: str | None = None

    def __post_init__(self):
        kind = self.kind           # a default of a type no ROS parameter has fails here, naming it
        if self.mavlink_id is not None and not (0 < len(self.mavlink_id) <= 16 and self.mavlink_id.isascii()):
            raise ValueError(f"{self.name}: a MAVLink parameter id has 1..16 ASCII characters, got "
                             f"{self.mavlink_id!r}")
        if (self.low is None) != (self.high is None) or (self.low is not None and kind not in ("integer", "double",
                                                                                               "double_array")):
            raise ValueError(f"{self.name}: a range is low and high together, for a number")
        values = self.default if isinstance(self.default, list) else [self.default]
        if self.low is not None and not all(self.low <= v <= self.high for v in values):
            raise ValueError(f"{self.name}: default {self.default!r} outside {self.low}..{self.high}")

    @property
    def kind(self) -> str:
        """bool, integer, double, string, bool_array, double_array or string_array (from the default's type; a
        double array's range bounds each element)."""
        d = self.default
        if isinstance(d, list):
            if d and all(isinstance(v, bool) for v in d):
                return "bool_array"
            if d and all(type(v) is float for v in d):
                return "double_array"
            if all(isinstance(v, str) for v in d):
                return "string_array"
        elif type(d) in KINDS:
            return KINDS[type(d)]
        raise ValueError(f"{self.name}: no parameter type for a default of {d!r}")

    def array_refusal(self, value) -> str:
        """Why a value of a double-array parameter is refused ('' when it is fine): ROS checks neither its size nor
        its elements' range, so a node asks this."""
        if self.kind != "double_array":
            return ""
        values = list(value) if hasattr(value, "__len__") and not isinstance(value, (str, bytes)) else None
        if values is None or len(values) != len(self.default):
            return f"{self.name} takes {len(self.default)} numbers, got {value!r}"
        if not all(isinstance(v, float) and (self.low is None or self.low <= v <= self.high) and v == v
                   and abs(v) != float("inf") for v in values):
            within = f" and within {self.range_text}" if self.low is not None else ""
            return f"{self.name}: every element finite{within}, got {values}"
        return ""

    @property
    def range_text(self) -> str:
        return f"{self.low:g}..{self.high:g}" if self.low is not None else ""


def by_name(table) -> dict:
    """{name: Param} of a table, in its order; ValueError on a name given twice."""
    out = {}
    for p in table:
        if p.name in out:
            raise ValueError(f"parameter {p.name} given twice")
        out[p.name] = p
    return out


def _default_text(p: Param) -> str:
    d = p.default
    if isinstance(d, bool):
        return str(d).lower()
    if isinstance(d, float):
        return f"{d:g}"
    if isinstance(d, str):
        return f'"{d}"' if d == "" else d
    if isinstance(d, list):
        return "[" + ", ".join(str(v).lower() if isinstance(v, bool) else str(v) for v in d) + "]"
    return str(d)


def markdown_table(table, mavlink: bool = False) -> str:
    """A table's Markdown: name, default, unit, range, read-only, (MAVLink id,) meaning."""
    head = ["parameter", "default", "unit", "range", "set at start only"] + (["MAVLink"] if mavlink else []) + \
        ["meaning"]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for p in table:
        cells = [f"`{p.name}`", f"`{_default_text(p)}`", p.unit, p.range_text, "yes" if p.read_only else ""]
        if mavlink:
            cells.append(f"`{p.mavlink_id}`" if p.mavlink_id else "")
        cells.append(p.description.replace("|", "\\|"))
        rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows) + "\n"
