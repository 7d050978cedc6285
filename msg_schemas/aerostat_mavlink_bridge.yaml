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
  odom_estimate:
    ref: aerostat_estimator/odom_estimate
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
  sensor_status:
    ref: aerostat_sim/sensor_status
    direction: subscribe
  estimator_status:
    ref: aerostat_estimator/status
    direction: subscribe
  wind:
    ref: aerostat_sim/wind
    direction: subscribe
  power_battery:
    ref: aerostat_sim/power_battery
    direction: subscribe
  imu:
    ref: aerostat_sim/imu
    direction: subscribe
  gnss_fix:
    ref: aerostat_sim/gnss_fix
    direction: subscribe
  gnss_velocity:
    ref: aerostat_sim/gnss_velocity
    direction: subscribe
  baro_pressure:
    ref: aerostat_sim/baro_pressure
    direction: subscribe
  baro_temperature:
    ref: aerostat_sim/baro_temperature
    direction: subscribe
  mag_field:
    ref: aerostat_sim/mag_field
    direction: subscribe
  sim_diagnostics:
    name: /diagnostics
    type: diagnostic_msgs/msg/DiagnosticArray
    direction: subscribe
    qos: {reliability: reliable, depth: 10}
    max_bytes: 1048576    # the sim's: 2.5 kB a vehicle (measured), so 160 kB for the 64 a sim takes
    fields:
      status: {meaning: "of this vehicle: the sim's 'aerostat_sim' and the controller's 'aerostat_controller' (is the loop keeping up); the sensors' and the estimator's statuses come on their own topics (sensor_status, estimator_status), not from here"}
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
# LAND).  The flight modes' setpoints go to the controller on the three topics above; a path carries its speed in
# its poses' stamps (aerostat_controller's path).

# The MAVLink parameters (id -> the ROS parameter it shows, the sim's or the bridge's) are the Params with a
# mavlink_id in aerostat_ros/parameters/ (docs/ros_interface.md lists them).  Every parameter goes over MAVLink as
# MAV_PARAM_TYPE_REAL32 holding its value (integers and booleans included: the one encoding every ground station
# reads the same); a set is checked against the ROS parameter's type and range.
