# The topic contract of the aerostat_sim node: every topic and service it offers, as data.
# Code takes names, types, frames and limits from here (aerostat_ros/contract.py); tests check the live
# graph against it; README's interface table is generated from it.
# Frames: ROS side ENU (odom) / FLU (base_link), REP-103/105, each with the node's frame_prefix
# (e.g. aerostat1/base_link).  Units SI.
# Names: relative to the node's namespace (default /aerostat, so `odom` is /aerostat/odom; `-r __ns:=/other`
# moves them all), except the global /diagnostics, /clock, /tf and /tf_static.
node: aerostat_sim
frames:
  world: odom            # ENU, identity to map for this ground-truth sim
  body: base_link        # FLU, origin at the hull centre (centre of buoyancy = main-body CG)
  nacelle: nacelle       # at the nacelle's centre, axes as base_link (/tf)
  imu: imu_link          # the sensors' mounts (/tf_static), axes as base_link; the magnetometer sits with the IMU
  gnss: gnss_link
  baro: baro_link
  mag: mag_link

topics:
  odom:
    name: odom
    type: nav_msgs/msg/Odometry
    direction: publish
    frame: odom
    child_frame: base_link
    rate: publish_rate_hz
    qos: {reliability: reliable, depth: 10}
    fields:
      pose.pose.position: {unit: m, meaning: hull centre in odom (ENU)}
      pose.pose.orientation: {unit: quaternion, meaning: base_link (FLU) to odom (ENU)}
      twist.twist.linear: {unit: m/s, meaning: hull velocity in base_link (FLU)}
      twist.twist.angular: {unit: rad/s, meaning: hull angular rate in base_link (FLU)}
      pose.covariance: {unit: "m^2, rad^2", meaning: small non-zero diagonal (ground truth)}
  nacelle_offset:
    name: nacelle/offset
    type: geometry_msgs/msg/Vector3Stamped
    direction: publish
    frame: base_link
    rate: publish_rate_hz
    qos: {reliability: reliable, depth: 10}
    fields:
      vector: {unit: m, meaning: nacelle centre relative to the hull centre, in base_link (FLU)}
  nacelle_joint_states:
    name: nacelle/joint_states
    type: sensor_msgs/msg/JointState
    direction: publish
    frame: base_link
    rate: publish_rate_hz
    qos: {reliability: reliable, depth: 10}
    joints: [nacelle_swing_pitch, nacelle_swing_roll]
    fields:
      position: {unit: rad, meaning: "swing angles g1, g2 of docs/model.md §10.5: l = l (sin g1 cos g2, -sin g2, cos g1 cos g2) in FRD; g1 > 0 nacelle forward, g2 > 0 nacelle to the left"}
      velocity: {unit: rad/s, meaning: their rates}
  thrust_wrench:
    name: wrench/thrust
    type: geometry_msgs/msg/WrenchStamped
    direction: publish
    frame: base_link
    rate: publish_rate_hz
    qos: {reliability: reliable, depth: 10}
    fields:
      wrench.force: {unit: N, meaning: thrust force applied by the four thrusters, FLU}
      wrench.torque: {unit: N m, meaning: its moment about the hull centre, FLU}
  aero_wrench:
    name: wrench/aero
    type: geometry_msgs/msg/WrenchStamped
    direction: publish
    frame: base_link
    rate: publish_rate_hz
    qos: {reliability: reliable, depth: 10}
    fields:
      wrench.force: {unit: N, meaning: hull aerodynamic force, FLU}
      wrench.torque: {unit: N m, meaning: steady aerodynamic moment plus rotational damping about the hull centre, FLU (the Munk moment is in the added-mass terms)}
  sling_wrench:
    name: wrench/sling
    type: geometry_msgs/msg/WrenchStamped
    direction: publish
    frame: base_link
    rate: publish_rate_hz
    qos: {reliability: reliable, depth: 10}
    fields:
      wrench.force: {unit: N, meaning: "the sling's pull on the hull, FLU; the cable tension is its magnitude"}
      wrench.torque: {unit: N m, meaning: its moment about the hull centre, FLU}
  thruster_state:
    name: thrusters/state
    type: sensor_msgs/msg/JointState
    direction: publish
    rate: publish_rate_hz
    qos: {reliability: reliable, depth: 10}
    joints: [thruster_1, thruster_2, thruster_3, thruster_4]
    fields:
      position: {unit: rad, meaning: "actual tilt delta_i (0 = thrust up, right-handed about the thruster's outward radial axis; T1 front, T2 right, T3 rear, T4 left)"}
      velocity: {unit: rad/s, meaning: actual tilt rate}
      effort: {unit: N, meaning: actual thrust f_i}
  thruster_command:
    name: thrusters/command
    type: sensor_msgs/msg/JointState
    direction: subscribe
    qos: {reliability: reliable, depth: 10}
    joints: [thruster_1, thruster_2, thruster_3, thruster_4]
    fields:
      position: {unit: rad, meaning: commanded tilt delta_i, range: [-3.141592653589793, 3.141592653589793]}
      effort: {unit: N, meaning: commanded thrust f_i, range: [0.0, param:thrust_max_n]}
  armed:
    name: sim/armed
    type: std_msgs/msg/Bool
    direction: publish
    rate: on change (latched)
    qos: {reliability: reliable, depth: 1, durability: transient_local}
    fields:
      data: {meaning: "armed (true) or disarmed: zero thrust (false); what the ground station shows"}
  fault:
    name: sim/fault
    type: std_msgs/msg/String
    direction: publish
    rate: on change (latched)
    qos: {reliability: reliable, depth: 1, durability: transient_local}
    fields:
      data: {meaning: "the model fault holding the state (its class, time and cause), empty when none"}
  wind:
    name: wind
    type: geometry_msgs/msg/Vector3Stamped
    direction: publish
    frame: odom
    rate: publish_rate_hz
    qos: {reliability: reliable, depth: 10}
    fields:
      vector: {unit: m/s, meaning: "the wind acting on the hull now (mean + turbulence + gusts, or the fresh wind input), in odom (ENU): the velocity of the air, the direction it blows towards"}
  wind_input:
    name: wind/input
    type: geometry_msgs/msg/Vector3Stamped
    direction: subscribe
    frame: odom
    qos: {reliability: reliable, depth: 10}
    fields:
      vector: {unit: m/s, meaning: "a wind that replaces the sim's wind field while it is fresh (wind_input_timeout_s of sim time since it arrived), followed at most 0.2 m/s^2, odom (ENU); frame_id must be the odom frame (with the frame prefix) or empty", range: [-100.0, 100.0]}
  imu:
    name: imu/data
    type: sensor_msgs/msg/Imu
    direction: publish
    frame: imu_link
    rate: imu_rate_hz
    when: imu_enabled
    qos: {reliability: reliable, depth: 10}
    fields:
      angular_velocity: {unit: rad/s, meaning: "the gyro: angular rate in imu_link (FLU) with noise, bias, scale and misalignment (REP-145)"}
      linear_acceleration: {unit: m/s^2, meaning: "the accelerometer: specific force at the mount (lever arm included), +9.81 up when still and level"}
      orientation_covariance: {meaning: "element 0 is -1: no orientation (an IMU without a filter)"}
      angular_velocity_covariance: {unit: "(rad/s)^2", meaning: "diagonal: white noise plus the bias's spread"}
      linear_acceleration_covariance: {unit: "(m/s^2)^2", meaning: "diagonal: white noise plus the bias's spread"}
  gnss_fix:
    name: gnss/fix
    type: sensor_msgs/msg/NavSatFix
    direction: publish
    frame: gnss_link
    rate: gnss_rate_hz
    when: gnss_enabled
    qos: {reliability: reliable, depth: 10}
    fields:
      latitude: {unit: deg, meaning: "the antenna's noisy fix (WGS-84), stamped with the instant it is for and sent gnss_latency_s later"}
      altitude: {unit: m, meaning: "above the ellipsoid (taken as the geoid): the model's altitude_m at the NED origin, so it agrees with the air the model flies in"}
      position_covariance: {unit: m^2, meaning: "diagonal, ENU, from the receiver's error figures (type DIAGONAL_KNOWN)"}
      status: {meaning: "STATUS_FIX, service GPS | GLONASS | GALILEO"}
  gnss_velocity:
    name: gnss/velocity
    type: geometry_msgs/msg/TwistWithCovarianceStamped
    direction: publish
    frame: odom
    rate: gnss_rate_hz
    when: gnss_enabled
    qos: {reliability: reliable, depth: 10}
    fields:
      twist.twist.linear: {unit: m/s, meaning: "the antenna's noisy velocity over the ground, ENU"}
      twist.covariance: {unit: "(m/s)^2", meaning: "linear part diagonal; the angular part unknown (-1 on its diagonal)"}
  baro_pressure:
    name: baro/pressure
    type: sensor_msgs/msg/FluidPressure
    direction: publish
    frame: baro_link
    rate: baro_rate_hz
    when: baro_enabled
    qos: {reliability: reliable, depth: 10}
    fields:
      fluid_pressure: {unit: Pa, meaning: "ISA static pressure at the barometer's altitude, with noise and drift"}
      variance: {unit: Pa^2, meaning: "noise plus drift"}
  baro_temperature:
    name: baro/temperature
    type: sensor_msgs/msg/Temperature
    direction: publish
    frame: baro_link
    rate: baro_rate_hz
    when: baro_enabled
    qos: {reliability: reliable, depth: 10}
    fields:
      temperature: {unit: degC, meaning: "ISA air temperature at the barometer, with noise"}
      variance: {unit: K^2, meaning: "its noise"}
  mag_field:
    name: mag/field
    type: sensor_msgs/msg/MagneticField
    direction: publish
    frame: mag_link
    rate: mag_rate_hz
    when: mag_enabled
    qos: {reliability: reliable, depth: 10}
    fields:
      magnetic_field: {unit: T, meaning: "the Earth field at home (a dipole for its latitude) in mag_link (FLU), with hard iron and noise"}
      magnetic_field_covariance: {unit: T^2, meaning: "diagonal: its noise"}
  power_battery:
    name: power/battery
    type: sensor_msgs/msg/BatteryState
    direction: publish
    rate: power_rate_hz
    qos: {reliability: reliable, depth: 10}
    fields:
      voltage: {unit: V, meaning: "terminal voltage: the open-circuit voltage of the state of charge, plus current x internal resistance (docs/energy.md §4)"}
      current: {unit: A, meaning: "at the terminals, negative discharging (REP: BatteryState)"}
      charge: {unit: Ah, meaning: "charge left (coulomb counting)"}
      capacity: {unit: Ah, meaning: "charge when full (battery_capacity_wh over the curve's mean voltage); design_capacity the same"}
      percentage: {unit: "0..1", meaning: "state of charge"}
      power_supply_status: {meaning: "CHARGING, DISCHARGING, NOT_CHARGING or FULL"}
      power_supply_technology: {meaning: "LIPO (the curve is ArduPilot SITL's LiPo table)"}
      cell_voltage: {unit: V, meaning: "each series cell's voltage (the pack's over the cells)"}
  power_sun:
    name: power/sun
    type: geometry_msgs/msg/Vector3Stamped
    direction: publish
    frame: base_link
    rate: power_rate_hz
    qos: {reliability: reliable, depth: 10}
    fields:
      vector: {unit: "-", meaning: "unit vector toward the sun in base_link (FLU), from NREL's SPA at the vehicle's place and UTC time (start_time_utc + sim time); below the visible horizon too"}
  power_flow:
    name: power/flow
    type: std_msgs/msg/Float64MultiArray
    direction: publish
    rate: power_rate_hz
    qos: {reliability: reliable, depth: 10}
    fields:
      layout.dim: {meaning: "one dimension, its label the names of data's elements in order, comma-separated"}
      data: {unit: "W, W/m^2, deg, s", meaning: "solar_w (out of the tracker), hotel_w, thrusters_w, battery_w (> 0 charging), curtailed_w, unserved_w, available_w (what the thrusters may draw), thrust_scale (0..1), thrust_cap_n (the largest thrust all four may make at once within available_w: the allocator's cap), sun_elevation_deg, direct_w_m2, utc_s (Unix time)"}
  sensor_status:
    name: sensors/status
    type: diagnostic_msgs/msg/DiagnosticStatus
    direction: publish
    rate: 1 Hz
    qos: {reliability: reliable, depth: 10}
    fields:
      values: {meaning: "this vehicle's sensors: the 'aerostat_sim/sensors' status of /diagnostics (faults injected, GNSS satellites and DOPs), on the vehicle's own topic, which the bridge reads (docs/security.md)"}
  diagnostics:
    name: /diagnostics
    type: diagnostic_msgs/msg/DiagnosticArray
    direction: publish
    rate: 1.0
    qos: {reliability: reliable, depth: 10}
    max_bytes: 1048576    # what a reader takes: 2.5 kB a vehicle (measured), so 160 kB for the 64 a sim takes
    fields:
      status: {meaning: "per vehicle 'aerostat_sim': physics_rate_hz, step_overruns, command_stale, tension_margin_n, fault; 'aerostat_sim/sensors'; 'aerostat_sim/power': state of charge, the power flows, the thrust limit and the energy counters"}
  tf:
    name: /tf
    type: tf2_msgs/msg/TFMessage
    direction: publish
    frame: odom
    rate: publish_rate_hz
    qos: {reliability: reliable, depth: 100}
    fields:
      transforms: {unit: "m, quaternion", meaning: "per vehicle, stamped as its odometry: odom -> base_link (the odometry's pose) and base_link -> nacelle (the nacelle's offset, axes as base_link); frames with the frame prefix, so a fleet shares one tree"}
  tf_static:
    name: /tf_static
    type: tf2_msgs/msg/TFMessage
    direction: publish
    frame: base_link
    rate: once (latched)
    qos: {reliability: reliable, depth: 1, durability: transient_local}
    fields:
      transforms: {unit: "m, quaternion", meaning: "base_link -> thruster_1..4, each at its mount on the hull's equator (axes as base_link; the tilt is the thrusters/state joint), and base_link -> imu_link, gnss_link, baro_link, mag_link at the sensors' mounts (the *_position_m parameters)"}
  clock:
    name: /clock
    type: rosgraph_msgs/msg/Clock
    direction: publish
    when: publish_clock
    rate: clock_rate_hz
    qos: {reliability: reliable, depth: 1000}   # the step-service lock-step sends one per physics step, in bursts
    fields:
      clock: {unit: s, meaning: simulation time}

services:
  reset:
    name: sim/reset
    type: std_srvs/srv/Trigger
    meaning: back to the initial state; clears a model fault
  pause:
    name: sim/pause
    type: std_srvs/srv/SetBool
    meaning: "true pauses time, false resumes; the answer says the sim time (\"paused at t = 12.340000 s\")"
  arm:
    name: sim/arm
    type: std_srvs/srv/SetBool
    meaning: "true arms; disarmed means zero thrust"
  trigger_gust:
    name: wind/trigger_gust
    type: std_srvs/srv/Trigger
    meaning: "a 1 - cosine gust (wind_gust_amplitude_mps, wind_gust_length_m, from wind_gust_from_deg) starting now, at the wind field's reference speed"
  step:
    name: sim/step
    type: std_srvs/srv/Trigger
    meaning: in lock-step mode, advances lockstep_steps physics steps and publishes
  # ROS 2's standard simulator interface (simulation_interfaces, Jazzy 1.5.1): docs/simulation_interfaces.md
  get_simulator_features:
    name: get_simulator_features
    type: simulation_interfaces/srv/GetSimulatorFeatures
    meaning: "what of the standard this sim supports, and the spawn formats it takes"
  get_simulation_state:
    name: get_simulation_state
    type: simulation_interfaces/srv/GetSimulationState
    meaning: "PLAYING (time runs), PAUSED (paused, or lockstep: time moves only when stepped) or STOPPED"
  set_simulation_state:
    name: set_simulation_state
    type: simulation_interfaces/srv/SetSimulationState
    meaning: "PLAYING runs (and ends lockstep), PAUSED holds time, STOPPED resets everything and holds, QUITTING shuts the sim down"
  step_simulation:
    name: step_simulation
    type: simulation_interfaces/srv/StepSimulation
    meaning: "while paused: that many physics steps, outputs at each publishing instant and at the end; INCORRECT_STATE while playing"
  reset_simulation:
    name: reset_simulation
    type: simulation_interfaces/srv/ResetSimulation
    meaning: "scope bits: TIME (clock to 0), STATE (every vehicle to its start), SPAWNED (the vehicles spawned at run time go); ALL or DEFAULT: all three"
  get_entities:
    name: get_entities
    type: simulation_interfaces/srv/GetEntities
    meaning: "the vehicles, filtered by a name regular expression, category, tags and an overlap with a box or sphere"
  get_entity_info:
    name: get_entity_info
    type: simulation_interfaces/srv/GetEntityInfo
    meaning: "a vehicle's category (ROBOT), description and tags"
  get_entity_bounds:
    name: get_entity_bounds
    type: simulation_interfaces/srv/GetEntityBounds
    meaning: "a vehicle's box in its base_link frame: the hull, down to the nacelle hanging at rest"
  get_entity_state:
    name: get_entity_state
    type: simulation_interfaces/srv/GetEntityState
    meaning: "a vehicle's true pose, twist and acceleration, observed in the world (ENU; header.frame_id world)"
  get_entities_states:
    name: get_entities_states
    type: simulation_interfaces/srv/GetEntitiesStates
    meaning: "the states of the vehicles that pass the filters"
  set_entity_state:
    name: set_entity_state
    type: simulation_interfaces/srv/SetEntityState
    meaning: "moves a vehicle to a pose and twist in the world at once (the sling keeps its swing; acceleration is ignored)"
  get_spawnables:
    name: get_spawnables
    type: simulation_interfaces/srv/GetSpawnables
    meaning: "what spawn_entity takes: preset://NAME for each preset, file://PATH for each model file of config/ and of the model_folders parameter's folders"
  spawn_entity:
    name: spawn_entity
    type: simulation_interfaces/srv/SpawnEntity
    meaning: "adds a vehicle to the running sim: a preset, a model file or a model as YAML text, a name, a pose; its topics, services, frames and hosted allocator appear"
  spawn_entities:
    name: spawn_entities
    type: simulation_interfaces/srv/SpawnEntities
    meaning: "several spawns in one call, each answered"
  delete_entity:
    name: delete_entity
    type: simulation_interfaces/srv/DeleteEntity
    meaning: "removes a vehicle and its topics, services and frames (not the last one)"
  get_named_poses:
    name: get_named_poses
    type: simulation_interfaces/srv/GetNamedPoses
    meaning: "home (the world's origin) and each vehicle's start, VEHICLE/start"
  get_named_pose_bounds:
    name: get_named_pose_bounds
    type: simulation_interfaces/srv/GetNamedPoseBounds
    meaning: "FEATURE_UNSUPPORTED: named poses have no bounds here"
  set_entity_info:
    name: set_entity_info
    type: simulation_interfaces/srv/SetEntityInfo
    meaning: "FEATURE_UNSUPPORTED: a vehicle's category and tags follow from its model"
  get_available_worlds:
    name: get_available_worlds
    type: simulation_interfaces/srv/GetAvailableWorlds
    meaning: "FEATURE_UNSUPPORTED: there are no worlds here (the atmosphere is the model's)"
  get_current_world:
    name: get_current_world
    type: simulation_interfaces/srv/GetCurrentWorld
    meaning: "FEATURE_UNSUPPORTED: there are no worlds here"
  load_world:
    name: load_world
    type: simulation_interfaces/srv/LoadWorld
    meaning: "FEATURE_UNSUPPORTED: there are no worlds here"
  unload_world:
    name: unload_world
    type: simulation_interfaces/srv/UnloadWorld
    meaning: "FEATURE_UNSUPPORTED: there are no worlds here"

actions:
  simulate_steps:
    name: simulate_steps
    type: simulation_interfaces/action/SimulateSteps
    meaning: "while paused: that many physics steps, with feedback each publishing period, and a cancel"
