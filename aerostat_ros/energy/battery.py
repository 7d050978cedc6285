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
from numba import njit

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

    def add(self, tally):
        """One step's tally (battery_step's BT_*) counted."""
        self.energy_in_wh += float(tally[BT_IN_WH])
        self.energy_out_wh += float(tally[BT_OUT_WH])
        self.curtailed_wh += float(tally[BT_CURTAILED_WH])
        self.unserved_wh += float(tally[BT_UNSERVED_WH])
        self.clamped_empty += int(tally[BT_EMPTY])
        self.clamped_full += int(tally[BT_FULL])


# A pack, packed for the compiled step that the class below and the Gymnasium batch both call: its constants
# (capacity Ah, cells in series, resistance ohm, largest charging and discharging currents A, coulombic efficiency),
BC_CAPACITY_AH, BC_CELLS, BC_RESISTANCE_OHM, BC_MAX_CHARGE_A, BC_MAX_DISCHARGE_A, BC_EFFICIENCY = range(6)
BC_SIZE = 6
# its state (charge Ah, current A: > 0 charging, as the power; BatteryState's sign),
BS_CHARGE_AH, BS_CURRENT_A = 0, 1
BS_SIZE = 2
# and one step's tally (energies Wh at the terminals in, out, curtailed, unserved; 1 where it ended clamped empty,
# full).
BT_IN_WH, BT_OUT_WH, BT_CURTAILED_WH, BT_UNSERVED_WH, BT_EMPTY, BT_FULL = range(6)
BT_SIZE = 6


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
        self.soc_nodes = np.ascontiguousarray(ocv_soc, float)
        self.cell_v_nodes = np.ascontiguousarray(ocv_cell_v, float)
        self.capacity_wh = float(capacity_wh)
        capacity_ah = self.capacity_wh / (self.cells * self.mean_cell_voltage_v)
        self.constants = np.array([capacity_ah, self.cells, float(resistance_ohm), max_charge_c * capacity_ah,
                                   max_discharge_c * capacity_ah, float(coulombic_efficiency)])
        self.state = np.zeros(BS_SIZE)
        self._tally = np.zeros(BT_SIZE)
        self.initial_soc = float(initial_soc)
        self.counters = BatteryCounters()
        self.reset()

    @property
    def capacity_ah(self) -> float:
        return float(self.constants[BC_CAPACITY_AH])

    @property
    def resistance_ohm(self) -> float:
        return float(self.constants[BC_RESISTANCE_OHM])

    @property
    def max_charge_a(self) -> float:
        return float(self.constants[BC_MAX_CHARGE_A])

    @property
    def max_discharge_a(self) -> float:
        return float(self.constants[BC_MAX_DISCHARGE_A])

    @property
    def charge_ah(self) -> float:
        return float(self.state[BS_CHARGE_AH])

    @property
    def current_a(self) -> float:
        return float(self.state[BS_CURRENT_A])

    @property
    def mean_cell_voltage_v(self) -> float:
        """The curve's mean over the state of charge 0..1 (held flat beyond its ends)."""
        s = np.concatenate([[0.0], self.soc_nodes, [1.0]])
        v = np.concatenate([[self.cell_v_nodes[0]], self.cell_v_nodes, [self.cell_v_nodes[-1]]])
        return float(np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(s)))

    def reset(self, soc: float | None = None):
        self.state[BS_CHARGE_AH] = self.capacity_ah * (self.initial_soc if soc is None else float(soc))
        self.state[BS_CURRENT_A] = 0.0

    @property
    def soc(self) -> float:
        return self.charge_ah / self.capacity_ah

    def open_circuit_v(self, soc: float | None = None) -> float:
        return float(open_circuit_v(self.constants, self.soc_nodes, self.cell_v_nodes,
                                    self.soc if soc is None else float(soc)))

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
        return float(max_discharge_w(self.constants, self.soc_nodes, self.cell_v_nodes, self.state))

    def step(self, power_w: float, dt_s: float) -> float:
        """Take (power_w > 0) or give (< 0) a power at the terminals for dt_s; returns the power it did take or give
        (the rest is curtailed or unserved, counted).  The charge is clamped to 0..capacity, and the clamp
        counted."""
        if not (math.isfinite(power_w) and math.isfinite(dt_s) and dt_s >= 0.0):
            raise ValueError(f"a battery step needs a finite power and a time >= 0, got {power_w!r} W, {dt_s!r} s")
        done = battery_step(self.constants, self.soc_nodes, self.cell_v_nodes, self.state, float(power_w),
                            float(dt_s), self._tally)
        self.counters.add(self._tally)
        return float(done)


@njit(cache=True)
def open_circuit_v(constants, soc_nodes, cell_v_nodes, soc):
    """The pack's open-circuit voltage at a state of charge: cells times the curve (held flat beyond its ends)."""
    return constants[BC_CELLS] * np.interp(soc, soc_nodes, cell_v_nodes)


@njit(cache=True)
def max_discharge_w(constants, soc_nodes, cell_v_nodes, state):
    """The most power the terminals can give now: by the current limit, the resistance (past V / 2R more current
    gives less power), and none when empty."""
    if state[BS_CHARGE_AH] <= 0.0:
        return 0.0
    v = open_circuit_v(constants, soc_nodes, cell_v_nodes, state[BS_CHARGE_AH] / constants[BC_CAPACITY_AH])
    r = constants[BC_RESISTANCE_OHM]
    i = constants[BC_MAX_DISCHARGE_A]
    if r > 0.0:
        i = min(i, v / (2.0 * r))
    return (v - i * r) * i


@njit(cache=True)
def battery_step(constants, soc_nodes, cell_v_nodes, state, power_w, dt_s, tally):
    """One step of the pack (``state`` in place): take (power_w > 0) or give (< 0) a power at the terminals for
    dt_s; returns the power it took (> 0) or gave (< 0), the rest curtailed or unserved.  The charge is clamped to
    0..capacity.  ``tally`` gets the step's energies and clamps (BT_*)."""
    for k in range(BT_SIZE):
        tally[k] = 0.0
    capacity, r, eta = constants[BC_CAPACITY_AH], constants[BC_RESISTANCE_OHM], constants[BC_EFFICIENCY]
    hours = dt_s / SECONDS_PER_HOUR
    v = open_circuit_v(constants, soc_nodes, cell_v_nodes, state[BS_CHARGE_AH] / capacity)
    if power_w >= 0.0:
        room_ah = capacity - state[BS_CHARGE_AH]
        i = current_for_power(v, r, power_w, True)
        i = min(i, constants[BC_MAX_CHARGE_A], room_ah / (eta * hours) if hours > 0 else math.inf)
        taken = (v + i * r) * i
        state[BS_CHARGE_AH] += eta * i * hours
        tally[BT_IN_WH] = taken * hours
        tally[BT_CURTAILED_WH] = (power_w - taken) * hours
        if state[BS_CHARGE_AH] >= capacity * (1.0 - 1e-12) and power_w > 0.0:
            state[BS_CHARGE_AH] = capacity
            tally[BT_FULL] = 1.0
        state[BS_CURRENT_A] = i
        return taken
    wanted = -power_w
    i = min(current_for_power(v, r, wanted, False), constants[BC_MAX_DISCHARGE_A],
            state[BS_CHARGE_AH] / hours if hours > 0 else math.inf)
    given = (v - i * r) * i
    state[BS_CHARGE_AH] -= i * hours
    tally[BT_OUT_WH] = given * hours
    tally[BT_UNSERVED_WH] = max(wanted - given, 0.0) * hours
    if state[BS_CHARGE_AH] <= capacity * 1e-12:
        state[BS_CHARGE_AH] = 0.0
        tally[BT_EMPTY] = 1.0
    state[BS_CURRENT_A] = -i
    return -given


@njit(cache=True)
def current_for_power(v, r, power_w, charging):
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
