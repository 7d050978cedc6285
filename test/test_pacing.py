"""Real-time pacing of the sim (aerostat_ros.sim.pacing) on a fake clock: steps due, as fast as possible,
overruns, the timer period and the rate meter.  No ROS, no sleeping."""

import pytest

from aerostat_ros.sim.pacing import (AS_FAST_BUDGET_S, AS_FAST_TICK_S, MAX_BURST_S, MAX_TICK_S, Pacer, RateMeter)

DT = 1.0 / 200.0


class FakeClock:
    def __init__(self):
        self.t = 1000.0

    def __call__(self):
        return self.t


class Stepper:
    """advance(n) for the pacer: counts steps, and lets each step cost ``cost_s`` of fake wall time."""

    def __init__(self, clock, cost_s=0.0, limit=None, per_call=4):
        self.clock, self.cost_s, self.limit, self.per_call = clock, cost_s, limit, per_call
        self.steps = 0
        self.calls = []

    def __call__(self, n):
        n = min(n, self.per_call)                  # as the node: never past the next publishing instant
        if self.limit is not None:
            n = min(n, self.limit - self.steps)
        self.calls.append(n)
        self.steps += n
        self.clock.t += n * self.cost_s
        return n


@pytest.mark.parametrize("rtf", [0.5, 1.0, 10.0])
def test_sim_time_follows_the_wall_clock_at_the_factor(rtf):
    clock = FakeClock()
    pacer = Pacer(DT, rtf, clock)
    stepper = Stepper(clock)
    for _ in range(100):
        clock.t += 0.01
        pacer.tick(stepper.steps, stepper, 10)
    assert abs(stepper.steps - 100 * 0.01 * rtf / DT) <= 1
    assert pacer.overruns == 0


def test_no_steps_before_they_are_due_and_the_anchor_forgets_the_past():
    clock = FakeClock()
    pacer = Pacer(DT, 1.0, clock)
    stepper = Stepper(clock)
    assert pacer.tick(0, stepper, 10) == 0 and stepper.calls == []
    clock.t += 10.0                              # a pause of 10 s ...
    pacer.anchor(stepper.steps)                  # ... re-anchored by the node: nothing to catch up
    clock.t += 1.5 * DT
    assert pacer.tick(stepper.steps, stepper, 10) == 1


def test_a_slow_step_is_an_overrun_and_sim_time_slips():
    clock = FakeClock()
    pacer = Pacer(DT, 1.0, clock)
    stepper = Stepper(clock, cost_s=0.05)        # each step costs 10 steps of wall time: cannot keep up
    clock.t += 1.0
    done = pacer.tick(0, stepper, 10)
    assert pacer.overruns == 1
    assert 0 < done <= stepper.per_call * (int(MAX_BURST_S / (stepper.per_call * 0.05)) + 1)   # not the 200 due
    clock.t += DT                                # after an overrun it does not try to catch the lost second up
    assert pacer.steps_due(stepper.steps) <= 2


def test_as_fast_as_possible_steps_in_chunks_within_the_budget():
    clock = FakeClock()
    pacer = Pacer(DT, 0.0, clock)
    stepper = Stepper(clock, cost_s=1e-4)
    stepper.per_call = 10
    done = pacer.tick(0, stepper, 10)
    assert all(n == 10 for n in stepper.calls)
    assert done == pytest.approx(AS_FAST_BUDGET_S / 1e-4, abs=10)
    assert pacer.tick_period_s() == AS_FAST_TICK_S


def test_as_fast_as_possible_stops_when_the_engine_cannot_go_on():
    clock = FakeClock()
    pacer = Pacer(DT, 0.0, clock)
    stepper = Stepper(clock, cost_s=1e-4, limit=25, per_call=10)     # paused or faulted after 25 steps
    assert pacer.tick(0, stepper, 10) == 25
    assert stepper.calls[-1] == 0


@pytest.mark.parametrize("rtf, period", [(1.0, DT), (0.1, MAX_TICK_S), (100.0, DT / 100.0)])
def test_timer_period(rtf, period):
    assert Pacer(DT, rtf, FakeClock()).tick_period_s() == pytest.approx(period)


def test_changing_the_factor_re_anchors():
    clock = FakeClock()
    pacer = Pacer(DT, 1.0, clock)
    clock.t += 1.0
    pacer.set_real_time_factor(10.0, 0)
    assert pacer.steps_due(0) == 0
    clock.t += 0.1
    assert abs(pacer.steps_due(0) - 0.1 * 10.0 / DT) <= 1


def test_rate_meter_reports_over_its_window():
    clock = FakeClock()
    meter = RateMeter(clock)
    for _ in range(10):
        clock.t += 0.1
        meter.count(20)
    assert meter.rate_hz == pytest.approx(200.0)


@pytest.mark.parametrize("dt", [0.0, -1.0, float("nan"), float("inf")])
def test_bad_steps_are_refused(dt):
    with pytest.raises(ValueError):
        Pacer(dt, 1.0, FakeClock())


def test_a_pace_falls_short_after_two_slow_windows_and_recovers_near_the_set_one():
    from aerostat_ros.sim.pacing import Shortfall

    s = Shortfall()
    assert not s.update(4.0, 5.0)                 # one slow window (a VM stall) is not falling behind
    assert s.update(4.4, 5.0)                     # two in a row are
    assert s.update(4.6, 5.0)                     # 0.92 of the set pace: not yet back
    assert not s.update(4.9, 5.0)                 # 0.98: back
    assert not s.update(0.0, 0.0)                 # as fast as possible (or held): no pace to keep
    assert not s.update(1.0, 5.0) and s.update(1.0, 5.0)
    assert not s.update(0.0, 0.0)                 # held, and the count starts again
    assert not s.update(1.0, 5.0)
