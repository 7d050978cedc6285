# ROS parameters of the aerostat_estimator node (its table: aerostat_ros/parameters/estimator.py,
# docs/ros_interface.md).  The noise figures and mounts match the sim's sensors (config/aerostat_sim.yaml).
/**/aerostat_estimator:   # any namespace (a fleet runs one per vehicle)
  ros__parameters:
    home_lat_deg: 31.025
    home_lon_deg: 121.433
    fusion_delay_s: 0.15
    innovation_gate: 25.0
    gnss_timeout_s: 1.0
    horizontal_sigma_limit_m: 5.0
    vertical_sigma_limit_m: 5.0
    child_frame_id: base_link_estimate
    model_preset: demo_15m
    model_params_file: ""
