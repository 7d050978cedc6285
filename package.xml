<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>aerostat_ros</name>
  <version>0.1.0</version>
  <description>Real-time ROS 2 simulator of a saucer-shaped stratospheric aerostat with four vectored
    thrusters and a nacelle on a sling (double-body dynamics), with thrust allocation, a MAVLink bridge
    and stability studies.</description>
  <maintainer email="aerostat-ros@example.org">aerostat_ros developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>  <!-- on PyPI-only machines built from interfaces/tf2_msgs by make -->
  <exec_depend>simulation_interfaces</exec_depend>  <!-- likewise, from interfaces/simulation_interfaces -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- Runtime imports with no rosdep key we can vouch for, pinned in requirements.txt and declared in setup.py's
       install_requires (pip installs them): ambiance (ISA atmosphere), pymavlink (the MAVLink bridge),
       dask and distributed (study sweeps on a cluster), mcap and mcap_ros2 (recording runs, aerostat-plot),
       foxglove (foxglove-sdk: the live view), gymnasium (the reinforcement-learning environments,
       aerostat_ros.gym), pvlib (the sun's position, aerostat_ros.energy), re2 (google-re2: the entity name
       filters of simulation_interfaces).
       test_packaging keeps this list and the imports equal. -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
