"""Sensor models of the vehicle, ROS-free: IMU, GNSS, barometer and magnetometer, each in its own module, read
from the model's state at their own rates on sim time (suite.py), seeded and deterministic.  Their equations and
the parts their defaults come from are in docs/sensors.md."""
