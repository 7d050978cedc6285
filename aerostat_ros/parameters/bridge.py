"""The aerostat_mavlink_bridge node's parameters.  Those with a MAVLink id, and the sim's (parameters/sim.py),
are the vehicle's MAVLink parameter table: every ground station sees them by that id."""

from aerostat_ros.mavlink.links import MAX_PEERS
from aerostat_ros.mavlink.streams import MAX_STREAM_RATE_HZ, STREAMS
from aerostat_ros.param import Param

from .common import FRAME, MODEL

MAX_PEERS_LIMIT = 64

# the MAVLink id of each stream's rate (ArduPilot's SR_ parameters, one per message here)
STREAM_RATE_IDS = {
    "heartbeat": "SR_HEARTBEAT",
    "sys_status": "SR_SYS_STATUS",
    "attitude": "SR_ATTITUDE",
    "attitude_quaternion": "SR_ATT_QUAT",
    "global_position_int": "SR_GLOBAL_POS",
    "local_position_ned": "SR_LOCAL_POS",
    "gps_raw_int": "SR_GPS_RAW",
    "highres_imu": "SR_HIGHRES_IMU",
    "scaled_pressure": "SR_SCALED_PRESS",
    "vfr_hud": "SR_VFR_HUD",
    "home_position": "SR_HOME",
    "extended_sys_state": "SR_EXT_STATE",
    "system_time": "SR_SYS_TIME",
    "nacelle": "SR_NACELLE",
    "actuators": "SR_ACTUATORS",
    "current_mode": "SR_CUR_MODE",
    "wind_cov": "SR_WIND_COV",
    "wind": "SR_WIND",
    "mission_current": "SR_MIS_CUR",
    "position_target": "SR_POS_TARGET",
    "fence_status": "SR_FENCE",
    "ekf_status_report": "SR_EKF_STATUS",
    "estimator_status": "SR_EST_STATUS",
    "sim_state": "SR_SIM_STATE",
}

PARAMS = (
    Param("system_id", 1, "MAVLink system id of the vehicle (component 1)",
          low=1, high=255, read_only=True, mavlink_id="MAV_SYSID"),
    Param("sim_node", "aerostat_sim", "the sim node whose parameters the SIM_* ids show: relative (beside the "
          "bridge) or absolute (/aerostat_sim, a fleet's one sim)", read_only=True),
    Param("endpoints", ["udpout:127.0.0.1:14550", "udpout:127.0.0.1:14540"], "MAVLink links: udpout:HOST:PORT "
          "(send to a ground station there) or udpin:HOST:PORT (listen)", read_only=True),
    Param("bind_address", "127.0.0.1", "local address the udpout sockets bind", read_only=True),
    Param("signing_key_file", "", "MAVLink 2 signing key file (64 hex digits or a passphrase); empty = off",
          read_only=True),
    Param("home_lat_deg", 31.025, "home latitude (WGS-84); the NED origin",
          unit="deg", low=-90.0, high=90.0, read_only=True, mavlink_id="HOME_LAT"),
    Param("home_lon_deg", 121.433, "home longitude",
          unit="deg", low=-180.0, high=180.0, read_only=True, mavlink_id="HOME_LON"),
    Param("home_alt_m", 0.0, "home altitude above mean sea level (default: the model's altitude_m, the atmosphere "
          "it flies in: 0 for demo_15m, 20000 for stratospheric)",
          unit="m", low=-500.0, high=60000.0, read_only=True, mavlink_id="HOME_ALT"),
    Param("manual_max_force_n", 50.0, "force of a full manual-control stick",
          unit="N", low=0.0, high=10000.0, mavlink_id="MAN_MAX_FORCE"),
    Param("manual_max_moment_nm", 300.0, "yaw moment of a full manual-control stick",
          unit="N m", low=0.0, high=100000.0, mavlink_id="MAN_MAX_MOMENT"),
    Param("manual_timeout_s", 0.5, "manual control older than this becomes a zero wrench",
          unit="s", low=0.05, high=10.0, mavlink_id="MAN_TIMEOUT"),
    Param("manual_z_center", 500, "MANUAL_CONTROL z that means no heave (500: 0..1000 throttle; 0: -1000..1000)",
          low=0, high=500, mavlink_id="MAN_Z_CENTER"),
    Param("max_peers", MAX_PEERS, "ground stations a udpin link streams to at once (valid senders only)",
          low=1, high=MAX_PEERS_LIMIT, read_only=True),
    Param("poll_rate_hz", 200.0, "socket polling and stream scheduling rate",
          unit="Hz", low=10.0, high=2000.0, read_only=True),
    Param("nav_cruise_speed_mps", 1.5, "speed of RTL, go-to and missions unless they say otherwise",
          unit="m/s", low=0.05, high=20.0, mavlink_id="NAV_CRUISE_SPD"),
    Param("nav_wp_radius_m", 5.0, "a mission waypoint is reached within this horizontal distance unless it says "
          "otherwise", unit="m", low=0.1, high=1000.0, mavlink_id="NAV_WP_RADIUS"),
    Param("nav_velocity_max_mps", 1.0, "VELOCITY: the speed of a full stick forward or sideways",
          unit="m/s", low=0.01, high=20.0, mavlink_id="NAV_VEL_MAX"),
    Param("nav_climb_max_mps", 0.3, "VELOCITY: the climb rate of a full throttle stick",
          unit="m/s", low=0.0, high=10.0, mavlink_id="NAV_CLIMB_MAX"),
    Param("nav_yaw_rate_max_radps", 0.1, "VELOCITY: the yaw rate of a full yaw stick",
          unit="rad/s", low=0.0, high=2.0, mavlink_id="NAV_YAWRATE_MAX"),
    Param("nav_loiter_speed_mps", 0.5, "LOITER: a full stick moves the target this fast",
          unit="m/s", low=0.0, high=20.0, mavlink_id="NAV_LOIT_SPD"),
    Param("mission_item0_home", False, "item 0 of a mission is the home position, not flown, as ArduPilot vehicles "
          "take it (MAVProxy's wp load and wp save, QGroundControl with an ArduPilot vehicle); false: every item is "
          "flown, as PX4's and MAVSDK's missions are", mavlink_id="MIS_ITEM0_HOME"),
    Param("fence_enable", False, "check the fence (uploaded polygons and circles, fence_radius_m)",
          mavlink_id="FENCE_ENABLE"),
    Param("fence_action", 1, "on a fence breach: 0 report only, 1 RTL, 2 LAND",
          low=0, high=2, mavlink_id="FENCE_ACTION"),
    Param("fence_radius_m", 0.0, "largest distance from home (0 = none)",
          unit="m", low=0.0, high=1000000.0, mavlink_id="FENCE_RADIUS"),
    Param("fs_gcs_enable", 0, "ground station lost in VELOCITY, LOITER, AUTO or HOLD while armed: 0 nothing, 1 "
          "RTL, 2 LOITER", low=0, high=2, mavlink_id="FS_GCS_ENABLE"),
    Param("fs_gcs_timeout_s", 5.0, "ground-station heartbeat silence that triggers the GCS failsafe",
          unit="s", low=0.5, high=120.0, mavlink_id="FS_GCS_TIMEOUT"),
    Param("fs_ekf_action", 1, "the position estimate no longer good enough in VELOCITY, LOITER, RTL, AUTO or HOLD "
          "while armed (the EKF failsafe): 0 report only, 1 LAND, 2 MANUAL", low=0, high=2,
          mavlink_id="FS_EKF_ACTION"),
    Param("state_source", "estimate", "what the telemetry and the flight modes fly on: estimate (the estimator's "
          "odom/estimate, as a real vehicle) or truth (the sim's odom); SIM_STATE always carries the truth",
          read_only=True),
) + tuple(Param(f"rate_{name}_hz", rate, f"{name} stream rate (0 = off)", unit="Hz", low=0.0,
                high=MAX_STREAM_RATE_HZ, mavlink_id=STREAM_RATE_IDS[name])
          for name, (_, rate) in STREAMS.items()) + FRAME + MODEL

# ROS parameter -> NavConfig field (aerostat_ros.control.navigator)
NAV_FIELDS = {"nav_cruise_speed_mps": "cruise_speed_mps", "nav_wp_radius_m": "wp_radius_m",
              "nav_velocity_max_mps": "velocity_max_mps", "nav_climb_max_mps": "climb_max_mps",
              "nav_yaw_rate_max_radps": "yaw_rate_max_radps", "nav_loiter_speed_mps": "loiter_speed_mps",
              "fence_enable": "fence_enable", "fence_action": "fence_action", "fence_radius_m": "fence_radius_m",
              "fs_gcs_enable": "fs_gcs_enable", "fs_gcs_timeout_s": "fs_gcs_timeout_s",
              "fs_ekf_action": "fs_ekf_action"}


def mavlink_table() -> dict:
    """The vehicle's MAVLink parameters: {id: (owner, Param)}, owner "sim" (the sim node's, parameters/sim.py) or
    "bridge", the sim's first, each in its table's order; ValueError on an id given twice."""
    from . import sim

    out = {}
    for owner, table in (("sim", sim.PARAMS), ("bridge", PARAMS)):
        for p in table:
            if p.mavlink_id is None:
                continue
            if p.mavlink_id in out:
                raise ValueError(f"MAVLink parameter id {p.mavlink_id} given twice")
            out[p.mavlink_id] = (owner, p)
    return out
