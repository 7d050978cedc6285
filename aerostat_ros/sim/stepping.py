"""How the sim's one clock advances, without ROS: the three stepping policies and when each publishes.

- free run: paced against the wall clock at ``real_time_factor`` (aerostat_ros.sim.pacing), or as fast as
  possible; outputs at every publishing instant of sim time, /clock at every clock instant between them;
- the step service (``lockstep``): nothing moves until ``step_service`` is called, which takes ``lockstep_steps``
  physics steps, /clock at every one, the outputs at the end;
- the controller lock-step (``controller_lockstep``, as PX4 SITL's lock-step with Gazebo): after each published
  frame the clock waits until every moving vehicle has a command stamped at or after it (``command_arrived``),
  re-sending the frame now and then, and goes on after ``controller_timeout_s`` of the wall clock (counted).

Paused (the whole sim: ``paused``; or every vehicle paused or faulted), the clock stands still but the held state
is still published at the publishing rate of wall time.  While the clock is held (paused or in ``lockstep``),
``step_simulation`` moves it by a given number of steps (the standard StepSimulation).  The node gives it a ``Fleet``
(the vehicles' engines, its publishers) and a steady clock; tests give it fakes of both (test_stepping).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Protocol

from aerostat_ros.param import defaults_from

from .pacing import MAX_TICK_S, Pacer, Shortfall
from .params import STEPPING_PARAMS

CONTROLLER_RESEND_S = 0.2    # controller lock-step: the awaited frame is sent again this often (wall time)


class Fleet(Protocol):
    """What the stepper drives: the node's vehicles and outputs."""

    def step(self, n: int) -> int:
        """n physics steps of every vehicle that can move; the steps the clock advanced (0 when none could)."""

    def stopped(self) -> bool:
        """Every vehicle paused or faulted."""

    def moving(self) -> dict:
        """{vehicle name: its sim time, s} of the vehicles that are neither paused nor faulted."""

    def clock_stamp(self):
        """The clock's time now, as the stamp /clock and the outputs carry."""

    def publish_outputs(self, clocks_before=()):
        """Every vehicle's outputs, then /clock at ``clocks_before`` (earlier stamps not yet sent) and now."""

    def publish_clock(self, stamp=None):
        """/clock at ``stamp`` (default: now)."""

    def faults(self) -> list:
        """'name: fault' of each faulted vehicle."""

    def warn(self, key: str, text: str):
        """A throttled warning."""


@dataclass
@defaults_from(STEPPING_PARAMS)
class SteppingConfig:
    """The parameters that choose the policy and its pace: defaults, units and meanings in sim/params.py."""
    publish_rate_hz: float
    clock_rate_hz: float
    real_time_factor: float
    lockstep: bool
    lockstep_steps: int
    controller_lockstep: bool
    controller_timeout_s: float


class Stepper:
    """The clock, in physics steps of ``dt_s``, and the policy that moves it (see the module's docstring)."""

    def __init__(self, dt_s: float, config: SteppingConfig, fleet: Fleet, clock: Callable[[], float]):
        self.dt_s = dt_s
        self.config = config
        self.fleet = fleet
        self.clock = clock
        self.steps = 0
        self.pacer = Pacer(dt_s, config.real_time_factor, clock)
        self.shortfall = Shortfall()
        self.controller_timeouts = 0
        self.paused = False               # the whole sim held (SetSimulationState PAUSED): only stepping moves it
        self.awaiting = {}                # controller lock-step: vehicle -> the frame time whose command is awaited
        self._awaiting_since = 0.0
        self._held_published_s = -math.inf

    @property
    def t_s(self) -> float:
        return self.steps * self.dt_s

    @property
    def in_controller_lockstep(self) -> bool:
        return self.config.controller_lockstep and not self.config.lockstep

    @property
    def held(self) -> bool:
        """Time moves only when stepped: the sim paused, or in lock-step with the step service."""
        return self.paused or self.config.lockstep

    def pace(self) -> tuple:
        """(achieved real-time factor, the set one, whether it falls short) over the last rate window, once a
        window (/diagnostics): only a free run has a pace to keep (paused, stepped, lock-stepped ones do not)."""
        free = not (self.held or self.in_controller_lockstep or self.fleet.stopped())
        wanted = self.config.real_time_factor if free else 0.0
        achieved = self.pacer.meter.rate_hz * self.dt_s
        return achieved, wanted, self.shortfall.update(achieved, wanted)

    # --- settings ----------------------------------------------------------------------------------------------
    def tick_period_s(self) -> float:
        """How often the node's wall-clock timer should call ``tick``."""
        period = self.pacer.tick_period_s()
        if self.in_controller_lockstep:
            # the round trip sets the pace (command_arrived): the timer only starts, re-sends and times out, so it
            # need not wake the node more often than half the time-out (nor less often than MAX_TICK_S)
            period = max(period, min(MAX_TICK_S, 0.5 * self.config.controller_timeout_s))
        return period

    def set(self, **changes):
        """Change settings (SteppingConfig's fields) while running; the pace is anchored anew where it matters."""
        for name, value in changes.items():
            if not hasattr(self.config, name):
                raise AttributeError(f"no stepping setting {name}")
            setattr(self.config, name, value)
        if "real_time_factor" in changes:
            self.pacer.set_real_time_factor(changes["real_time_factor"], self.steps)
        if "controller_lockstep" in changes:
            self.awaiting.clear()
        if {"lockstep", "controller_lockstep"} & set(changes):
            self.anchor()

    def anchor(self):
        """Tie sim time to the wall clock now (after a pause, a reset, a change of pace)."""
        self.pacer.anchor(self.steps)

    def reset(self, clock_to_zero: bool):
        """After a reset: one vehicle alone takes the clock back to 0 with it (a fleet's clock runs on)."""
        if clock_to_zero:
            self.steps = 0
        self.anchor()

    # --- instants ----------------------------------------------------------------------------------------------
    def steps_per_publish(self) -> int:
        return max(1, int(round(1.0 / (self.config.publish_rate_hz * self.dt_s))))

    def steps_per_clock(self) -> int:
        return max(1, int(round(1.0 / (min(self.config.clock_rate_hz, 1.0 / self.dt_s) * self.dt_s))))

    def _step(self, n) -> int:
        done = self.fleet.step(n)
        self.steps += done
        return done

    # --- the wall-clock timer ------------------------------------------------------------------------------------
    def tick(self):
        """From the node's timer: move the clock as the policy says."""
        if self.in_controller_lockstep and not self.paused and not self.fleet.stopped():
            self._controller_tick()
        elif self.held or self.fleet.stopped():
            self.anchor()
            if not self.config.lockstep:
                self._publish_held()
        else:
            self.pacer.tick(self.steps, self._advance, self.steps_per_publish())

    def _publish_held(self):
        """Paused or faulted, the state does not move, but it is still published at the publishing rate (of wall
        time, sim time standing still), so subscribers see a live simulator holding its state, not silence."""
        now = self.clock()
        if now - self._held_published_s >= 1.0 / self.config.publish_rate_hz:
            self._held_published_s = now
            self.fleet.publish_outputs()

    def _advance(self, n) -> int:
        """Step up to n, never past the next publishing or /clock instant, and publish what is due there."""
        per, per_clock = self.steps_per_publish(), self.steps_per_clock()
        done = self._step(min(n, per - self.steps % per, per_clock - self.steps % per_clock))
        if done and self.steps % per == 0:
            self.fleet.publish_outputs()
        elif done and self.steps % per_clock == 0:
            self.fleet.publish_clock()
        return done

    # --- the controller lock-step -------------------------------------------------------------------------------
    def _controller_frame(self):
        """Advance one publishing period and publish the frame; then wait for each vehicle's command stamped at or
        after it."""
        per, per_clock = self.steps_per_publish(), self.steps_per_clock()
        target = self.steps + (per - self.steps % per)
        passed = []                                 # the /clock instants the frame steps through
        while self.steps < target:
            if not self._step(min(target - self.steps, per_clock - self.steps % per_clock)):
                break
            if self.steps < target and self.steps % per_clock == 0:
                passed.append(self.fleet.clock_stamp())
        # the outputs first, then those instants' /clock and the frame's: the controller has its odometry at once
        # and takes its /clock while the sim waits (the clock still never goes back)
        self.fleet.publish_outputs(passed)
        self.awaiting = dict(self.fleet.moving())
        self._awaiting_since = self.clock()

    def _still_awaited(self) -> list:
        moving = self.fleet.moving()
        return [name for name in self.awaiting if name in moving]

    def _controller_tick(self):
        """Start, re-send the awaited frame now and then (a controller that joins late sees it), or give up
        waiting after controller_timeout_s (counted)."""
        now = self.clock()
        if self.steps == 0 and not self.awaiting:
            self.awaiting = {name: 0.0 for name in self.fleet.moving()}      # the first frame
            self._awaiting_since = now
            self.fleet.publish_outputs()
            return
        awaited = self._still_awaited()
        if awaited:
            if now - self._awaiting_since < self.config.controller_timeout_s:
                if now - self._held_published_s >= CONTROLLER_RESEND_S:
                    self._held_published_s = now
                    self.fleet.publish_outputs()         # the same frame again: same stamp, same state
                return
            self.controller_timeouts += 1
            self.fleet.warn("controller", f"no command for {awaited} within controller_timeout_s "
                                          f"({self.controller_timeouts} so far): going on with the last ones")
        self._controller_frame()

    def command_arrived(self, name: str, stamp_s: float):
        """A vehicle's command, stamped ``stamp_s``: once every awaited vehicle has one, the next frame at once
        (the round trip sets the pace)."""
        frame_s = self.awaiting.get(name)
        if frame_s is not None and stamp_s >= frame_s - 1e-9:
            del self.awaiting[name]
            if (self.in_controller_lockstep and not self.paused and not self.fleet.stopped()
                    and not self._still_awaited()):
                self._controller_frame()

    # --- the step service ---------------------------------------------------------------------------------------
    def step_service(self) -> tuple:
        """(success, message) of one call of the step service: lockstep_steps physics steps, /clock at each, the
        outputs at the end."""
        n = self.config.lockstep_steps
        if not self.config.lockstep:
            return False, "not in lock-step mode (set parameter lockstep:=true)"
        if self.fleet.stopped():
            self.fleet.publish_outputs()              # the held state, flagged, for a controller waiting on it
            faults = self.fleet.faults()
            return False, (f"model fault, reset first: {'; '.join(faults)}" if faults else "paused")
        done = 0
        for _ in range(n):
            if not self._step(1):
                break
            done += 1
            if done < n:
                self.fleet.publish_clock()
        self.fleet.publish_outputs()
        faults = self.fleet.faults()
        if done == n and not faults:
            return True, f"stepped {done} to t = {self.t_s:.6f} s"
        return False, f"stepped {done} of {n}: {'; '.join(faults) or 'paused'}"

    # --- the standard StepSimulation --------------------------------------------------------------------------
    def step_simulation(self, n: int) -> tuple:
        """(steps done, why fewer: '' when all n) of n physics steps while held: the outputs at each publishing
        instant they pass and at the end, /clock at each clock instant (as a free run publishes them)."""
        done = 0
        while done < n:
            d = self._advance(n - done)
            if not d:
                break
            done += d
        if not done or self.steps % self.steps_per_publish():
            self.fleet.publish_outputs()
        self.anchor()
        if done == n:
            return done, ""
        return done, "; ".join(self.fleet.faults()) or "every vehicle is paused (sim/pause)"
