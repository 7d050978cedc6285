"""The streamed messages and their schedule (no ROS): which message each stream sends at what default rate, and a
scheduler that says which streams are due at a time of the vehicle's clock.  It schedules, and nothing else."""

from __future__ import annotations

import math

from . import mavlink2 as mav

# streams: name -> (message id, default rate Hz); the rates are bridge parameters (parameters/bridge.py)
STREAMS = {
    "heartbeat": (mav.MAVLINK_MSG_ID_HEARTBEAT, 1.0),
    "sys_status": (mav.MAVLINK_MSG_ID_SYS_STATUS, 1.0),
    "attitude": (mav.MAVLINK_MSG_ID_ATTITUDE, 10.0),
    "attitude_quaternion": (mav.MAVLINK_MSG_ID_ATTITUDE_QUATERNION, 10.0),
    "global_position_int": (mav.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 5.0),
    "local_position_ned": (mav.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 5.0),
    "gps_raw_int": (mav.MAVLINK_MSG_ID_GPS_RAW_INT, 2.0),
    "highres_imu": (mav.MAVLINK_MSG_ID_HIGHRES_IMU, 10.0),
    "scaled_pressure": (mav.MAVLINK_MSG_ID_SCALED_PRESSURE, 2.0),
    "vfr_hud": (mav.MAVLINK_MSG_ID_VFR_HUD, 4.0),
    "home_position": (mav.MAVLINK_MSG_ID_HOME_POSITION, 0.5),
    "extended_sys_state": (mav.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, 1.0),
    "system_time": (mav.MAVLINK_MSG_ID_SYSTEM_TIME, 1.0),
    "nacelle": (mav.MAVLINK_MSG_ID_DEBUG_VECT, 5.0),
    "actuators": (mav.MAVLINK_MSG_ID_ACTUATOR_OUTPUT_STATUS, 5.0),
    "current_mode": (mav.MAVLINK_MSG_ID_CURRENT_MODE, 0.5),
    "wind_cov": (mav.MAVLINK_MSG_ID_WIND_COV, 1.0),
    "wind": (mav.MAVLINK_MSG_ID_WIND, 1.0),                 # ArduPilot's WIND (MAVProxy's console reads it)
    "mission_current": (mav.MAVLINK_MSG_ID_MISSION_CURRENT, 1.0),
    "position_target": (mav.MAVLINK_MSG_ID_POSITION_TARGET_GLOBAL_INT, 2.0),   # while there is a target
    "fence_status": (mav.MAVLINK_MSG_ID_FENCE_STATUS, 1.0),                    # while the fence is enabled
    "ekf_status_report": (mav.MAVLINK_MSG_ID_EKF_STATUS_REPORT, 2.0),          # ArduPilot's (MAVProxy, QGC)
    "estimator_status": (mav.MAVLINK_MSG_ID_ESTIMATOR_STATUS, 1.0),            # common's (PX4's)
    "sim_state": (mav.MAVLINK_MSG_ID_SIM_STATE, 2.0),                          # the truth
    "battery_status": (mav.MAVLINK_MSG_ID_BATTERY_STATUS, 1.0),                # once the sim's battery is heard
}
STREAM_OF_ID = {mid: name for name, (mid, _) in STREAMS.items()}
MAX_STREAM_RATE_HZ = 100.0       # no stream faster: its SR_* parameter's range, and a message interval's limit


class StreamSchedule:
    """When each stream is next due, on the clock it is given: a stream keeps its phase (no drift) but does not
    burst to catch up after a stall; a rate of 0 (or less) stops it."""

    def __init__(self, clock, rates_hz: dict):
        self.clock = clock
        self.intervals_s = {}
        self.next_due = {}
        for name in STREAMS:
            self.set_rate(name, rates_hz.get(name, STREAMS[name][1]))

    def set_rate(self, name: str, rate_hz: float):
        self.intervals_s[name] = 1.0 / rate_hz if rate_hz > 0 else math.inf
        self.next_due[name] = self.clock()

    def due(self, now: float) -> list:
        """The names of the streams due at ``now``, each moved on to its next time."""
        out = []
        for name, interval in self.intervals_s.items():
            if interval == math.inf or now < self.next_due[name]:
                continue
            self.next_due[name] = max(self.next_due[name] + interval, now - interval)
            out.append(name)
        return out
