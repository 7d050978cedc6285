"""The flight modes as MAVLink says them (no ROS): ArduPilot Blimp's custom_mode numbers, which pymavlink and
MAVProxy name for an airship; the standard mode of each (the standard modes protocol: CURRENT_MODE,
AVAILABLE_MODES); PX4's (main, sub) encoding as MAVSDK sends it for a generic autopilot; and the HEARTBEAT's
base_mode flags of each.  What each mode does is the navigator's (aerostat_ros.control.navigator)."""

from __future__ import annotations

from dataclasses import dataclass

from aerostat_ros.control.navigator import NavMode

from . import mavlink2 as mav


@dataclass(frozen=True)
class FlightMode:
    """One flight mode: its custom_mode number (ArduPilot Blimp's), name, MAV_STANDARD_MODE and navigator mode."""
    number: int
    name: str
    standard: int
    nav: NavMode


# the flight modes in Blimp's numbering, as MAVProxy and pymavlink name them, with the standard mode that fits
# (this dialect has no RETURN_HOME: SAFE_RECOVERY is "return home or to a rally point")
FLIGHT_MODES = (
    FlightMode(0, "LAND", mav.MAV_STANDARD_MODE_LAND, NavMode.LAND),
    FlightMode(1, "MANUAL", mav.MAV_STANDARD_MODE_NON_STANDARD, NavMode.MANUAL),
    FlightMode(2, "VELOCITY", mav.MAV_STANDARD_MODE_NON_STANDARD, NavMode.VELOCITY),
    FlightMode(3, "LOITER", mav.MAV_STANDARD_MODE_POSITION_HOLD, NavMode.LOITER),
    FlightMode(4, "RTL", mav.MAV_STANDARD_MODE_SAFE_RECOVERY, NavMode.RTL),
    FlightMode(5, "AUTO", mav.MAV_STANDARD_MODE_MISSION, NavMode.AUTO),
    FlightMode(6, "HOLD", mav.MAV_STANDARD_MODE_NON_STANDARD, NavMode.HOLD),
)
BLIMP_MODES = {m.number: m.name for m in FLIGHT_MODES}
MODE_OF_NUMBER = {m.number: m for m in FLIGHT_MODES}
NUMBER_OF_NAV = {m.nav: m.number for m in FLIGHT_MODES}
STANDARD_MODES = {m.standard: m.number for m in FLIGHT_MODES if m.standard != mav.MAV_STANDARD_MODE_NON_STANDARD}
MODE_MANUAL = 1
AVAILABLE_MODES = tuple(m.number for m in FLIGHT_MODES)   # all user selectable; entry rules say when (DENIED)
AVAILABLE_MODES_SEQ = 0                   # the set never changes while the vehicle runs
PX4_MAIN_MODES = {1: "MANUAL", 2: "ALTCTL", 3: "POSCTL", 4: "AUTO", 5: "ACRO", 6: "OFFBOARD", 7: "STABILIZED"}
# PX4's (main, sub) modes as MAVSDK sends them for a non-ArduPilot autopilot -> the Blimp mode that does that
PX4_TO_BLIMP = {(1, 0): 1, (2, 0): 2, (3, 0): 3, (4, 3): 6, (4, 4): 5, (4, 5): 4, (4, 6): 0}


class ModeDenied(ValueError):
    """A mode request that names no mode of this vehicle: ``name`` as the request said it, ``why``."""

    def __init__(self, name: str, why: str):
        super().__init__(f"Mode {name}: {why}" if name else f"Mode: {why}")
        self.name, self.why = name, why


def mode_of_set_mode(base_mode: int, custom: int, sub: int) -> int:
    """The Blimp mode number a DO_SET_MODE asks for: Blimp's own numbering (custom mode in param2), or PX4's
    (main mode in param2, sub mode in param3, as MAVSDK sends it); ModeDenied naming what is wrong."""
    if not base_mode & mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
        raise ModeDenied("", "only custom modes (Blimp numbering)")
    if sub == 0 and custom in BLIMP_MODES:
        return custom
    blimp = PX4_TO_BLIMP.get((custom, sub))
    if blimp is not None:
        return blimp
    if custom not in PX4_MAIN_MODES:
        raise ModeDenied(str(custom), "unknown")
    raise ModeDenied(PX4_MAIN_MODES[custom] + (f"/{sub}" if sub else ""), "no such mode here")


def base_mode(mode: NavMode, armed: bool) -> int:
    """HEARTBEAT.base_mode: custom mode enabled, with the flags of what the mode does, and armed."""
    m = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    if mode in (NavMode.MANUAL, NavMode.VELOCITY, NavMode.LOITER):
        m |= mav.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
    if mode in (NavMode.VELOCITY, NavMode.LOITER, NavMode.HOLD, NavMode.RTL, NavMode.AUTO):
        m |= mav.MAV_MODE_FLAG_STABILIZE_ENABLED | mav.MAV_MODE_FLAG_GUIDED_ENABLED
    if mode in (NavMode.AUTO, NavMode.RTL):
        m |= mav.MAV_MODE_FLAG_AUTO_ENABLED
    return m | (mav.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0)


def available_modes(index: int = 0) -> list:
    """AVAILABLE_MODES for every mode (index 0) or one (1..n); a mode not in AVAILABLE_MODES is marked not user
    selectable, so a ground station names it in a heartbeat but does not offer it."""
    out = []
    for i, mode in enumerate(FLIGHT_MODES, start=1):
        if index not in (0, i):
            continue
        props = 0 if mode.number in AVAILABLE_MODES else mav.MAV_MODE_PROPERTY_NOT_USER_SELECTABLE
        out.append(mav.MAVLink_available_modes_message(len(FLIGHT_MODES), i, mode.standard, mode.number, props,
                                                       mode.name.encode()))
    return out


def current_mode(number: int):
    """CURRENT_MODE of the mode ``number``."""
    mode = MODE_OF_NUMBER[number]
    return mav.MAVLink_current_mode_message(mode.standard, mode.number, mode.number)


def available_modes_monitor():
    return mav.MAVLink_available_modes_monitor_message(AVAILABLE_MODES_SEQ)
