"""The one parameter type: a ``Param`` says a parameter's name, default, unit, range or allowed values, meaning,
whether it is read-only and its MAVLink id where a ground station shows it (in the manner of ArduPilot's parameter
tables).  ``refusal`` is the one check of a value against them; ``config_from`` and ``apply_changes`` fill a typed
config dataclass from a table and a node's values, at start and while it runs.

Every node's table is a tuple of Params (aerostat_ros/parameters/, the controller's in control/params.py); the
ROS declarations, config/*.yaml, the MAVLink parameter protocol and the tables of docs/ros_interface.md come from
them or are checked against them (test_parameters).  No ROS here."""

from __future__ import annotations

import math

from dataclasses import MISSING, Field, dataclass, field, fields, is_dataclass, replace

KINDS = {bool: "bool", int: "integer", float: "double", str: "string"}


@dataclass(frozen=True)
class Param:
    """One parameter.  ``low``/``high`` bound a number (None: unbounded); ``choices``: the values a string or
    integer may take (None: any); ``unit`` is SI ('' for none)."""
    name: str
    default: object
    description: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    read_only: bool = False
    mavlink_id: str | None = None
    choices: tuple | None = None
    min_size: int | None = None       # a double array of any size from this (a curve), not only its default's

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
        if self.choices is not None and (kind not in ("string", "integer") or self.default not in self.choices):
            raise ValueError(f"{self.name}: choices are for a string or an integer, its default among them; got "
                             f"{self.default!r} and {self.choices!r}")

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

    def value_refusal(self, value) -> str:
        """Why a value is not of this parameter's type, not finite or outside its range, or is refused by
        ``refusal`` ('' when it is fine), with the name: what ROS checks of a node's parameters, checked here for
        values given outside ROS (a study's, the Gymnasium task's)."""
        name, kind = self.name, self.kind
        if kind == "bool":
            return "" if isinstance(value, bool) else f"{name} must be true or false, got {value!r}"
        if kind == "string":
            return "" if isinstance(value, str) else f"{name} must be a string, got {value!r}"
        if kind in ("double", "integer"):
            number = (int,) if kind == "integer" else (int, float)
            if isinstance(value, bool) or not isinstance(value, number):
                return f"{name} must be {'an integer' if kind == 'integer' else 'a number'}, got {value!r}"
            if not math.isfinite(value):
                return f"{name} must be finite, got {value!r}"
            if self.low is not None and not self.low <= value <= self.high:
                within = f"{self.low:g}..{self.high:g} {self.unit}".rstrip()
                return f"{name} must be within {within}, got {value!r}"
            return ""
        reason = self.refusal(value)
        return f"{name}: {reason}" if reason else ""

    def refusal(self, value) -> str:
        """Why a value is refused beyond what ROS checks itself (its type and a number's range), without the name
        (the caller says it): one not among the choices, or a double array of the wrong size or with an element
        not finite or out of range (ROS checks neither); '' when it is fine."""
        if self.choices is not None and value not in self.choices:
            return f"one of {', '.join(repr(c) for c in self.choices)}; got {value!r}"
        if self.kind != "double_array":
            return ""
        values = list(value) if hasattr(value, "__len__") and not isinstance(value, (str, bytes)) else None
        if self.min_size is not None:
            if values is None or len(values) < self.min_size:
                return f"takes at least {self.min_size} numbers, got {value!r}"
        elif values is None or len(values) != len(self.default):
            return f"takes {len(self.default)} numbers, got {value!r}"
        if not all(isinstance(v, float) and (self.low is None or self.low <= v <= self.high) and v == v
                   and abs(v) != float("inf") for v in values):
            within = f" and within {self.low:g}..{self.high:g}" if self.low is not None else ""
            return f"every element finite{within}, got {values}"
        return ""

    @property
    def range_text(self) -> str:
        if self.choices is not None:
            return ", ".join(f"`{c}`" if c != "" else "`''`" for c in self.choices)
        return f"{self.low:g}..{self.high:g}" if self.low is not None else ""


def by_name(table) -> dict:
    """{name: Param} of a table, in its order; ValueError on a name given twice."""
    out = {}
    for p in table:
        if p.name in out:
            raise ValueError(f"parameter {p.name} given twice")
        out[p.name] = p
    return out


def from_param(name: str, convert=None):
    """A dataclass field that a parameter of another name holds (``defaults_from``, ``config_from``): its default
    and its value are that parameter's, through ``convert`` where the field's unit or frame is another (a mount
    given in FLU, kept in FRD; degrees kept as radians)."""
    return field(metadata={"param": name, "convert": convert})


def _param_of(table: dict, name: str, prefix: str, metadata=None):
    if metadata and metadata.get("param"):
        return table.get(metadata["param"])
    return table.get(prefix + name) or table.get(name)


def _field_value(value, convert):
    """A parameter's value as its field keeps it: converted, and an array (a ROS list, a numpy array) as a tuple, so
    that a frozen config stays hashable and equal to its defaults."""
    if convert is not None:
        value = convert(value)
    if hasattr(value, "tolist"):
        value = value.tolist()
    return tuple(value) if isinstance(value, list) else value


def defaults_from(table, prefix: str = ""):
    """A class decorator, under ``@dataclass``: each annotated field without a default that a parameter of the
    table holds (by its name, ``prefix`` + its name, or the name ``from_param`` gives it) takes that parameter's
    default, so the table is the one source of the number (an array's default as a tuple).  A field no parameter
    holds keeps its own default or none; a name given twice in the table, or a ``from_param`` naming none of it,
    is an error."""
    params = by_name(table)

    def decorate(cls):
        for name in cls.__dict__.get("__annotations__", {}):
            own = cls.__dict__.get(name, MISSING)
            metadata = own.metadata if isinstance(own, Field) else None
            p = _param_of(params, name, prefix, metadata)
            if metadata and metadata.get("param") and p is None:
                raise ValueError(f"{cls.__name__}.{name}: no parameter {metadata['param']!r} in the table")
            if p is None:
                continue
            value = _field_value(p.default, metadata.get("convert") if metadata else None)
            if isinstance(own, Field):
                own.default = value
            elif own is MISSING:
                setattr(cls, name, value)
        return cls
    return decorate


def config_from(cls, table, values: dict | None = None, prefix: str = "", **given):
    """A config dataclass from a parameter table: each field takes the value of the parameter of its name (or of
    ``prefix`` + its name, or the one ``from_param`` names), from ``values`` where it is there, else that
    parameter's default, converted as the field says; ``given`` sets other fields (those no parameter holds).  A
    field without a parameter and not given keeps its own default.  An array becomes a tuple."""
    if not is_dataclass(cls):
        raise TypeError(f"{cls!r} is not a dataclass")
    params, values = by_name(table), values or {}
    out = {}
    for f in fields(cls):
        if f.name in given:
            out[f.name] = given[f.name]
            continue
        p = _param_of(params, f.name, prefix, f.metadata)
        if p is not None:
            out[f.name] = _field_value(values.get(p.name, p.default), f.metadata.get("convert"))
    unknown = set(given) - {f.name for f in fields(cls)}
    if unknown:
        raise TypeError(f"{cls.__name__} has no field {sorted(unknown)}")
    return cls(**out)


def replaced(config, table, changes: dict, prefix: str = ""):
    """A frozen config with the fields whose parameters changed (name -> value) set, by the same names and
    conversions as ``config_from`` (``apply_changes`` sets them on a mutable one)."""
    params = by_name(table)
    new = {}
    for f in fields(config):
        p = _param_of(params, f.name, prefix, f.metadata)
        if p is not None and p.name in changes:
            new[f.name] = _field_value(changes[p.name], f.metadata.get("convert"))
    return replace(config, **new)


def apply_changes(config, table, changes: dict, prefix: str = "") -> list:
    """Set on a (mutable) config the fields whose parameters changed (name -> value), by the same names and
    conversions as ``config_from``; the parameter names it took."""
    params = by_name(table)
    taken = []
    for f in fields(config):
        p = _param_of(params, f.name, prefix, f.metadata)
        if p is not None and p.name in changes:
            setattr(config, f.name, _field_value(changes[p.name], f.metadata.get("convert")))
            taken.append(p.name)
    return taken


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
