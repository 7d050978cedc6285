"""The messages the vehicle sends, each a pure function of the telemetry (``Telemetry``), the navigator's state
and the vehicle's configuration (no ROS, no clock of its own).  Every number goes through ``int_field`` or
``float_field``, so a message always packs."""

from __future__ import annotations

import math

import numpy as np

from aerostat_ros import frames
from aerostat_ros.control.navigator import MissionState
from aerostat_ros.model.wind import meteorological_from_wind_ned

from . import mavlink2 as mav
from .telemetry import Telemetry, float_field, int_field

# SYS_STATUS bits of the simulation itself, always present (the sensors' come from mavlink/sensors.py)
SENSORS = mav.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS | mav.MAV_SYS_STATUS_AHRS
PREARM = mav.MAV_SYS_STATUS_PREARM_CHECK
GEOFENCE = mav.MAV_SYS_STATUS_GEOFENCE    # present; enabled with FENCE_ENABLE; unhealthy while breached (MAVProxy
                                          # reads the health bit)
SIMULATION_BITS = mav.MAV_SYS_STATUS_AHRS | mav.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS    # unhealthy on a model fault

# honest capabilities: MAVLink 2, COMMAND_INT, the mission protocol with MISSION_ITEM_INT for missions, fences and
# rally points, position targets; every parameter is REAL32, so neither integer encoding bit applies
CAPABILITIES = (mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2 | mav.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | mav.MAV_PROTOCOL_CAPABILITY_MISSION_INT | mav.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
                | mav.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
                | mav.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                | mav.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT)
VERSION = (0, 1, 0)
STATUSTEXT_CHUNK = 50
ACTUATOR_SLOTS = 32              # ACTUATOR_OUTPUT_STATUS.actuator has 32 floats
MISSION_STATES = {MissionState.NO_MISSION: mav.MISSION_STATE_NO_MISSION,
                  MissionState.NOT_STARTED: mav.MISSION_STATE_NOT_STARTED,
                  MissionState.ACTIVE: mav.MISSION_STATE_ACTIVE, MissionState.PAUSED: mav.MISSION_STATE_PAUSED,
                  MissionState.COMPLETE: mav.MISSION_STATE_COMPLETE}
# SET_POSITION_TARGET_* type_mask bits
IGNORE_POSITION, IGNORE_VELOCITY, IGNORE_ACCEL = 0x7, 0x38, 0x1C0
IGNORE_YAW, IGNORE_YAW_RATE = 0x400, 0x800
POSITION_TARGET_MASK = IGNORE_VELOCITY | IGNORE_ACCEL | IGNORE_YAW_RATE    # what POSITION_TARGET_GLOBAL_INT holds


def geodetic(ned_m, config):
    """(lat, lon, alt AMSL) of a local NED point, about the configured home."""
    return frames.ned_to_geodetic(ned_m, config.home_lat_deg, config.home_lon_deg, config.home_alt_m)


def boot_ms(t: Telemetry) -> int:
    return int_field(t.sim_time_s * 1000, "uint32")


def usec(t: Telemetry) -> int:
    return int_field(t.sim_time_s * 1e6, "uint64")


def heading_cdeg(t: Telemetry) -> int:
    _, _, yaw = t.euler()
    return int_field(math.degrees(yaw) % 360 * 100, "uint16") % 36000


def heartbeat(base_mode: int, custom_mode: int, system_status: int):
    return mav.MAVLink_heartbeat_message(mav.MAV_TYPE_AIRSHIP, mav.MAV_AUTOPILOT_GENERIC, base_mode, custom_mode,
                                         system_status, 3)


def sys_status(fence_enabled: bool, prearm_ok: bool, fence_breached: bool, simulation_healthy: bool,
               sensor_bits=(0, 0, 0), ahrs_healthy: bool = True, battery=(0xFFFF, -1, -1)):
    """Every health bit has its present bit; sensor_bits: the sensors' (present, enabled, healthy); the AHRS is
    healthy while the estimator's attitude is good; battery: (voltage mV, current cA, remaining %), "unknown" as the
    message defines it (UINT16_MAX, -1, -1) until the sim's battery is heard (mavlink/battery.py)."""
    present = SENSORS | PREARM | GEOFENCE | sensor_bits[0]
    enabled = SENSORS | PREARM | (GEOFENCE if fence_enabled else 0) | sensor_bits[1]
    health = SENSORS | (PREARM if prearm_ok else 0) | (0 if fence_breached else GEOFENCE) | sensor_bits[2]
    if not ahrs_healthy:
        health &= ~mav.MAV_SYS_STATUS_AHRS
    if not simulation_healthy:
        health &= ~SIMULATION_BITS
    return mav.MAVLink_sys_status_message(present, enabled, health, 0, *battery, 0, 0, 0, 0, 0, 0)


def sim_state(truth: Telemetry, config):
    """SIM_STATE: the simulator's truth (the other messages carry the estimate when the vehicle flies on one);
    the specific force is not reported (zero), the truth has no uncertainty."""
    roll, pitch, yaw = truth.euler()
    w, x, y, z = truth.q_ned_frd
    p, q, r = truth.rates_frd_radps
    lat, lon, alt = geodetic(truth.position_ned_m, config)
    vn, ve, vd = truth.velocity_ned_mps
    return mav.MAVLink_sim_state_message(*(float_field(v) for v in (w, x, y, z, roll, pitch, yaw, 0.0, 0.0, 0.0,
                                                                    p, q, r, lat, lon, alt, 0.0, 0.0, vn, ve, vd)),
                                         int_field(lat * 1e7, "int32"), int_field(lon * 1e7, "int32"))


def attitude(t: Telemetry):
    roll, pitch, yaw = t.euler()
    p, q, r = t.rates_frd_radps
    return mav.MAVLink_attitude_message(boot_ms(t), roll, pitch, yaw, p, q, r)


def attitude_quaternion(t: Telemetry):
    w, x, y, z = t.q_ned_frd
    p, q, r = t.rates_frd_radps
    return mav.MAVLink_attitude_quaternion_message(boot_ms(t), w, x, y, z, p, q, r)


def global_position_int(t: Telemetry, config):
    lat, lon, alt = geodetic(t.position_ned_m, config)
    vx, vy, vz = (int_field(v * 100, "int16") for v in t.velocity_ned_mps)
    return mav.MAVLink_global_position_int_message(boot_ms(t), int_field(lat * 1e7, "int32"),
                                                   int_field(lon * 1e7, "int32"), int_field(alt * 1000, "int32"),
                                                   int_field((alt - config.home_alt_m) * 1000, "int32"), vx, vy, vz,
                                                   heading_cdeg(t))


def local_position_ned(t: Telemetry):
    (x, y, z), (vx, vy, vz) = t.position_ned_m, t.velocity_ned_mps
    return mav.MAVLink_local_position_ned_message(boot_ms(t), *(float_field(v) for v in (x, y, z, vx, vy, vz)))


def vfr_hud(t: Telemetry, config):
    _, _, alt = geodetic(t.position_ned_m, config)
    throttle = int_field(100 * float(np.sum(t.thrust_n)) / (len(t.thrust_n) * config.thrust_max_n), "uint16")
    return mav.MAVLink_vfr_hud_message(float_field(np.linalg.norm(t.velocity_frd_mps)),
                                       float_field(math.hypot(t.velocity_ned_mps[0], t.velocity_ned_mps[1])),
                                       heading_cdeg(t) // 100, min(100, throttle), float_field(alt),
                                       float_field(-t.velocity_ned_mps[2]))


def home_position(t: Telemetry, home_ned_m, config):
    lat, lon, alt = geodetic(home_ned_m, config)
    return mav.MAVLink_home_position_message(int_field(lat * 1e7, "int32"), int_field(lon * 1e7, "int32"),
                                             int_field(alt * 1000, "int32"), *(float_field(v) for v in home_ned_m),
                                             [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, usec(t))


def mission_current(nav, in_auto: bool):
    p = nav.progress
    return mav.MAVLink_mission_current_message(p.current, len(nav.mission), MISSION_STATES[p.state],
                                               1 if in_auto else 0)


def mission_item_reached(seq: int):
    return mav.MAVLink_mission_item_reached_message(seq)


def position_target(t: Telemetry, target_ned_m, heading_rad, config):
    """The active target (loiter point, waypoint, home) and its heading (None: free) as
    POSITION_TARGET_GLOBAL_INT; None without one."""
    if target_ned_m is None:
        return None
    lat, lon, alt = geodetic(target_ned_m, config)
    heading = heading_rad
    mask = POSITION_TARGET_MASK | (IGNORE_YAW if heading is None else 0)
    return mav.MAVLink_position_target_global_int_message(
        boot_ms(t), mav.MAV_FRAME_GLOBAL_INT, mask, int_field(lat * 1e7, "int32"),
        int_field(lon * 1e7, "int32"), float_field(alt), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        float_field(heading or 0.0), 0.0)


def fence_status(nav):
    """FENCE_STATUS while the fence is enabled (None otherwise)."""
    if not nav.config.fence_enable:
        return None
    return mav.MAVLink_fence_status_message(1 if nav.fence_breached else 0, min(nav.fence_breaches, 65535),
                                            mav.FENCE_BREACH_BOUNDARY if nav.fence_breached
                                            else mav.FENCE_BREACH_NONE,
                                            int_field(nav.fence_breach_time_s * 1000, "uint32"),
                                            mav.FENCE_MITIGATE_UNKNOWN)


def extended_sys_state():
    return mav.MAVLink_extended_sys_state_message(mav.MAV_VTOL_STATE_UNDEFINED, mav.MAV_LANDED_STATE_IN_AIR)


def system_time(t: Telemetry, unix_time_s: float):
    return mav.MAVLink_system_time_message(int_field(unix_time_s * 1e6, "uint64"), boot_ms(t))


def nacelle(t: Telemetry):
    g1, g2 = t.swing_rad
    return mav.MAVLink_debug_vect_message(b"NACELLE", usec(t), float_field(g1), float_field(g2),
                                          float_field(t.tension_n))


def actuator_output_status(t: Telemetry):
    values = [float_field(v) for v in t.thrust_n] + [float_field(v) for v in t.tilt_rad]
    return mav.MAVLink_actuator_output_status_message(usec(t), len(values),
                                                      values + [0.0] * (ACTUATOR_SLOTS - len(values)))


def wind_cov(t: Telemetry, config):
    """The wind acting on the vehicle (the air's velocity, NED) with its variability about a running mean;
    exact (ground truth), so the accuracies are 0."""
    _, _, alt = geodetic(t.position_ned_m, config)
    n, e, d = (float_field(v) for v in t.wind_ned_mps)
    return mav.MAVLink_wind_cov_message(usec(t), n, e, d, float_field(math.sqrt(t.wind_var_horiz_m2ps2)),
                                        float_field(math.sqrt(t.wind_var_vert_m2ps2)), float_field(alt), 0.0, 0.0)


def wind(t: Telemetry):
    """ArduPilot's WIND: the direction the wind blows from (deg), its horizontal speed, and its down component,
    as ArduPilot fills it."""
    speed, from_deg, up = meteorological_from_wind_ned(t.wind_ned_mps)
    return mav.MAVLink_wind_message(float_field(from_deg), float_field(speed), float_field(-up))


def autopilot_version(uid: int):
    major, minor, patch = VERSION
    return mav.MAVLink_autopilot_version_message(
        CAPABILITIES, (major << 24) | (minor << 16) | (patch << 8) | mav.FIRMWARE_VERSION_TYPE_DEV, 0, 0, 0,
        [0] * 8, [0] * 8, [0] * 8, 0, 0, uid)


def status_texts(text: str, severity: int, text_id: int) -> list:
    """A STATUSTEXT, or for a text over 50 bytes MAVLink 2 chunks with one id (``text_id``) and chunk_seq 0, 1,
    ... (the last one shorter than 50, or an empty one after a full chunk)."""
    data = text.encode("utf-8", "replace")
    if len(data) <= STATUSTEXT_CHUNK:
        return [mav.MAVLink_statustext_message(severity, data, 0, 0)]
    chunks = [data[i:i + STATUSTEXT_CHUNK] for i in range(0, len(data), STATUSTEXT_CHUNK)]
    if len(chunks[-1]) == STATUSTEXT_CHUNK:
        chunks.append(b"")                # tells the receiver the text ended
    return [mav.MAVLink_statustext_message(severity, chunk, text_id, seq) for seq, chunk in enumerate(chunks[:256])]
