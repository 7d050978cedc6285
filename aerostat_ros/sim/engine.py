"""The simulation engine behind the aerostat_sim node, without ROS: model, actuators, command validation,
watchdog, arm/pause/reset and fault handling.  The node only converts messages and keeps time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from aerostat_ros.model.actuators import ThrusterActuators
from aerostat_ros.model.dynamics import Model
from aerostat_ros.model.errors import ModelFault
from aerostat_ros.model.params import AerostatParams
from aerostat_ros.model.state import AUX_SIZE, AUX_TENSION, EULER, POSITION, VELOCITY, WRENCH_SIZE, Z_D, zero_state
from aerostat_ros.model.thrusters import THRUSTER_COUNT, THRUSTER_NAMES, TILT_RANGE_RAD
from aerostat_ros.model.wind import MAX_WIND_MPS, OneMinusCosineGust, WindConfig, WindField, build_wind_field
from aerostat_ros.validation import checked_vector


class CommandRejected(ValueError):
    """A thruster command out of the model's names, sizes or limits; the message names the fault."""


class WindRejected(ValueError):
    """A wind input or setting that cannot be applied; the message names the fault."""


@dataclass
class Counters:
    """What the engine did and refused, for /diagnostics."""
    steps: int = 0
    commands_accepted: int = 0
    commands_rejected: int = 0
    faults: int = 0
    wind_inputs_accepted: int = 0
    wind_inputs_rejected: int = 0
    gusts: int = 0


# An external wind (wind/input) is samples of the air around the hull, not a force: the wind acting follows them at
# most this fast (m/s^2), a change of the air mass around a 15-36 m hull, not a jump of one physics step.  Then no
# input faults the model: the demo model takes any input up to the 100 m/s limit, held or switched between +-100
# at any period (test_sim_engine); followed at 1 m/s^2, +-100 switched each second lays its sling flat in 9 s.
# Sharper gusts are the wind field's (wind/trigger_gust, the Dryden turbulence).
WIND_INPUT_MAX_RATE_MPS2 = 0.2
PLACE_TRIAL_S = 2.0              # a teleported state is flown this long on a copy first: one it faults from, refused
ZERO_PROFILE = np.array([[0.0, 0.0, 0.0, 0.0]])    # a mean of nothing: the series is the whole wind


class SimEngine:
    """Fixed-step RK4 of the aerostat with its thruster actuators."""

    def __init__(self, params: AerostatParams, physics_rate_hz: float = 200.0, command_timeout_s: float = 0.5,
                 initial_state=None, start_armed: bool = False, wind: WindConfig | None = None,
                 wind_input_timeout_s: float = 1.0):
        self.params = params
        self.model = Model(params)
        self.dt = 1.0 / physics_rate_hz
        self.command_timeout_s = command_timeout_s
        self.initial_state = zero_state() if initial_state is None else np.asarray(initial_state, float).copy()
        self.start_armed = start_armed
        self.joint_names = THRUSTER_NAMES
        self.tilt_range = TILT_RANGE_RAD
        self.thrust_range = (0.0, params.thrust_max_n)
        self.actuators = ThrusterActuators(params)
        self.counters = Counters()
        self.wind_config = wind if wind is not None else WindConfig(mean_ned_mps=params.wind_ned_mps)
        self.wind_input_timeout_s = wind_input_timeout_s
        self.sensors = None
        self.power = None
        self.reset()
        self._compile_kernel()

    def _compile_kernel(self):
        """One RK4 step of a scratch state, so numba compiles (or loads) the stepping kernel now: the first step a
        client asks for (a lock-step call with its time-out) does not wait for the compiler."""
        try:
            self.model.step_in_place(self.x.copy(), self.wrench.copy(), self.dt, 1, 0.0, np.zeros((2, 3)),
                                     self.wind.profile)
        except ModelFault:
            pass                                 # the initial state faults: the first real step says so

    def attach_sensors(self, suite):
        """Sensors (aerostat_ros.sensors.suite.SensorSuite) sampled on this engine's clock: each physics chunk ends
        at the next sample due, so every reading is of the state at its own instant."""
        self.sensors = suite
        suite.reset(self.t_s)

    def attach_power(self, system):
        """A power system (aerostat_ros.energy.system.PowerSystem) stepped on this engine's clock: each of its steps
        sees the state at its instant, and the thrust limit it leaves scales the thrust commanded until the next."""
        self.power = system
        system.reset()
        system.restart_clock(self.t_s)

    # --- lifecycle ---------------------------------------------------------------------------------------
    def reset(self, keep_time: bool = False):
        """Back to the initial state, disarmed unless start_armed; keep_time leaves sim time running (a vehicle
        of a fleet, whose clock is the fleet's)."""
        self.x = self.initial_state.copy()
        if not keep_time or not hasattr(self, "steps"):
            self.t_s = 0.0
            self.steps = 0
        self.actuators.reset()
        self.thrust_cmd_n = np.zeros(THRUSTER_COUNT)
        self.thrust_wanted_n = np.zeros(THRUSTER_COUNT)    # the thrust the commands ask for now, before a limit
        self.tilt_cmd_rad = np.zeros(THRUSTER_COUNT)
        self.last_command_t_s = -math.inf
        self.armed = self.start_armed
        self.paused = False
        self.fault: ModelFault | None = None
        self.wrench = np.zeros(WRENCH_SIZE)
        self.aux = np.zeros(AUX_SIZE)
        self.wind_input_ned_mps = np.zeros(3)   # the last input: where the external wind is heading
        self._input_wind = None                 # the external wind acting now (None: the field's)
        self._wind_accel = np.zeros(3)          # the wind's acceleration over the last step (the IMU's truth)
        self.last_wind_input_t_s = -math.inf
        self._triggered_gusts = []
        self._build_wind()
        self._refresh_outputs()
        if self.sensors is not None:
            self.sensors.reset(self.t_s)
        if self.power is not None:
            self.power.reset()
            self.power.restart_clock(self.t_s)

    def start_at(self, steps: int):
        """Join a clock that has run ``steps`` physics steps (a vehicle spawned into a running sim): its time, its
        wind field and its sensors from there."""
        self.steps = int(steps)
        self.t_s = self.steps * self.dt
        self._build_wind()
        if self.sensors is not None:
            self.sensors.reset(self.t_s)
        if self.power is not None:
            self.power.restart_clock(self.t_s)

    def restart_clock(self):
        """Sim time back to 0 with the state kept (a reset of time alone): the commands, wind inputs and gusts of
        the old time are forgotten (thrust zero until the next command), the turbulence starts again from its seed."""
        self.last_command_t_s = -math.inf
        self.last_wind_input_t_s = -math.inf
        self._input_wind = None
        self._triggered_gusts = []
        self.start_at(0)

    def place(self, x) -> str:
        """Put the vehicle in model state ``x`` now (a teleport); '' when done, else why not (nothing changes): a
        faulted vehicle is reset first, and a state the model cannot be in (a slack sling, out of the atmosphere), or
        cannot fly on from for PLACE_TRIAL_S, is refused."""
        if self.fault is not None:
            return f"model fault, reset first: {self.fault}"
        x = np.asarray(x, float)
        try:
            self.model.outputs(x, self.wrench, self.t_s)
            # and it can fly on from it, with the wrench held: a state it faults from within PLACE_TRIAL_S (at 100 m/s
            # or 10 rad/s the sling goes horizontal within a second) is refused, not taken
            self.model.step_in_place(x.copy(), np.asarray(self.wrench, float), self.dt,
                                     max(1, int(round(PLACE_TRIAL_S / self.dt))))
        except ModelFault as fault:
            return f"the model cannot be in that state: {fault}"
        self.x[:] = x
        self._build_wind()                       # the wind at the new altitude
        self._refresh_outputs()
        return ""

    def arm(self, armed: bool) -> str:
        """Arm (True) or disarm; '' when done, else why not: a faulted model is not armed (reset it first), the
        same rule the MAVLink vehicle's pre-arm check applies.  Disarming is always taken."""
        if armed and self.fault is not None:
            return f"model fault, reset first: {self.fault}"
        self.armed = bool(armed)
        return ""

    # --- wind (docs/model.md §19) ---------------------------------------------------------------------------
    @property
    def altitude_m(self) -> float:
        return self.params.altitude_m - float(self.x[Z_D])

    def _build_wind(self):
        self.wind = self.make_wind_field(self.wind_config)
        self.wind.gusts.extend(self._triggered_gusts)
        self._hold_wind_now()

    def make_wind_field(self, config: WindConfig) -> WindField:
        """The field of a configuration at this vehicle's altitude, from now (WindRejected if it cannot be made)."""
        try:
            return build_wind_field(config, max(self.altitude_m, 0.0), self.dt,
                                    2.0 * self.params.hull_semi_axis_a_m, t_s=self.t_s)
        except ValueError as exc:
            raise WindRejected(str(exc)) from None

    def set_wind_config(self, config: WindConfig):
        """A new wind from now on (the turbulence starts again from its seed; triggered gusts stay)."""
        self.make_wind_field(config)             # raises before anything changes
        self.wind_config = config
        self._build_wind()

    def trigger_gust(self, amplitude_mps: float, length_m: float, direction_ned) -> OneMinusCosineGust:
        """A 1 - cosine gust starting now, passing at the field's reference speed."""
        try:
            gust = OneMinusCosineGust(amplitude_mps, length_m, tuple(direction_ned), self.t_s,
                                      self.wind.reference_speed_mps)
        except ValueError as exc:
            raise WindRejected(str(exc)) from None
        self._triggered_gusts.append(gust)
        self.wind.gusts.append(gust)
        self.counters.gusts += 1
        return gust

    def wind_input(self, wind_ned_mps):
        """An external wind (NED, m/s) that replaces the field while it is fresh (wind_input_timeout_s)."""
        try:
            w = checked_vector("wind (m/s)", wind_ned_mps, 3, MAX_WIND_MPS, WindRejected)
        except WindRejected:
            self.counters.wind_inputs_rejected += 1
            raise
        if self._input_wind is None:            # it starts from the wind acting now: no jump
            self._input_wind = np.array(self.wind_ned_mps, dtype=float)
        self.wind_input_ned_mps = w
        self.last_wind_input_t_s = self.t_s
        self.counters.wind_inputs_accepted += 1
        self._hold_wind_now()

    @property
    def wind_input_fresh(self) -> bool:
        return self.t_s - self.last_wind_input_t_s <= self.wind_input_timeout_s

    def _hold_wind_now(self):
        """The model's wind set to what acts at this instant (for the outputs between steps)."""
        if self._input_wind is not None:
            self.model.set_wind(self._input_wind)
        else:
            self.model.set_wind(self.wind.mean.at(self.altitude_m) + self.wind.peek())

    def _slewed_input(self, field_series, chunk: int) -> np.ndarray:
        """(chunk + 1, 3) NED: the external wind over the chunk, each step at most WIND_INPUT_MAX_RATE_MPS2 * dt
        toward the input while it is fresh, toward the field (its mean here plus its time-varying part) once it is
        not; the field takes over again when the two meet."""
        w = self._input_wind                         # now (row 0); the rows after it are the steps to come
        step = WIND_INPUT_MAX_RATE_MPS2 * self.dt
        if self.wind_input_fresh:                    # one target for the chunk: a straight line to it, capped
            d = self.wind_input_ned_mps - w
            n = float(np.linalg.norm(d))
            k = np.arange(chunk + 1)[:, None]
            out = w + d * (np.minimum(k * step, n) / n) if n > 0.0 else np.repeat(w[None, :], chunk + 1, axis=0)
            self._input_wind = out[-1].copy()
            return out
        out = np.empty((chunk + 1, 3))               # back to the field, which moves: step by step until they meet
        out[0] = w
        mean = self.wind.mean.at(self.altitude_m)
        met = False
        for k in range(1, chunk + 1):
            target = mean + field_series[k]
            d = target - w
            n = float(np.linalg.norm(d))
            met = n <= step
            w = target if met else w + d * (step / n)
            out[k] = w
        self._input_wind = None if met else w.copy()
        return out

    @property
    def wind_ned_mps(self) -> np.ndarray:
        """The wind acting on the vehicle now, NED, m/s."""
        return self.model.wind_ned_mps

    # --- commands ----------------------------------------------------------------------------------------
    def validate_command(self, names, position, effort):
        """(thrust_n, tilt_rad) in thruster order from JointState fields, or CommandRejected naming the fault."""
        names = list(names)
        if sorted(names) != sorted(self.joint_names) or len(set(names)) != len(names):
            raise CommandRejected(f"joint names must be {list(self.joint_names)} (any order), got {names}")
        if len(position) != THRUSTER_COUNT or len(effort) != THRUSTER_COUNT:
            raise CommandRejected(f"position and effort need {THRUSTER_COUNT} values, got "
                                  f"{len(position)} and {len(effort)}")
        order = [names.index(n) for n in self.joint_names]
        tilt = np.asarray(position, dtype=float)[order]
        thrust = np.asarray(effort, dtype=float)[order]
        for label, values in (("position (tilt)", tilt), ("effort (thrust)", thrust)):
            bad = [self.joint_names[i] for i in range(THRUSTER_COUNT) if not math.isfinite(values[i])]
            if bad:
                raise CommandRejected(f"non-finite {label} for {', '.join(bad)}")
        for label, values, (low, high), unit in (("tilt", tilt, self.tilt_range, "rad"),
                                                 ("thrust", thrust, self.thrust_range, "N")):
            bad = [f"{self.joint_names[i]}={values[i]:g}" for i in range(THRUSTER_COUNT)
                   if not (low <= values[i] <= high)]
            if bad:
                raise CommandRejected(f"{label} out of range [{low:g}, {high:g}] {unit}: {', '.join(bad)}")
        return thrust, tilt

    def command(self, names, position, effort):
        """Validate and take a thruster command; on rejection the last good command stays."""
        try:
            thrust, tilt = self.validate_command(names, position, effort)
        except CommandRejected:
            self.counters.commands_rejected += 1
            raise
        self.thrust_cmd_n, self.tilt_cmd_rad = thrust, tilt
        self.last_command_t_s = self.t_s
        self.counters.commands_accepted += 1

    @property
    def command_stale(self) -> bool:
        return self.t_s - self.last_command_t_s > self.command_timeout_s

    # --- stepping ----------------------------------------------------------------------------------------
    def step(self, n: int = 1) -> int:
        """Advance up to n physics steps (none while paused or faulted); returns the steps done."""
        done = 0
        while done < n and not self.paused and self.fault is None:
            self._sample_sensors()
            stale = self.command_stale
            thrust = self.thrust_cmd_n if (self.armed and not stale) else np.zeros(THRUSTER_COUNT)
            self.thrust_wanted_n = thrust
            power = self.power
            if power is not None:
                if power.next_due_s <= self.t_s + 1e-9:
                    self._step_power()
                if power.report.thrust_scale < 1.0:          # the energy left limits the thrust drawn
                    thrust = thrust * power.report.thrust_scale
            # the chunk runs until the watchdog fires (its commands held): the state alone when the actuators have
            # settled, the actuators with it (compiled, step by step) while they move
            settled = self.actuators.settled(thrust, self.tilt_cmd_rad)
            if settled:
                self.actuators.tilt_rate_radps[:] = 0.0
            chunk = n - done
            if not stale:
                to_stale = math.floor((self.last_command_t_s + self.command_timeout_s - self.t_s) / self.dt)
                chunk = max(1, min(chunk, to_stale))
            due_s = self.sensors.next_due_s if self.sensors is not None else math.inf
            if self.power is not None:
                due_s = min(due_s, self.power.next_due_s)
            if due_s < math.inf:                   # the chunk ends at the next sample or power step due
                chunk = max(1, min(chunk, math.ceil((due_s - self.t_s) / self.dt - 1e-6)))
            fresh = self.wind_input_fresh
            if fresh:                              # an external wind holds until it goes stale
                to_expiry = math.floor((self.last_wind_input_t_s + self.wind_input_timeout_s - self.t_s) / self.dt)
                chunk = max(1, min(chunk, to_expiry + 1))
            series = self.wind.advance(chunk)      # the field keeps time even while an input replaces it
            profile = self.wind.profile
            if self._input_wind is not None:       # the external wind, slewed (WIND_INPUT_MAX_RATE_MPS2)
                series = self._slewed_input(series, chunk)
                profile = ZERO_PROFILE
            try:
                if settled:
                    steps = self.model.step_in_place(self.x, self.wrench, self.dt, chunk, self.t_s, series, profile)
                else:                              # stale: thrust to zero, tilt held
                    steps, self.wrench = self.actuators.step_with_model(self.model, self.x, thrust, self.tilt_cmd_rad,
                                                                        self.dt, chunk, self.t_s, series, profile)
            except ModelFault as fault:           # x is the last good state, `good` steps into the chunk
                if not settled:                    # the actuators as the faulting step moved them, and their wrench
                    self.wrench = self.actuators.wrench()
                good = int(round((fault.time_s - self.t_s) / self.dt))
                self.steps += good
                self.t_s = self.steps * self.dt
                done += good
                self.fault = fault
                self.counters.faults += 1
                break
            self.steps += steps
            self.t_s = self.steps * self.dt
            done += steps
            self._wind_accel = (series[-1] - series[-2]) / self.dt     # over the last step (§19.5)
        self._sample_sensors()
        if self.power is not None and self.fault is None and self.power.next_due_s <= self.t_s + 1e-9:
            self._step_power()
        self.counters.steps += done
        return done

    def _step_power(self):
        """The power system's step due now: the state at this instant, the thrust wanted now."""
        x, a = self.x, self.actuators
        self.power.step(self.t_s, x[POSITION], x[EULER], x[VELOCITY], self.wind_ned_mps, a.thrust_n, a.tilt_rad,
                        self.thrust_wanted_n)

    def _sample_sensors(self):
        if self.sensors is not None and self.fault is None and self.sensors.next_due_s <= self.t_s + 1e-9:
            self.sensors.sample(self.t_s, self.x, self._derivative_now)

    def _derivative_now(self):
        """x_dot with the wind that acts at this instant and its acceleration over the last step (the kernel's steps
        take theirs from the series; the model's own wind is otherwise the last one held, still), for the IMU's
        specific force."""
        self._hold_wind_now()
        self.model.set_wind(self.model.wind_ned_mps, self._wind_accel)
        x_dot = self.model.derivative(self.x, self.wrench, self.t_s)
        self.model.set_wind(self.model.wind_ned_mps)
        return x_dot

    def state_derivative(self) -> np.ndarray:
        """x_dot now (docs/model.md; zeros when the model is faulted), for a state's accelerations."""
        try:
            return self._derivative_now()
        except ModelFault:
            return np.zeros_like(self.x)

    def _refresh_outputs(self):
        try:
            out = self.model.outputs(self.x, self.wrench, self.t_s)
            self.aux = np.array(list(out.values()))
        except ModelFault as fault:
            if self.fault is None:
                self.fault = fault
                self.counters.faults += 1

    def outputs(self) -> np.ndarray:
        """Auxiliary outputs (state.AUX_*) at the current state."""
        self._refresh_outputs()
        return self.aux

    @property
    def tension_margin_n(self) -> float:
        return float(self.aux[AUX_TENSION] - self.params.min_tension_n)


