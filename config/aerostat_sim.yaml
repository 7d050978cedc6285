# ROS parameters of the aerostat_sim node (floats written as floats).
/**/aerostat_sim:   # any namespace (a fleet runs one per vehicle)
  ros__parameters:
    physics_rate_hz: 200.0
    publish_rate_hz: 50.0
    real_time_factor: 1.0
    lockstep: false
    lockstep_steps: 1
    command_timeout_s: 0.5
    publish_clock: true
    start_armed: false             # the full stack: arm from the ground station or /aerostat/sim/arm
    model_preset: demo_15m
    model_params_file: ""
