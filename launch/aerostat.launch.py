"""Launch the aerostat stack on a ROS 2 install: ros2 launch aerostat_ros aerostat.launch.py"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch_ros.actions import Node

# the executables, each with its parameter file in share/aerostat_ros/config
NODES = [("aerostat_sim", "aerostat_sim.yaml"), ("aerostat_allocator", "aerostat_allocator.yaml"),
         ("aerostat_mavlink_bridge", "aerostat_mavlink_bridge.yaml")]


def generate_launch_description():
    config = os.path.join(get_package_share_directory("aerostat_ros"), "config")
    return LaunchDescription([
        Node(package="aerostat_ros", executable=exe, name=exe, output="screen",
             parameters=[os.path.join(config, params)])
        for exe, params in NODES
    ])
