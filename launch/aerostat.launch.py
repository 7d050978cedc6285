"""Launch the aerostat stack on a ROS 2 install: ros2 launch aerostat_ros aerostat.launch.py [namespace:=/aerostat]
[use_sim_time:=true] [preset:=demo_15m].  The stack is aerostat_ros.stack, as for aerostat-bringup."""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from aerostat_ros.contract import DEFAULT_NAMESPACE
from aerostat_ros.stack import STACK


def generate_launch_description():
    config = os.path.join(get_package_share_directory("aerostat_ros"), "config")
    use_sim_time = LaunchConfiguration("use_sim_time")
    args = [DeclareLaunchArgument("namespace", default_value=DEFAULT_NAMESPACE, description="the nodes' namespace"),
            DeclareLaunchArgument("use_sim_time", default_value="true",
                                  description="every node but the sim on the sim's /clock"),
            DeclareLaunchArgument("preset", default_value="demo_15m", description="model preset for every node")]
    nodes = [Node(package="aerostat_ros", executable=n.name, name=n.name, namespace=LaunchConfiguration("namespace"),
                  output="screen",
                  parameters=[os.path.join(config, n.params_file), {"model_preset": LaunchConfiguration("preset")},
                              {"use_sim_time": False if n.owns_clock else use_sim_time}])
             for n in STACK]
    return LaunchDescription(args + nodes)
