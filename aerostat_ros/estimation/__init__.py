"""State estimation, ROS-free: an error-state Kalman filter that flies the vehicle on its sensors (IMU, GNSS,
barometer, magnetometer) as an autopilot's navigation filter does.  Its equations are in docs/estimation.md."""
