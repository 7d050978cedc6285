# ROS parameters of the aerostat_controller node (the controller's table: aerostat_ros/control/params.py, README).
/**/aerostat_controller:   # any namespace (a fleet runs one per vehicle)
  ros__parameters:
    position_gain_per_s: 0.1
    max_speed_mps: 2.0
    leash_m: 15.0
    acceptance_radius_m: 5.0
    path_speed_mps: 1.5
    odometry_timeout_s: 0.5
    max_forward_force_n: 200.0
    model_preset: demo_15m
    model_params_file: ""
