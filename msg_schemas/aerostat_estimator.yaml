# The contract of the aerostat_estimator node (aerostat_ros.nodes.estimator_node): the navigation filter of one
# vehicle (docs/estimation.md).  It reads the sensor topics, never the truth, and writes the estimate as odometry,
# its transform and its status.
node: aerostat_estimator
frames:
  world: odom
  body: base_link
  estimate: base_link_estimate   # the estimate's frame (the parameter child_frame_id): base_link is the truth's

topics:
  imu:
    ref: aerostat_sim/imu
    direction: subscribe
    qos: {reliability: reliable, depth: 100}
  gnss_fix:
    ref: aerostat_sim/gnss_fix
    direction: subscribe
    qos: {reliability: reliable, depth: 100}
  gnss_velocity:
    ref: aerostat_sim/gnss_velocity
    direction: subscribe
    qos: {reliability: reliable, depth: 100}
  baro_pressure:
    ref: aerostat_sim/baro_pressure
    direction: subscribe
    qos: {reliability: reliable, depth: 100}
  mag_field:
    ref: aerostat_sim/mag_field
    direction: subscribe
    qos: {reliability: reliable, depth: 100}
  odom_estimate:
    name: odom/estimate
    type: nav_msgs/msg/Odometry
    direction: publish
    frame: odom
    child_frame: base_link_estimate
    rate: imu_rate_hz
    qos: {reliability: reliable, depth: 10}
    fields:
      pose.pose: {unit: "m, quaternion", meaning: "the estimated pose of base_link in odom (ENU, FLU), at the newest IMU sample's stamp; before alignment (the first GNSS fix) a message with no state, covariance[0] = -1, so a lock-stepped controller answers its frame"}
      pose.covariance: {unit: "m^2, rad^2", meaning: "the filter's own: position (ENU) and attitude (small rotations about odom's axes), row-major 6x6"}
      twist.twist: {unit: "m/s, rad/s", meaning: "velocity and rates in child_frame_id (FLU), as the sim's odom"}
      twist.covariance: {unit: "(m/s)^2, (rad/s)^2", meaning: "velocity (FLU) and rates: the gyro bias's uncertainty and white noise"}
  tf:
    name: /tf
    type: tf2_msgs/msg/TFMessage
    direction: publish
    frame: odom
    rate: imu_rate_hz
    when: publish_tf
    qos: {reliability: reliable, depth: 100}
    fields:
      transforms: {unit: "m, quaternion", meaning: "odom -> child_frame_id (base_link_estimate), the estimate's pose, stamped as odom/estimate: beside the truth's odom -> base_link, not its parent (REP-105 gives a frame one parent)"}
  status:
    name: estimator/status
    type: diagnostic_msgs/msg/DiagnosticStatus
    direction: publish
    rate: diagnostics_rate_hz
    qos: {reliability: reliable, depth: 10}
    fields:
      values: {meaning: "the 'aerostat_estimator' status of /diagnostics (flags, sigmas, test ratios, counts) on the estimator's own topic, which the bridge reads (docs/security.md)"}
  diagnostics:
    name: /diagnostics
    type: diagnostic_msgs/msg/DiagnosticArray
    direction: publish
    rate: diagnostics_rate_hz
    qos: {reliability: reliable, depth: 10}
    fields:
      status: {meaning: "one status 'aerostat_estimator': ERROR aligning or with the position not good enough, WARN coasting or glitching; flags, sigmas, test ratios and every count of what it fused and refused"}

services:
  reset:
    name: estimator/reset
    type: std_srvs/srv/Trigger
    meaning: "start the filter again: it waits for the next GNSS fix to align (the counters are kept); it also resets itself when sim time goes back"
