"""A vehicle's power system (aerostat_ros.energy) as its power topics: power/battery (sensor_msgs/BatteryState),
power/sun (the sun's direction in base_link) and power/flow (the power flows, labelled), each stamped with the
sim time of the energy step it reports; a log line when the energy left starts (and stops) limiting the thrust;
and the 'aerostat_sim/power' status for /diagnostics.  An adapter: names and frames from msg_schemas/
aerostat_sim.yaml, frame conversions from aerostat_ros.frames."""

from __future__ import annotations

import math

from diagnostic_msgs.msg import DiagnosticStatus
from sensor_msgs.msg import BatteryState
from std_msgs.msg import MultiArrayDimension

from aerostat_ros import frames
from aerostat_ros.energy.clock import iso_utc
from aerostat_ros.energy.system import PowerSystem
from aerostat_ros.nodes.diagnostics import diagnostic_status
from aerostat_ros.nodes.topics import prefixed, stamp_of

FLOW = ("solar_w", "hotel_w", "thrusters_w", "battery_w", "curtailed_w", "unserved_w", "available_w",
        "thrust_scale", "thrust_cap_n", "sun_elevation_deg", "direct_w_m2", "utc_s")
FULL_SOC = 1.0 - 1e-9
MAX_REPORTED_W = 1.0e9          # an unlimited figure (no limit: the available power) goes out as this, finite


def _finite(value: float) -> float:
    return min(max(value, -MAX_REPORTED_W), MAX_REPORTED_W) if not math.isnan(value) else 0.0


class PowerOutputs:
    """One vehicle's power topics over its power system (the publishers are the vehicle's, by contract key)."""

    def __init__(self, system: PowerSystem, contract, frame_prefix: str, pubs: dict, log, name: str):
        self.system, self.pubs, self.log, self.name = system, pubs, log, name
        t = contract.topics
        self.m_battery = BatteryState()
        self.m_battery.header.frame_id = prefixed(frame_prefix, contract.frames["body"])
        self.m_battery.power_supply_technology = BatteryState.POWER_SUPPLY_TECHNOLOGY_LIPO
        self.m_battery.power_supply_health = BatteryState.POWER_SUPPLY_HEALTH_GOOD
        self.m_battery.present = True
        self.m_battery.temperature = math.nan                 # not modelled: NaN, as BatteryState says
        self.m_battery.location = "nacelle"
        self.m_sun = t["power_sun"].msg_class()
        self.m_sun.header.frame_id = prefixed(frame_prefix, t["power_sun"].frame)
        self.m_flow = t["power_flow"].msg_class()
        self.m_flow.layout.dim = [MultiArrayDimension(label=",".join(FLOW), size=len(FLOW), stride=len(FLOW))]
        self._sent_unix_s = None
        self.binding = False
        self.limit_events = 0

    def publish(self):
        """The newest energy step's topics, once each step."""
        s = self.system
        r = s.report
        if r.unix_s == self._sent_unix_s or math.isnan(r.unix_s):
            return
        self._sent_unix_s = r.unix_s
        stamp = stamp_of(r.unix_s - s.start_unix_s)
        b = s.battery
        m = self.m_battery
        m.header.stamp = stamp
        m.voltage = b.terminal_v
        m.current = b.current_a
        m.charge = b.charge_ah
        m.capacity = m.design_capacity = b.capacity_ah
        m.percentage = b.soc
        m.power_supply_status = (BatteryState.POWER_SUPPLY_STATUS_FULL if b.soc >= FULL_SOC else
                                 BatteryState.POWER_SUPPLY_STATUS_CHARGING if b.current_a > 0.0 else
                                 BatteryState.POWER_SUPPLY_STATUS_DISCHARGING if b.current_a < 0.0 else
                                 BatteryState.POWER_SUPPLY_STATUS_NOT_CHARGING)
        m.cell_voltage = [b.terminal_v / b.cells] * b.cells
        self.pubs["power_battery"].publish(m)
        self.m_sun.header.stamp = stamp
        sx, sy, sz = frames.frd_to_flu(r.sun_frd).tolist()
        self.m_sun.vector.x, self.m_sun.vector.y, self.m_sun.vector.z = sx, sy, sz
        self.pubs["power_sun"].publish(self.m_sun)
        self.m_flow.data = [_finite(float(getattr(r, k))) for k in FLOW[:-1]] + [r.unix_s]
        self.pubs["power_flow"].publish(self.m_flow)
        self._watch_limit(r)

    def _watch_limit(self, r):
        if r.limit_binding and not self.binding:
            self.limit_events += 1
            self.log.warning(f"{self.name}: the energy left limits the thrust to {100.0 * r.thrust_scale:.0f} % of "
                             f"the command: {r.available_w:.0f} W for the thrusters (state of charge "
                             f"{100.0 * self.system.battery.soc:.1f} %, reserve "
                             f"{100.0 * self.system.config.battery_reserve_soc:.0f} %, solar {r.solar_w:.0f} W)")
        elif self.binding and not r.limit_binding:
            self.log.info(f"{self.name}: the thrust is no longer limited by the energy left")
        self.binding = r.limit_binding

    def diagnostic_status(self, vehicle: str) -> DiagnosticStatus:
        """'aerostat_sim/power': the battery, the flows, the limit, and what was clamped, curtailed and unserved."""
        s = self.system
        b, r, c = s.battery, s.report, s.battery.counters
        values = {
            "utc": iso_utc(r.unix_s) if not math.isnan(r.unix_s) else "",
            "state_of_charge": f"{b.soc:.4f}",
            "voltage_v": f"{b.terminal_v:.3f}",
            "current_a": f"{b.current_a:.3f}",
            "solar_w": f"{r.solar_w:.1f}",
            "hotel_w": f"{r.hotel_w:.1f}",
            "thrusters_w": f"{r.thrusters_w:.1f}",
            "battery_w": f"{r.battery_w:.1f}",
            "available_w": f"{_finite(r.available_w):.1f}",
            "thrust_scale": f"{r.thrust_scale:.4f}",
            "limit_binding": str(r.limit_binding).lower(),
            "limit_events": str(self.limit_events),
            "sun_elevation_deg": f"{r.sun_elevation_deg:.3f}",
            "sun_visible": str(r.sun_visible).lower(),
            "energy_in_wh": f"{c.energy_in_wh:.3f}",
            "energy_out_wh": f"{c.energy_out_wh:.3f}",
            "curtailed_wh": f"{c.curtailed_wh:.3f}",
            "unserved_wh": f"{c.unserved_wh:.3f}",
            "clamped_empty": str(c.clamped_empty),
            "clamped_full": str(c.clamped_full),
        }
        if b.empty:
            level, message = "error", "battery empty: the thrusters get only the solar power left over"
        elif r.limit_binding:
            level, message = "warn", f"the energy left limits the thrust to {100.0 * r.thrust_scale:.0f} %"
        elif b.soc <= s.config.battery_reserve_soc:
            level, message = "warn", "battery at its reserve: it serves the hotel loads alone"
        else:
            level, message = "ok", f"battery {100.0 * b.soc:.1f} %"
        return diagnostic_status("aerostat_sim/power", vehicle, level, message, values)
