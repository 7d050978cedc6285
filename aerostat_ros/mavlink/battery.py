"""The battery as the MAVLink vehicle sees it (no ROS), as ArduPilot's AP_BattMonitor does it: the simulator's
battery state checked at the edge; BATTERY_STATUS and SYS_STATUS's battery fields (QGroundControl's battery
indicator and MAVProxy's ``bat`` read them); and the battery failsafe of the BATT_* parameters with ArduPilot's
meanings (docs/ground_stations.md, "The battery"):

- a voltage below BATT_LOW_VOLT (BATT_CRT_VOLT) for longer than BATT_LOW_TIMER seconds is low (critical); a
  timer of 0 turns the voltage checks off;
- a remaining capacity below BATT_LOW_MAH (BATT_CRT_MAH) is low (critical) at once;
- a threshold of 0 is off; critical is checked before low; a failsafe only rises (low, then critical), and each
  rise is the navigator's to tell (a STATUSTEXT) and to act on (BATT_FS_LOW_ACT, BATT_FS_CRT_ACT: 0 none, 1
  LAND, as Blimp's); it clears once the vehicle is disarmed and the battery is above both thresholds again
  (recharged, or reset);
- arming is refused while a failsafe holds, and while a critical threshold is above its low one."""

from __future__ import annotations

import math
from dataclasses import dataclass

from aerostat_ros.param import defaults_from

from . import mavlink2 as mav
from .params import BATTERY_PARAMS
from .telemetry import TelemetryRejected, check_time, int_field

MAX_VOLTAGE_V = 1000.0
MAX_CURRENT_A = 1.0e5
MAX_CHARGE_AH = 1.0e7
MAX_CELLS = 1000
CELL_FIELDS, CELL_EXT_FIELDS = 10, 4          # BATTERY_STATUS voltages[10] and voltages_ext[4]
UINT16_NONE = 0xFFFF                          # a voltages[] cell with no value
MAX_CELL_MV = 65534                           # one field's largest value: a larger total is split over cells
LEVELS = ("", "low", "critical")
CHARGE_STATE = {"": mav.MAV_BATTERY_CHARGE_STATE_OK, "low": mav.MAV_BATTERY_CHARGE_STATE_LOW,
                "critical": mav.MAV_BATTERY_CHARGE_STATE_CRITICAL}


@dataclass(frozen=True)
class BatterySample:
    """One battery state from the simulator: terminal voltage (V), current (A, > 0 charging, as ROS's
    BatteryState), charge and capacity (Ah), state of charge 0..1, and the series cells' voltages (V)."""
    sim_time_s: float
    voltage_v: float
    current_a: float
    charge_ah: float
    capacity_ah: float
    soc: float
    cell_v: tuple


def _bounded(name, value, low, high) -> float:
    v = float(value)
    if not (math.isfinite(v) and low <= v <= high):
        raise TelemetryRejected(f"battery {name}: {value!r} is not a finite number within {low:g}..{high:g}")
    return v


def check_battery(sim_time_s, voltage_v, current_a, charge_ah, capacity_ah, soc, cell_v) -> BatterySample:
    """A battery state checked: finite, within its bounds, the charge within the capacity, at most MAX_CELLS
    cells; TelemetryRejected naming the first bad value."""
    t = check_time(sim_time_s)
    cells = list(cell_v)
    if len(cells) > MAX_CELLS:
        raise TelemetryRejected(f"battery cell_voltage: {len(cells)} cells, at most {MAX_CELLS}")
    capacity = _bounded("capacity", capacity_ah, 0.0, MAX_CHARGE_AH)
    if capacity <= 0.0:
        raise TelemetryRejected(f"battery capacity: {capacity_ah!r} Ah, must be above 0")
    return BatterySample(t, _bounded("voltage", voltage_v, 0.0, MAX_VOLTAGE_V),
                         _bounded("current", current_a, -MAX_CURRENT_A, MAX_CURRENT_A),
                         _bounded("charge", charge_ah, 0.0, capacity), capacity, _bounded("percentage", soc, 0.0, 1.0),
                         tuple(_bounded("cell_voltage", v, 0.0, MAX_VOLTAGE_V) for v in cells))


@dataclass
@defaults_from(BATTERY_PARAMS)
class BatteryConfig:
    """The BATT_* parameters (mavlink/params.py BATTERY_PARAMS), ArduPilot's names and units."""
    batt_capacity_mah: int
    batt_low_volt: float
    batt_low_mah: int
    batt_crt_volt: float
    batt_crt_mah: int
    batt_fs_low_act: int
    batt_fs_crt_act: int
    batt_low_timer_s: int


class BatteryMonitor:
    """The last good battery state, the failsafe level it has reached, and the messages that tell them."""

    def __init__(self, config: BatteryConfig, clock):
        self.config, self.clock = config, clock
        self.sample: BatterySample | None = None
        self.failsafe = ""                      # '', 'low' or 'critical': only rises until it clears
        self.failsafes = 0
        self._low_volt_since = {"low": math.inf, "critical": math.inf}

    def take(self, sample: BatterySample):
        self.sample = sample

    # --- what the monitor reports -------------------------------------------------------------------------
    @property
    def capacity_mah(self) -> float:
        """BATT_CAPACITY, or (0) the simulated battery's own."""
        if self.config.batt_capacity_mah > 0.0:
            return self.config.batt_capacity_mah
        return 1000.0 * self.sample.capacity_ah if self.sample is not None else 0.0

    @property
    def remaining_mah(self) -> float:
        return 1000.0 * self.sample.charge_ah if self.sample is not None else math.nan

    @property
    def consumed_mah(self) -> float:
        return max(self.capacity_mah - self.remaining_mah, 0.0)

    @property
    def remaining_percent(self) -> int:
        """0..100, -1 unknown: what is left of BATT_CAPACITY (of the battery's own when it is 0)."""
        if self.sample is None or self.capacity_mah <= 0.0:
            return -1
        return int_field(100.0 * min(self.remaining_mah / self.capacity_mah, 1.0), "int8", -1)

    def prearm_failure(self) -> str:
        c = self.config
        for kind, low, critical in (("voltage", c.batt_low_volt, c.batt_crt_volt),
                                    ("capacity", c.batt_low_mah, c.batt_crt_mah)):
            if low > 0.0 and critical > 0.0 and critical > low:
                return f"Battery {kind} failsafe critical > low"
        if self.failsafe:
            return f"Battery failsafe: {self.failsafe}"
        return ""

    # --- the failsafe -----------------------------------------------------------------------------------------
    def _level_now(self, now) -> str:
        """The level the battery is at now: critical before low, capacity at once, voltage after the timer."""
        s, c = self.sample, self.config
        if s is None:
            return ""
        for level, volt, mah in (("critical", c.batt_crt_volt, c.batt_crt_mah), ("low", c.batt_low_volt,
                                                                                 c.batt_low_mah)):
            if mah > 0.0 and self.remaining_mah < mah:
                return level
            if c.batt_low_timer_s > 0.0 and volt > 0.0 and s.voltage_v < volt:
                self._low_volt_since[level] = min(self._low_volt_since[level], now)
                if now - self._low_volt_since[level] > c.batt_low_timer_s:
                    return level
            else:
                self._low_volt_since[level] = math.inf
        return ""

    def check(self, armed: bool, now=None) -> str:
        """'low' or 'critical' when the failsafe has just risen to it, 'cleared' when it has just cleared, else ''."""
        now = self.clock() if now is None else now
        level = self._level_now(now)
        if LEVELS.index(level) > LEVELS.index(self.failsafe):
            self.failsafe = level
            self.failsafes += 1
            return level
        if self.failsafe and not level and not armed:
            self.failsafe = ""
            return "cleared"
        return ""

    def describe(self) -> str:
        """The battery now, for a failsafe's text."""
        if self.sample is None:
            return "no battery state"
        return (f"{self.sample.voltage_v:.2f} V, {self.remaining_mah:.0f} mAh left ({self.remaining_percent} %)")

    def action(self, level: str) -> int:
        """BATT_FS_LOW_ACT or BATT_FS_CRT_ACT for a level."""
        return self.config.batt_fs_crt_act if level == "critical" else self.config.batt_fs_low_act

    # --- messages -------------------------------------------------------------------------------------------
    def cell_fields(self) -> tuple:
        """(voltages[10], voltages_ext[4]) in mV: each series cell while they fit, else the total in cell 0 (split
        over cells above 65534 mV, as the message defines)."""
        s = self.sample
        cells = [int_field(1000.0 * v, "uint16", UINT16_NONE) for v in s.cell_v]
        if not cells or len(cells) > CELL_FIELDS + CELL_EXT_FIELDS:
            total = 1000.0 * s.voltage_v
            cells = []
            while total > 0.0 and len(cells) < CELL_FIELDS:
                cells.append(int(min(total, MAX_CELL_MV)))
                total -= cells[-1]
            cells = cells or [0]
        voltages = (cells[:CELL_FIELDS] + [UINT16_NONE] * CELL_FIELDS)[:CELL_FIELDS]
        ext = (cells[CELL_FIELDS:] + [0] * CELL_EXT_FIELDS)[:CELL_EXT_FIELDS]
        return voltages, ext

    def current_ca(self) -> int:
        """Discharge positive (ArduPilot's sign), in cA, -1 unknown; beyond int16 the field saturates."""
        return int_field(-100.0 * self.sample.current_a, "int16", -1) if self.sample is not None else -1

    def time_remaining_s(self) -> int:
        """At the present discharge current, the charge left; 0 (unknown) while charging or idle."""
        s = self.sample
        if s is None or s.current_a >= 0.0:
            return 0
        return int_field(3600.0 * s.charge_ah / -s.current_a, "int32", 0)

    def battery_status(self):
        """BATTERY_STATUS (147), battery 0, or None before the first sample."""
        s = self.sample
        if s is None:
            return None
        voltages, ext = self.cell_fields()
        state = CHARGE_STATE[self.failsafe]
        if not self.failsafe and s.current_a > 0.0:
            state = mav.MAV_BATTERY_CHARGE_STATE_CHARGING
        return mav.MAVLink_battery_status_message(
            0, mav.MAV_BATTERY_FUNCTION_ALL, mav.MAV_BATTERY_TYPE_LIPO, 0x7FFF, voltages, self.current_ca(),
            int_field(self.consumed_mah, "int32", -1), -1, self.remaining_percent, self.time_remaining_s(), state,
            ext, 0, 0)

    def sys_status_fields(self) -> tuple:
        """SYS_STATUS's (voltage_battery mV, current_battery cA, battery_remaining %): unknown ones as the message
        says (UINT16_MAX, -1, -1)."""
        if self.sample is None:
            return UINT16_NONE, -1, -1
        return (int_field(1000.0 * self.sample.voltage_v, "uint16", UINT16_NONE), self.current_ca(),
                self.remaining_percent)

    def status_bits(self) -> tuple:
        """(present, enabled, healthy) SYS_STATUS bits: the battery sensor, unhealthy while a failsafe holds."""
        if self.sample is None:
            return 0, 0, 0
        bit = mav.MAV_SYS_STATUS_SENSOR_BATTERY
        return bit, bit, 0 if self.failsafe else bit
