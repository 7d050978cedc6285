"""Every node's parameter table, one module each, as tuples of ``aerostat_ros.param.Param``.  ROS-free: the nodes
declare them (nodes/node_parameters.py), the bridge shows those with a MAVLink id, docs/ros_interface.md is
generated from them, config/*.yaml is checked against them.  common.py holds the facts every node shares."""
