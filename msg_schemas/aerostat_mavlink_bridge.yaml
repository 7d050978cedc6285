# The contract of the aerostat_mavlink_bridge node (aerostat_ros.nodes.mavlink_bridge_node): the ROS topics it
# reads and writes (`ref: NODE/KEY` = the same topic as in that node's contract), and the parameters it shows
# to ground stations over the MAVLink parameter protocol.
node: aerostat_mavlink_bridge
frames:
  body: base_link

topics:
  odom:
    ref: aerostat_sim/odom
    direction: subscribe
  thruster_state:
    ref: aerostat_sim/thruster_state
    direction: subscribe
  nacelle_joint_states:
    ref: aerostat_sim/nacelle_joint_states
    direction: subscribe
  sling_wrench:
    ref: aerostat_sim/sling_wrench
    direction: subscribe
  sim_armed:
    ref: aerostat_sim/armed
    direction: subscribe
  sim_fault:
    ref: aerostat_sim/fault
    direction: subscribe
  wind:
    ref: aerostat_sim/wind
    direction: subscribe
  wrench_request:
    ref: aerostat_allocator/wrench_request
    direction: publish
  position_setpoint:
    ref: aerostat_controller/position_setpoint
    direction: publish
  velocity_setpoint:
    ref: aerostat_controller/velocity_setpoint
    direction: publish
  path:
    ref: aerostat_controller/path
    direction: publish
  diagnostics:
    name: /diagnostics
    type: diagnostic_msgs/msg/DiagnosticArray
    direction: publish
    rate: 1.0
    qos: {reliability: reliable, depth: 10}
    fields:
      status: {meaning: "one status 'aerostat_mavlink_bridge': links, peers, messages, malformed datagrams, wrong targets, refused unsigned messages, rejected parameter sets, unsupported commands"}

# Uses the sim's services (in the bridge's namespace): sim/arm (std_srvs/SetBool) for MAV_CMD_COMPONENT_ARM_DISARM,
# sim/reset (std_srvs/Trigger) for MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN; the controller's controller/idle (MANUAL and
# LAND) and its path_speed_mps parameter (the speed of go-to, RTL and missions).  The flight modes' setpoints go to
# the controller on the three topics above.

# MAVLink parameter id (at most 16 characters) -> the ROS parameter it shows.  node: bridge = this node.
# Every parameter goes over MAVLink as MAV_PARAM_TYPE_REAL32 holding its value (integers and booleans included:
# the one encoding every ground station reads the same); a set is checked against the ROS parameter's type and range.
mavlink_parameters:
  SIM_PHYS_HZ: {node: aerostat_sim, param: physics_rate_hz}
  SIM_PUB_HZ: {node: aerostat_sim, param: publish_rate_hz}
  SIM_RTF: {node: aerostat_sim, param: real_time_factor}
  SIM_LOCKSTEP: {node: aerostat_sim, param: lockstep}
  SIM_LOCK_STEPS: {node: aerostat_sim, param: lockstep_steps}
  SIM_CMD_TIMEOUT: {node: aerostat_sim, param: command_timeout_s}
  SIM_START_ARMED: {node: aerostat_sim, param: start_armed}
  SIM_WIND_SPD: {node: aerostat_sim, param: wind_speed_mps}
  SIM_WIND_DIR: {node: aerostat_sim, param: wind_from_deg}
  SIM_TURB_LVL: {node: aerostat_sim, param: wind_turbulence_level}
  SIM_WIND_TURB: {node: aerostat_sim, param: wind_turbulence_intensity_mps}
  MAV_SYSID: {node: bridge, param: system_id}
  HOME_LAT: {node: bridge, param: home_lat_deg}
  HOME_LON: {node: bridge, param: home_lon_deg}
  HOME_ALT: {node: bridge, param: home_alt_m}
  MAN_MAX_FORCE: {node: bridge, param: manual_max_force_n}
  MAN_MAX_MOMENT: {node: bridge, param: manual_max_moment_nm}
  MAN_TIMEOUT: {node: bridge, param: manual_timeout_s}
  MAN_Z_CENTER: {node: bridge, param: manual_z_center}
  SR_HEARTBEAT: {node: bridge, param: rate_heartbeat_hz}
  SR_SYS_STATUS: {node: bridge, param: rate_sys_status_hz}
  SR_ATTITUDE: {node: bridge, param: rate_attitude_hz}
  SR_ATT_QUAT: {node: bridge, param: rate_attitude_quaternion_hz}
  SR_GLOBAL_POS: {node: bridge, param: rate_global_position_int_hz}
  SR_LOCAL_POS: {node: bridge, param: rate_local_position_ned_hz}
  SR_GPS_RAW: {node: bridge, param: rate_gps_raw_int_hz}
  SR_VFR_HUD: {node: bridge, param: rate_vfr_hud_hz}
  SR_HOME: {node: bridge, param: rate_home_position_hz}
  SR_EXT_STATE: {node: bridge, param: rate_extended_sys_state_hz}
  SR_SYS_TIME: {node: bridge, param: rate_system_time_hz}
  SR_NACELLE: {node: bridge, param: rate_nacelle_hz}
  SR_ACTUATORS: {node: bridge, param: rate_actuators_hz}
  SR_CUR_MODE: {node: bridge, param: rate_current_mode_hz}
  SR_WIND_COV: {node: bridge, param: rate_wind_cov_hz}
  SR_WIND: {node: bridge, param: rate_wind_hz}
  SR_MIS_CUR: {node: bridge, param: rate_mission_current_hz}
  SR_POS_TARGET: {node: bridge, param: rate_position_target_hz}
  SR_FENCE: {node: bridge, param: rate_fence_status_hz}
  NAV_CRUISE_SPD: {node: bridge, param: nav_cruise_speed_mps}
  NAV_WP_RADIUS: {node: bridge, param: nav_wp_radius_m}
  NAV_VEL_MAX: {node: bridge, param: nav_velocity_max_mps}
  NAV_CLIMB_MAX: {node: bridge, param: nav_climb_max_mps}
  NAV_YAWRATE_MAX: {node: bridge, param: nav_yaw_rate_max_radps}
  NAV_LOIT_SPD: {node: bridge, param: nav_loiter_speed_mps}
  FENCE_ENABLE: {node: bridge, param: fence_enable}
  FENCE_ACTION: {node: bridge, param: fence_action}
  FENCE_RADIUS: {node: bridge, param: fence_radius_m}
  FS_GCS_ENABLE: {node: bridge, param: fs_gcs_enable}
  FS_GCS_TIMEOUT: {node: bridge, param: fs_gcs_timeout_s}
