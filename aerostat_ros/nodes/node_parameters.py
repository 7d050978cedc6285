"""A node's parameters from its table (aerostat_ros.param.Param): declared with their types, ranges and units,
each value given at start checked (``Param.refusal`` too), a misspelt override warned of, every later set answered
with a reason (``CheckedParameters``), and the model parameter set the model_* parameters name."""

from __future__ import annotations

from dataclasses import replace

from rclpy.parameter import Parameter
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType,
                                SetParametersResult)
from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                              ParameterUninitializedException)

from aerostat_ros.model.params import AerostatParams, ParameterError, load_params, preset
from aerostat_ros.nodes.rclpy_internals import parameter_overrides
from aerostat_ros.param import Param

# a Param's kind -> the ROS parameter type it is declared as
ROS_TYPES = {"bool": ParameterType.PARAMETER_BOOL, "integer": ParameterType.PARAMETER_INTEGER,
             "double": ParameterType.PARAMETER_DOUBLE, "string": ParameterType.PARAMETER_STRING,
             "bool_array": ParameterType.PARAMETER_BOOL_ARRAY,
             "double_array": ParameterType.PARAMETER_DOUBLE_ARRAY, "string_array": ParameterType.PARAMETER_STRING_ARRAY}


def descriptor(p: Param) -> ParameterDescriptor:
    """The ROS descriptor of a Param: its type, range and read-only flag; the unit after the description."""
    kind = ROS_TYPES[p.kind]
    d = ParameterDescriptor(description=p.description + (f" [{p.unit}]" if p.unit else ""), type=kind,
                            read_only=p.read_only)
    if kind == ParameterType.PARAMETER_DOUBLE and p.low is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(p.low), to_value=float(p.high), step=0.0)]
    if kind == ParameterType.PARAMETER_INTEGER and p.low is not None:
        d.integer_range = [IntegerRange(from_value=int(p.low), to_value=int(p.high), step=1)]
    return d


def declare_parameters(node, table, defaults=None) -> dict:
    """Declare a table of Params; return their values.  A value given at start (a parameter file, -p) out of its
    range or of another type, or refused by its Param (``Param.refusal``: not among its choices, an array of the
    wrong size), is a ParameterError naming it.  ``defaults``: name -> a default of this node's own (home_alt_m:
    the model's altitude) instead of the table's.  The node keeps the Params (``declared_params``), so that
    ``CheckedParameters`` asks each the same on a set."""
    values = {}
    declared = node.__dict__.setdefault("declared_params", {})
    for p in table:
        if defaults and p.name in defaults:
            p = replace(p, default=defaults[p.name])
        try:
            values[p.name] = _declare(node, p)
        except (InvalidParameterValueException, InvalidParameterTypeException) as exc:
            raise ParameterError(p.name, str(exc)) from None
        reason = p.refusal(values[p.name])
        if reason:
            raise ParameterError(p.name, reason)
        declared[p.name] = p
    return values


def _declare(node, p: Param):
    _integer_as_float(parameter_overrides(node), p.name, p.kind)
    if isinstance(p.default, list) and not p.default:
        # rclpy takes [] for a byte array: declare the type itself, and read "not set" as the empty default
        node.declare_parameter(p.name, Parameter.Type(ROS_TYPES[p.kind]), descriptor(p))
        try:
            return list(node.get_parameter(p.name).value or [])
        except ParameterUninitializedException:
            return []
    node.declare_parameter(p.name, p.default, descriptor(p))
    return node.get_parameter(p.name).value


def _integer_as_float(values: dict, name: str, kind: str):
    """An integer given for a floating-point parameter (-p real_time_factor:=10) is taken as that float."""
    given = values.get(name)
    if given is None:
        return
    if kind == "double" and given.type_ == Parameter.Type.INTEGER:
        values[name] = Parameter(name, Parameter.Type.DOUBLE, float(given.value))
    elif kind == "double_array" and given.type_ == Parameter.Type.INTEGER_ARRAY:
        values[name] = Parameter(name, Parameter.Type.DOUBLE_ARRAY, [float(v) for v in given.value])


def closest_parameter(node, name: str) -> str:
    """' (did you mean NAME?)' for the declared parameter closest to a name, or ''."""
    import difflib

    close = difflib.get_close_matches(name, list(node.list_parameters([], 0).names), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def warn_undeclared_overrides(node) -> list:
    """A warning for each value given at start (-p, a parameter file) that no parameter of the node declares (a
    misspelt name is otherwise ignored without a word); the names."""
    names = sorted(n for n in parameter_overrides(node) if not node.has_parameter(n))
    for n in names:
        node.get_logger().warning(f"parameter {n!r} given at start is not one of {node.get_name()}'s: ignored"
                                  f"{closest_parameter(node, n)}")
    return names


class CheckedParameters:
    """A node's parameter sets, answered with reasons (a mixin before rclpy's Node): a name that no parameter
    declares is refused naming it and the closest one (rclpy's own answer names neither), an empty name is
    refused, an integer for a floating-point parameter is taken as that float, and a value its Param refuses (not
    among its choices, an array of the wrong size or out of range: ``Param.refusal``) is refused with that
    reason."""

    def set_parameters_atomically(self, parameter_list):
        checked = []
        for prm in parameter_list:
            if not prm.name:
                return SetParametersResult(successful=False, reason="a parameter needs a name")
            if not self.has_parameter(prm.name):
                return SetParametersResult(successful=False,
                                           reason=f"no parameter {prm.name!r} on {self.get_name()}"
                                                  f"{closest_parameter(self, prm.name)}")
            kind = {ParameterType.PARAMETER_DOUBLE: "double", ParameterType.PARAMETER_DOUBLE_ARRAY: "double_array"}
            values = {prm.name: prm}
            _integer_as_float(values, prm.name, kind.get(self.describe_parameter(prm.name).type, ""))
            p = getattr(self, "declared_params", {}).get(prm.name)
            reason = p.refusal(values[prm.name].value) if p is not None and not p.read_only else ""
            if reason:
                return SetParametersResult(successful=False, reason=f"{prm.name}: {reason}")
            checked.append(values[prm.name])
        return super().set_parameters_atomically(checked)


def declare_with_model(node, table) -> tuple:
    """Declare a table that holds the model source (MODEL) and home_alt_m: the model first, then the rest, whose
    home_alt_m defaults to the model's altitude_m, so that a vehicle's GNSS altitude, its barometer and the
    atmosphere it flies in agree unless home_alt_m is given.  (values, model)."""
    first = [p for p in table if p.name in ("model_preset", "model_params_file")]
    values = declare_parameters(node, first)
    model = model_params_of(values)
    values.update(declare_parameters(node, [p for p in table if p not in first],
                                     defaults={"home_alt_m": float(model.altitude_m)}))
    return values, model


def model_params_of(values: dict) -> AerostatParams:
    """The model parameter set named by the model_preset / model_params_file parameters."""
    path = values["model_params_file"]
    return load_params(path) if path else preset(values["model_preset"])
