"""Launch the aerostat stack on a ROS 2 install: ros2 launch aerostat_ros aerostat.launch.py [namespace:=/aerostat]
[use_sim_time:=true] [preset:=demo_15m] [vehicles:=1] [spacing:=50.0] [view:=true] [allocator_in_sim:=false].  The
stack is
aerostat_ros.stack.plan, as for aerostat-bringup: vehicles:=N > 1 is a fleet in one sim with an allocator and a
MAVLink bridge per vehicle (allocator_in_sim:=true: the allocators in the sim's process)."""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch_ros.actions import Node

from aerostat_ros.contract import DEFAULT_NAMESPACE
from aerostat_ros.stack import FLEET_SPACING_M, plan


def nodes(context):
    config = os.path.join(get_package_share_directory("aerostat_ros"), "config")
    get = context.launch_configurations.get
    planned = plan(int(get("vehicles", "1")), get("namespace", DEFAULT_NAMESPACE),
                   get("use_sim_time", "true").lower() == "true", get("preset") or None,
                   get("view", "true").lower() == "true", get("allocator_in_sim", "false").lower() == "true",
                   float(get("spacing", str(FLEET_SPACING_M))))
    return [Node(package="aerostat_ros", executable=p.node.name, name=p.node.name, namespace=p.namespace,
                 output="screen", parameters=[os.path.join(config, p.node.params_file),
                                              {**p.parameters, **{k: os.path.join(config, f)
                                                                  for k, f in p.file_parameters.items()}}])
            for p in planned]


def generate_launch_description():
    return LaunchDescription([
        DeclareLaunchArgument("namespace", default_value=DEFAULT_NAMESPACE, description="the nodes' namespace"),
        DeclareLaunchArgument("use_sim_time", default_value="true",
                              description="every node but the sim on the sim's /clock"),
        DeclareLaunchArgument("preset", default_value="", description="model preset for every node (empty: the "
                                                                      "parameter files')"),
        DeclareLaunchArgument("vehicles", default_value="1", description="a fleet of N vehicles in one sim"),
        DeclareLaunchArgument("spacing", default_value=str(FLEET_SPACING_M),
                              description="a fleet's vehicles start this far apart, m, in a row to the east"),
        DeclareLaunchArgument("view", default_value="true",
                              description="the live view (Foxglove on 127.0.0.1:8765, RViz markers)"),
        DeclareLaunchArgument("allocator_in_sim", default_value="false",
                              description="each vehicle's allocator in the sim's process (one hop less)"),
        OpaqueFunction(function=nodes),
    ])
