from glob import glob
import os

from setuptools import find_packages, setup

package_name = "aerostat_ros"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        (os.path.join("share", package_name, "config"), glob("config/*.yaml")),
        (os.path.join("share", package_name, "launch"), glob("launch/*.launch.py")),
        (os.path.join("share", package_name, "msg_schemas"), glob("msg_schemas/*.yaml")),
        (os.path.join("share", package_name, "docs"), ["docs/foxglove_layout.json"]),
    ],
    # every runtime import (versions pinned in requirements.txt; rclpy and the message packages come from ROS)
    install_requires=["setuptools", "numpy", "scipy", "numba", "PyYAML", "matplotlib", "tqdm", "ambiance",
                      "pymavlink", "dask", "distributed", "mcap",
                      "mcap-ros2-support", "foxglove-sdk", "gymnasium", "pvlib", "google-re2"],
    # pip install .[rl]: what examples/train_ppo.py trains with (torch comes with stable-baselines3; not in CI)
    extras_require={"rl": ["stable-baselines3>=2.9,<3", "torch>=2.9"]},
    zip_safe=True,
    maintainer="aerostat_ros developers",
    maintainer_email="aerostat-ros@example.org",
    description="ROS 2 simulator of a saucer-shaped stratospheric aerostat with an under-slung nacelle",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "aerostat_baseline = aerostat_ros.cli.baseline:main",
            "aerostat-study = aerostat_ros.cli.study:main",
            "aerostat_sim = aerostat_ros.nodes.sim_node:main",
            "aerostat_allocator = aerostat_ros.nodes.allocator_node:main",
            "aerostat_mavlink_bridge = aerostat_ros.nodes.mavlink_bridge_node:main",
            "aerostat_controller = aerostat_ros.nodes.controller_node:main",
            "aerostat_estimator = aerostat_ros.nodes.estimator_node:main",
            "aerostat-record = aerostat_ros.nodes.recorder_node:main",
            "aerostat_viewer = aerostat_ros.nodes.viewer_node:main",
            "aerostat-plot = aerostat_ros.cli.plot:main",
            "aerostat-bringup = aerostat_ros.nodes.bringup:main",
        ],
    },
)
