"""Every third-party module the package imports at run time is declared: in setup.py's install_requires, and in
package.xml (a rosdep key, or the comment naming the pip-only ones)."""

import ast
import re
import sys

from ros_helpers import ROOT

# import name -> distribution name, where they differ
DISTRIBUTION = {"yaml": "PyYAML", "mcap_ros2": "mcap-ros2-support", "foxglove": "foxglove-sdk", "re2": "google-re2"}
ROS = {"rclpy", "rcl_interfaces", "builtin_interfaces", "std_msgs", "geometry_msgs", "nav_msgs", "sensor_msgs",
       "std_srvs", "rosgraph_msgs", "diagnostic_msgs", "ament_index_python", "launch", "launch_ros",
       "visualization_msgs", "tf2_msgs", "simulation_interfaces"}


def runtime_imports():
    found = set()
    for path in (ROOT / "aerostat_ros").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                found |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split(".")[0])
    return {m for m in found if m not in sys.stdlib_module_names and m != "aerostat_ros"}


def test_every_runtime_import_is_declared():
    setup = (ROOT / "setup.py").read_text()
    requires = set(re.findall(r'"([A-Za-z0-9_.-]+)"', setup.split("install_requires=", 1)[1].split("]", 1)[0]))
    package = (ROOT / "package.xml").read_text()
    missing_setup, missing_package = [], []
    for module in sorted(runtime_imports()):
        if module in ROS:
            if f"<exec_depend>{module}</exec_depend>" not in package and module not in ("ament_index_python",
                                                                                      "launch", "launch_ros"):
                missing_package.append(module)
            continue
        dist = DISTRIBUTION.get(module, module)
        if dist not in requires:
            missing_setup.append(dist)
        if f"python3-{module}" not in package and module not in package:
            missing_package.append(module)
    assert not missing_setup and not missing_package, (missing_setup, missing_package)
