# ROS parameters of the aerostat_mavlink_bridge node (floats written as floats).
/**/aerostat_mavlink_bridge:   # any namespace (a fleet runs one per vehicle)
  ros__parameters:
    system_id: 1
    # QGroundControl listens on 14550, MAVSDK and other offboard APIs on 14540 (as with PX4 SITL)
    endpoints: ["udpout:127.0.0.1:14550", "udpout:127.0.0.1:14540"]
    bind_address: "127.0.0.1"
    signing_key_file: ""
    home_lat_deg: 31.025
    home_lon_deg: 121.433
    # home_alt_m: the model's altitude unless set here (0 m for demo_15m, 20000 m for stratospheric)
    manual_max_force_n: 50.0
    manual_max_moment_nm: 300.0
    manual_timeout_s: 0.5
    manual_z_center: 500
    poll_rate_hz: 200.0
    # flight modes, the fence and the failsafes (docs/model.md §21; MAVLink NAV_*, FENCE_*, FS_GCS_*)
    nav_cruise_speed_mps: 1.5
    nav_wp_radius_m: 5.0
    nav_velocity_max_mps: 1.0
    nav_climb_max_mps: 0.3
    nav_yaw_rate_max_radps: 0.1
    nav_loiter_speed_mps: 0.5
    fence_enable: false
    fence_action: 1
    fence_radius_m: 0.0
    fs_gcs_enable: 0
    fs_gcs_timeout_s: 5.0
    rate_heartbeat_hz: 1.0
    rate_sys_status_hz: 1.0
    rate_attitude_hz: 10.0
    rate_attitude_quaternion_hz: 10.0
    rate_global_position_int_hz: 5.0
    rate_local_position_ned_hz: 5.0
    rate_gps_raw_int_hz: 2.0
    rate_vfr_hud_hz: 4.0
    rate_home_position_hz: 0.5
    rate_extended_sys_state_hz: 1.0
    rate_system_time_hz: 1.0
    rate_nacelle_hz: 5.0
    rate_actuators_hz: 5.0
    model_preset: demo_15m
    model_params_file: ""
