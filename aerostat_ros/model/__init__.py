"""The physics core (numpy/scipy/numba only; imports neither rclpy nor pymavlink)."""
