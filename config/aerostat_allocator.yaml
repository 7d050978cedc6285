# ROS parameters of the aerostat_allocator node (floats written as floats).
# model_preset / model_params_file must name the same model as the sim's (config/aerostat_sim.yaml).
/**/aerostat_allocator:   # any namespace (a fleet runs one per vehicle)
  ros__parameters:
    mode: constrained
    force_weight: 1.0
    moment_weight: 0.0            # 0 = 1/arm^2
    thruster_failed: [false, false, false, false]
    use_tilt_rate_limit: true
    max_rate_limit_interval_s: 1.0
    model_preset: demo_15m
    model_params_file: ""
