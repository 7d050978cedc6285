"""aerostat_ros: a ROS 2 simulator of a saucer-shaped stratospheric aerostat with an under-slung nacelle."""

__version__ = "0.1.0"
