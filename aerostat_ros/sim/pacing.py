"""Real-time pacing of the simulation, without ROS: how many physics steps are due on a wall-clock tick, when to
give up catching up, and the achieved step rate.  The sim node calls it from a wall-clock timer; tests drive it
with a fake clock.
"""

from __future__ import annotations

import math
import time
from typing import Callable

AS_FAST_TICK_S = 0.002      # timer period when real_time_factor = 0 (as fast as possible)
AS_FAST_BUDGET_S = 0.01     # wall time one such tick spends stepping before it lets the executor run
MAX_TICK_S = 0.02           # the longest timer period at any real-time factor (keeps services responsive)
MAX_BURST_S = 0.1           # the most wall time one tick spends catching up before it counts an overrun
RATE_WINDOW_S = 1.0         # the achieved step rate is measured over windows this long


class Pacer:
    """Steps due at ``real_time_factor`` sim seconds per wall second (0 = as fast as possible).

    ``anchor(steps)`` ties sim time to the wall clock now (after a pause, a reset, a factor change or an
    overrun); ``tick(steps, advance, chunk)`` then steps until sim time has caught up with the wall clock,
    through ``advance(n) -> steps done`` (0 means it cannot go on: paused, faulted).
    """

    def __init__(self, dt_s: float, real_time_factor: float, clock: Callable[[], float] = time.monotonic):
        if not (dt_s > 0 and math.isfinite(dt_s)):
            raise ValueError(f"dt_s must be positive and finite, got {dt_s}")
        self.dt_s = dt_s
        self.clock = clock
        self.real_time_factor = real_time_factor
        self.overruns = 0
        self.meter = RateMeter(clock)
        self.anchor(0)

    @property
    def as_fast_as_possible(self) -> bool:
        return self.real_time_factor == 0

    def tick_period_s(self) -> float:
        """The wall-clock timer period that keeps the pace at this factor."""
        if self.as_fast_as_possible:
            return AS_FAST_TICK_S
        return min(self.dt_s / self.real_time_factor, MAX_TICK_S)

    def set_real_time_factor(self, real_time_factor: float, steps: int):
        self.real_time_factor = real_time_factor
        self.anchor(steps)

    def anchor(self, steps: int):
        self._wall_ref = self.clock()
        self._steps_ref = steps

    def steps_due(self, steps: int) -> int:
        """Steps to take now for sim time to match the wall clock (real-time pacing)."""
        elapsed = self.clock() - self._wall_ref
        return self._steps_ref + int(elapsed * self.real_time_factor / self.dt_s) - steps

    def tick(self, steps: int, advance: Callable[[int], int], chunk: int) -> int:
        """Step as the pace asks; ``chunk`` is the request size when running as fast as possible.  Returns the
        steps done."""
        start = self.clock()
        total = 0
        if self.as_fast_as_possible:
            while self.clock() < start + AS_FAST_BUDGET_S:
                done = advance(chunk)
                total += done
                if not done:
                    break
        else:
            todo = self.steps_due(steps)
            while todo > 0:
                if self.clock() - start > MAX_BURST_S:
                    self.overruns += 1
                    self.anchor(steps + total)      # give up catching up: sim time slips behind wall time
                    break
                done = advance(todo)
                total += done
                if not done:
                    break
                todo -= done
        self.meter.count(total)
        return total


class RateMeter:
    """Steps per wall second, over windows of RATE_WINDOW_S."""

    def __init__(self, clock: Callable[[], float] = time.monotonic):
        self.clock = clock
        self.rate_hz = 0.0
        self._start = clock()
        self._count = 0

    def count(self, steps: int):
        self._count += steps
        now = self.clock()
        if now - self._start >= RATE_WINDOW_S:
            self.rate_hz = self._count / (now - self._start)
            self._start, self._count = now, 0


SHORT_FRACTION = 0.9         # the achieved real-time factor below this fraction of the set one falls short,
SHORT_WINDOWS = 2            # for this many rate windows in a row (one VM stall is not a machine too slow),
RECOVERED_FRACTION = 0.95    # and keeps pace again from this fraction on


class Shortfall:
    """Whether the sim keeps the pace it is set to: ``update(achieved, wanted)`` once a rate window (the real-time
    factors), True while it falls short."""

    def __init__(self):
        self.short = False
        self._windows = 0

    def update(self, achieved: float, wanted: float) -> bool:
        if not wanted > 0.0:                     # as fast as possible, or not running free: no pace to keep
            self.short, self._windows = False, 0
            return False
        if achieved < SHORT_FRACTION * wanted:
            self._windows += 1
            self.short = self.short or self._windows >= SHORT_WINDOWS
        else:
            self._windows = 0
            if achieved >= RECOVERED_FRACTION * wanted:
                self.short = False
        return self.short
