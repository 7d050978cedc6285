# The contract of the aerostat_controller node (aerostat_ros.nodes.controller_node): the reference station-keeping
# and path-following controller (docs/model.md §20).  It reads what a real vehicle has (the estimator's odometry, or
# the sim's with state_source truth; the nacelle's swing, what the allocator achieved; never the true wind) and
# writes the wrench request for the allocator.
node: aerostat_controller
frames:
  world: odom
  body: base_link

topics:
  odom:
    ref: aerostat_sim/odom
    direction: subscribe
  odom_estimate:
    ref: aerostat_estimator/odom_estimate
    direction: subscribe
  nacelle_joint_states:
    ref: aerostat_sim/nacelle_joint_states
    direction: subscribe
  achieved:
    ref: aerostat_allocator/achieved
    direction: subscribe
  position_setpoint:
    name: controller/position_setpoint
    type: geometry_msgs/msg/PoseStamped
    direction: subscribe
    frame: odom
    qos: {reliability: reliable, depth: 10}
    fields:
      pose.position: {unit: m, meaning: "the position to hold, odom (ENU); the mode becomes position_hold"}
      pose.orientation: {unit: quaternion, meaning: "its yaw is the heading to hold (an all-zero quaternion: keep the heading it has)"}
  velocity_setpoint:
    name: controller/velocity_setpoint
    type: geometry_msgs/msg/TwistStamped
    direction: subscribe
    frame: odom
    qos: {reliability: reliable, depth: 10}
    fields:
      twist.linear: {unit: m/s, meaning: "the velocity to fly, odom (ENU); the mode becomes velocity"}
      twist.angular.z: {unit: rad/s, meaning: "yaw rate (ENU: counter-clockwise from above)"}
  path:
    name: controller/path
    type: nav_msgs/msg/Path
    direction: subscribe
    frame: odom
    qos: {reliability: reliable, depth: 1}
    max_bytes: 262144     # 1000 poses of about 100 bytes each, with room for long frame ids
    fields:
      poses: {unit: m, meaning: "at most 1000 waypoints in odom (ENU), flown in order, each reached within acceptance_radius_m; then it holds at the last; the mode becomes path. The speed: poses stamped later than the path say when the vehicle is to be there, so the path's speed is its length (from where the vehicle is, through every waypoint) over the last pose's stamp less the path's; poses stamped as the path (or zero) fly at path_speed_mps"}
  wrench_request:
    ref: aerostat_allocator/wrench_request
    direction: publish
  diagnostics:
    name: /diagnostics
    type: diagnostic_msgs/msg/DiagnosticArray
    direction: publish
    rate: 1.0
    qos: {reliability: reliable, depth: 10}
    fields:
      status: {meaning: "one status 'aerostat_controller': mode, tracking errors, saturation, integrator forces, path waypoint, setpoints accepted and rejected; ERROR while the odometry is stale"}

services:
  hold:
    name: controller/hold
    type: std_srvs/srv/Trigger
    meaning: hold the position and heading the vehicle has now (mode position_hold)
  idle:
    name: controller/idle
    type: std_srvs/srv/Trigger
    meaning: "stop controlling: no more wrench requests (mode idle, the start mode; MANUAL flying from a ground station needs it)"
