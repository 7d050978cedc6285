"""The battery (docs/energy.md §4): charge counted in coulombs, the terminal voltage from an open-circuit-voltage
curve and the internal resistance, current limits, a coulombic efficiency on charging, and the clamps at empty
and full, each counted.

The pack is ``cells`` cells in series.  Its charge capacity Q follows from its energy E and the curve: E = cells
Q mean(V_oc), the mean over the state of charge, so a full discharge at no current gives back E.  A power P at the
terminals draws I with (V_oc - I R) I = P (discharging) or gives I with (V_oc + I R) I = P (charging); the
larger root's power V_oc^2 / (4 R) is the most a pack can deliver (ArduPilot SITL's sag, V = V_oc - I R)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

SECONDS_PER_HOUR = 3600.0


def curve_refusal(soc, cell_v) -> str:
    """Why an open-circuit-voltage curve cannot be one ('' when it can): as many states of charge as voltages, at
    least two, both rising strictly, the states within 0..1, every value finite."""
    soc, cell_v = np.asarray(soc, float), np.asarray(cell_v, float)
    if soc.shape != cell_v.shape or soc.ndim != 1 or soc.size < 2:
        return f"the curve needs as many states of charge as voltages, at least 2; got {soc.size} and {cell_v.size}"
    if not (np.all(np.isfinite(soc)) and np.all(np.isfinite(cell_v))):
        return "the curve's values must be finite"
    if np.any(np.diff(soc) <= 0.0) or np.any(np.diff(cell_v) <= 0.0):
        return "the curve must rise: states of charge and voltages each strictly increasing"
    if soc[0] < 0.0 or soc[-1] > 1.0:
        return f"the curve's states of charge must lie within 0..1, got {soc[0]:g}..{soc[-1]:g}"
    return ""


@dataclass
class BatteryCounters:
    """What the battery clamped and could not serve, for /diagnostics and the study."""
    energy_in_wh: float = 0.0             # at the terminals, charging
    energy_out_wh: float = 0.0            # at the terminals, discharging
    curtailed_wh: float = 0.0             # charging power offered and not taken (full, or the current limit)
    unserved_wh: float = 0.0              # discharging power asked for and not given (empty, or the limit)
    clamped_empty: int = 0                # steps that ended at empty
    clamped_full: int = 0                 # steps that ended at full


class Battery:
    """A pack's state: its charge (Ah) against its capacity, stepped by the power asked of it."""

    def __init__(self, capacity_wh, cells, ocv_soc, ocv_cell_v, resistance_ohm, max_charge_c, max_discharge_c,
                 coulombic_efficiency, initial_soc):
        reason = curve_refusal(ocv_soc, ocv_cell_v)
        if reason:
            raise ValueError(reason)
        if not (math.isfinite(capacity_wh) and capacity_wh > 0.0):
            raise ValueError(f"the capacity must be a finite number > 0 Wh, got {capacity_wh!r}")
        if not (0.0 < coulombic_efficiency <= 1.0):
            raise ValueError(f"the coulombic efficiency must be within (0, 1], got {coulombic_efficiency!r}")
        self.cells = int(cells)
        self.soc_nodes = np.asarray(ocv_soc, float)
        self.cell_v_nodes = np.asarray(ocv_cell_v, float)
        self.resistance_ohm = float(resistance_ohm)
        self.capacity_wh = float(capacity_wh)
        self.capacity_ah = self.capacity_wh / (self.cells * self.mean_cell_voltage_v)
        self.max_charge_a = max_charge_c * self.capacity_ah
        self.max_discharge_a = max_discharge_c * self.capacity_ah
        self.coulombic_efficiency = float(coulombic_efficiency)
        self.initial_soc = float(initial_soc)
        self.counters = BatteryCounters()
        self.reset()

    @property
    def mean_cell_voltage_v(self) -> float:
        """The curve's mean over the state of charge 0..1 (held flat beyond its ends)."""
        s = np.concatenate([[0.0], self.soc_nodes, [1.0]])
        v = np.concatenate([[self.cell_v_nodes[0]], self.cell_v_nodes, [self.cell_v_nodes[-1]]])
        return float(np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(s)))

    def reset(self, soc: float | None = None):
        self.charge_ah = self.capacity_ah * (self.initial_soc if soc is None else float(soc))
        self.current_a = 0.0              # > 0 charging, as the power; BatteryState's sign (negative discharging)

    @property
    def soc(self) -> float:
        return self.charge_ah / self.capacity_ah

    def open_circuit_v(self, soc: float | None = None) -> float:
        s = self.soc if soc is None else soc
        return self.cells * float(np.interp(s, self.soc_nodes, self.cell_v_nodes))

    @property
    def terminal_v(self) -> float:
        return self.open_circuit_v() + self.current_a * self.resistance_ohm

    @property
    def empty(self) -> bool:
        return self.charge_ah <= 0.0

    @property
    def full(self) -> bool:
        return self.charge_ah >= self.capacity_ah

    def max_discharge_w(self) -> float:
        """The most power the terminals can give now: by the current limit, the resistance, and none when empty."""
        if self.empty:
            return 0.0
        v = self.open_circuit_v()
        i = self.max_discharge_a
        if self.resistance_ohm > 0.0:
            i = min(i, v / (2.0 * self.resistance_ohm))       # past it, more current gives less power
        return (v - i * self.resistance_ohm) * i

    def step(self, power_w: float, dt_s: float) -> float:
        """Take (power_w > 0) or give (< 0) a power at the terminals for dt_s; returns the power it did take or give
        (the rest is curtailed or unserved, counted).  The charge is clamped to 0..capacity, and the clamp
        counted."""
        if not (math.isfinite(power_w) and math.isfinite(dt_s) and dt_s >= 0.0):
            raise ValueError(f"a battery step needs a finite power and a time >= 0, got {power_w!r} W, {dt_s!r} s")
        c, hours = self.counters, dt_s / SECONDS_PER_HOUR
        v, r = self.open_circuit_v(), self.resistance_ohm
        if power_w >= 0.0:
            room_ah = self.capacity_ah - self.charge_ah
            i = _current_for_power(v, r, power_w, charging=True)
            i = min(i, self.max_charge_a, room_ah / (self.coulombic_efficiency * hours) if hours > 0 else math.inf)
            taken = (v + i * r) * i
            self.charge_ah += self.coulombic_efficiency * i * hours
            c.energy_in_wh += taken * hours
            c.curtailed_wh += (power_w - taken) * hours
            if self.charge_ah >= self.capacity_ah * (1.0 - 1e-12) and power_w > 0.0:
                self.charge_ah = self.capacity_ah
                c.clamped_full += 1
            self.current_a = i
            return taken
        wanted = -power_w
        i = min(_current_for_power(v, r, wanted, charging=False), self.max_discharge_a,
                self.charge_ah / hours if hours > 0 else math.inf)
        given = (v - i * r) * i
        self.charge_ah -= i * hours
        c.energy_out_wh += given * hours
        c.unserved_wh += max(wanted - given, 0.0) * hours
        if self.charge_ah <= self.capacity_ah * 1e-12:
            self.charge_ah = 0.0
            c.clamped_empty += 1
        self.current_a = -i
        return -given


def _current_for_power(v, r, power_w, charging: bool) -> float:
    """The current that carries a power at the terminals: (v + I r) I = P charging, (v - I r) I = P discharging;
    discharging past the most the pack can give, the current of that most (v / 2r)."""
    if power_w <= 0.0:
        return 0.0
    if r <= 0.0:
        return power_w / v if v > 0.0 else 0.0
    if charging:
        return (-v + math.sqrt(v * v + 4.0 * r * power_w)) / (2.0 * r)
    disc = v * v - 4.0 * r * power_w
    return (v - math.sqrt(disc)) / (2.0 * r) if disc > 0.0 else v / (2.0 * r)
