"""Every node's parameter table, one module each, as tuples of ``aerostat_ros.param.Param``.  ROS-free: the nodes
declare them (nodes/common.py), the bridge shows those with a MAVLink id, docs/ros_interface.md is generated from
them, config/*.yaml is checked against them."""
