"""Every node's parameter table, one module each, as tuples of ``aerostat_ros.param.Param``.  ROS-free: the nodes
declare them (nodes/node_parameters.py), the bridge shows those with a MAVLink id, docs/ros_interface.md is
generated from them, config/*.yaml is checked against them.  common.py holds the facts every node shares."""

# node -> its table's module here, in the order docs/ros_interface.md shows them
MODULES = {"aerostat_sim": "sim", "aerostat_allocator": "allocator", "aerostat_estimator": "estimator",
           "aerostat_controller": "controller", "aerostat_mavlink_bridge": "bridge", "aerostat_viewer": "viewer",
           "aerostat_recorder": "recorder"}


def table_of(node: str) -> tuple:
    """A node's parameter table by the node's name (KeyError for a node without one)."""
    from importlib import import_module

    return import_module(f"{__name__}.{MODULES[node]}").PARAMS
