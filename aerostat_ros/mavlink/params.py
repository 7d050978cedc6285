"""The MAVLink vehicle's parameters in one table (``aerostat_ros.param.Param``), as control/params.py holds the
controller's: its system id, links, home, manual control, missions, the navigator's NAV_*, FENCE_* and FS_*
(control/params.py ``NAV_PARAMS``) and each stream's rate.  ``VehicleConfig`` (mavlink/vehicle.py) takes its
defaults from here; the bridge node declares this table (parameters/bridge.py) and shows those with a MAVLink id,
and the sim's, to ground stations."""

from aerostat_ros.control.params import NAV_PARAMS
from aerostat_ros.param import Param
from aerostat_ros.parameters.common import HOME_ALT, HOME_LAT, HOME_LON, STATE_SOURCES, shown_as

from .links import MAX_PEERS
from .streams import MAX_STREAM_RATE_HZ, STREAMS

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
    "battery_status": "SR_BATTERY",
}

# the battery monitor's (mavlink/battery.py BatteryConfig), ArduPilot's AP_BattMonitor names, units and meanings;
# the voltages fit the sim's default pack (14 LiPo cells in series: 3.5 V and 3.3 V a cell, about 27 % and 15 %)
BATTERY_PARAMS = (
    Param("batt_capacity_mah", 0, "full-pack capacity the remaining percentage is of; 0: the simulated battery's own",
          unit="mAh", low=0, high=2_000_000_000, mavlink_id="BATT_CAPACITY"),
    Param("batt_low_volt", 49.0, "low failsafe once the voltage is below this for BATT_LOW_TIMER; 0: off",
          unit="V", low=0.0, high=1000.0, mavlink_id="BATT_LOW_VOLT"),
    Param("batt_low_mah", 0, "low failsafe once the remaining capacity is below this; 0: off",
          unit="mAh", low=0, high=2_000_000_000, mavlink_id="BATT_LOW_MAH"),
    Param("batt_crt_volt", 46.2, "critical failsafe once the voltage is below this for BATT_LOW_TIMER; 0: off",
          unit="V", low=0.0, high=1000.0, mavlink_id="BATT_CRT_VOLT"),
    Param("batt_crt_mah", 0, "critical failsafe once the remaining capacity is below this; 0: off",
          unit="mAh", low=0, high=2_000_000_000, mavlink_id="BATT_CRT_MAH"),
    Param("batt_fs_low_act", 0, "the low failsafe's action: 0 none (warn), 1 LAND (thrust off, disarmed: the "
          "aerostat floats)", choices=(0, 1), mavlink_id="BATT_FS_LOW_ACT"),
    Param("batt_fs_crt_act", 1, "the critical failsafe's action: 0 none (warn), 1 LAND", choices=(0, 1),
          mavlink_id="BATT_FS_CRT_ACT"),
    Param("batt_low_timer_s", 10, "how long a voltage must stay below its threshold; 0: the voltage failsafes off",
          unit="s", low=0, high=120, mavlink_id="BATT_LOW_TIMER"),
)

VEHICLE_PARAMS = (
    Param("system_id", 1, "MAVLink system id of the vehicle (component 1)",
          low=1, high=255, read_only=True, mavlink_id="MAV_SYSID"),
    Param("sim_node", "aerostat_sim", "the sim node whose parameters the SIM_* ids show: relative (beside the "
          "bridge) or absolute (/aerostat_sim, a fleet's one sim)", read_only=True),
    Param("endpoints", ["udpout:127.0.0.1:14550", "udpout:127.0.0.1:14540"], "MAVLink links: udpout:HOST:PORT "
          "(send to a ground station there) or udpin:HOST:PORT (listen)", read_only=True),
    Param("bind_address", "127.0.0.1", "local address the udpout sockets bind", read_only=True),
    Param("signing_key_file", "", "MAVLink 2 signing key file (64 hex digits or a passphrase); empty = off",
          read_only=True),
    shown_as(HOME_LAT, "HOME_LAT"), shown_as(HOME_LON, "HOME_LON"), shown_as(HOME_ALT, "HOME_ALT"),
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
    *NAV_PARAMS,
    Param("mission_item0_home", False, "item 0 of a mission is the home position, not flown, as ArduPilot vehicles "
          "take it (MAVProxy's wp load and wp save, QGroundControl with an ArduPilot vehicle); false: every item is "
          "flown, as PX4's and MAVSDK's missions are", mavlink_id="MIS_ITEM0_HOME"),
    Param("state_source", "estimate", "what the telemetry and the flight modes fly on: estimate (the estimator's "
          "odom/estimate, as a real vehicle) or truth (the sim's odom); SIM_STATE always carries the truth",
          read_only=True, choices=STATE_SOURCES),
    *BATTERY_PARAMS,
) + tuple(Param(f"rate_{name}_hz", rate, f"{name} stream rate (0 = off)", unit="Hz", low=0.0,
                high=MAX_STREAM_RATE_HZ, mavlink_id=STREAM_RATE_IDS[name])
          for name, (_, rate) in STREAMS.items())
