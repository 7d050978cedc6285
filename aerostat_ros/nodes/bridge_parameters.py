"""The MAVLink parameter table of aerostat_mavlink_bridge (parameters/bridge.py ``mavlink_table``): the vehicle's
ParameterStore over the bridge's own ROS parameters and the sim's (cached, refreshed from the sim node), each set
checked against the ROS parameter's type and range."""

from __future__ import annotations

import math

from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient

from aerostat_ros.mavlink import mavlink2 as mav
from aerostat_ros.mavlink.param_protocol import ParameterStore

# Every parameter goes over MAVLink as REAL32 holding its value: the one encoding QGroundControl, MAVProxy,
# MAVSDK and pymavlink all read the same for a generic autopilot (C-cast integers are read bytewise by MAVSDK and
# QGroundControl, bytewise integers as floats by MAVProxy).  Integers and booleans are exact in a float32 up to
# 2^24; the table's integer parameters stay far below it (tested).
PARAM_TYPE = mav.MAV_PARAM_TYPE_REAL32
FLOAT32_EXACT_INT = 2 ** 24


def _from_float(current, value: float, low=None, high=None):
    """The MAVLink float as the ROS parameter's type within [low, high], or ValueError naming the valid range."""
    span = f"{low:g}..{high:g}" if low is not None and high is not None else None
    if not math.isfinite(value):
        raise ValueError(f"{span + ', ' if span else ''}got {value}")
    if isinstance(current, bool):
        if value not in (0.0, 1.0):
            raise ValueError(f"0 or 1, got {value:g}")
        return bool(value)
    if isinstance(current, int):
        if value != math.floor(value) or abs(value) > FLOAT32_EXACT_INT:
            raise ValueError(f"{'an integer ' + span if span else 'an integer'}, got {value:g}")
        new = int(value)
    else:
        new = float(value)
    if span is not None and not low <= new <= high:
        raise ValueError(f"{span}, got {value:g}")
    return new


class BridgeParameters(ParameterStore):
    """The MAVLink parameter table (parameters/bridge.py ``mavlink_table``) over this node's parameters and the
    sim's (cached, refreshed from the sim node)."""

    def __init__(self, node, table: dict):
        self.node = node
        self.table = table               # MAVLink id -> (owner "sim" or "bridge", Param)
        self._ids = list(table)
        self.sim_values = {}
        self.sim_node = node.get_parameter("sim_node").value   # beside the bridge, or a fleet's one /aerostat_sim
        self.sim_client = AsyncParameterClient(node, self.sim_node)

    def ids(self):
        return self._ids

    def metadata(self):
        """Each MAVLink parameter as its Param says it: the one table's description, unit, range and default."""
        return [{"name": pid, "description": p.description, "unit": p.unit, "min": p.low, "max": p.high,
                 "default": p.default, "kind": p.kind, "ros_name": p.name, "read_only": p.read_only,
                 "node": "aerostat_sim" if owner == "sim" else "aerostat_mavlink_bridge"}
                for pid, (owner, p) in self.table.items()]

    def value(self, pid):
        owner, p = self.table[pid]
        if owner == "bridge":
            return self.node.get_parameter(p.name).value
        return self.sim_values.get(p.name)

    def get(self, pid):
        v = self.value(pid)
        if v is None:
            return None
        return float(v), PARAM_TYPE

    def set(self, pid, value, done):
        owner, p = self.table[pid]
        current = self.value(pid)
        if current is None:
            done(False, "value not known yet")
            return
        try:
            new = _from_float(current, value, p.low, p.high)
        except ValueError as exc:
            done(False, str(exc))
            return
        if owner == "bridge":
            try:
                result = self.node.set_parameters([Parameter(p.name, value=new)])[0]
            except Exception as exc:  # noqa: BLE001 - read-only, wrong type: all refusals
                done(False, str(exc) or type(exc).__name__)
                return
            done(result.successful, result.reason)
            return
        if not self.sim_client.services_are_ready():
            done(False, f"{self.sim_node} not reachable")
            return
        future = self.sim_client.set_parameters([Parameter(p.name, value=new)])

        def finished(f):
            try:
                r = f.result().results[0]
            except Exception as exc:  # noqa: BLE001 - the call's failure, whatever it is, is the answer to the set
                done(False, f"{self.sim_node}: {exc}")
                return
            if r.successful:
                self.sim_values[p.name] = new
            done(r.successful, r.reason)

        future.add_done_callback(finished)

    def refresh(self):
        if not self.sim_client.services_are_ready():
            return
        names = [p.name for owner, p in self.table.values() if owner == "sim"]
        future = self.sim_client.get_parameters(names)

        def finished(f):
            try:
                values = f.result().values
            except Exception:  # noqa: BLE001 - try again at the next refresh
                return
            for n, v in zip(names, values):
                value = parameter_value_to_python(v)
                if value is not None:
                    self.sim_values[n] = value

        future.add_done_callback(finished)
