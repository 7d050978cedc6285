"""The three stepping policies on a fake clock and a fake fleet (aerostat_ros.sim.stepping): when the clock moves,
what is published at which instant, the controller lock-step's wait, re-send and time-out."""

import pytest

from aerostat_ros.sim.stepping import CONTROLLER_RESEND_S, SteppingConfig, Stepper
from test_pacing import FakeClock

DT = 0.005           # 200 Hz physics


class FakeFleet:
    """Vehicles that step when not stopped; a log of what was published, at which clock step."""

    def __init__(self, names=("a",)):
        self.steps = {n: 0 for n in names}
        self.stopped_names = set()
        self.faulted = {}
        self.log = []
        self.warnings = []

    def step(self, n):
        moving = [k for k in self.steps if k not in self.stopped_names and k not in self.faulted]
        for k in moving:
            self.steps[k] += n
        return n if moving else 0

    def stopped(self):
        return all(k in self.stopped_names or k in self.faulted for k in self.steps)

    def moving(self):
        return {k: s * DT for k, s in self.steps.items() if k not in self.stopped_names and k not in self.faulted}

    def clock_stamp(self):
        return max(self.steps.values())

    def publish_outputs(self, clocks_before=()):
        self.log.append(("outputs", self.clock_stamp(), tuple(clocks_before)))

    def publish_clock(self, stamp=None):
        self.log.append(("clock", self.clock_stamp() if stamp is None else stamp))

    def faults(self):
        return [f"{k}: {v}" for k, v in self.faulted.items()]

    def warn(self, key, text):
        self.warnings.append(text)

    def outputs_at(self):
        return [e[1] for e in self.log if e[0] == "outputs"]


def make(**config):
    clock, fleet = FakeClock(), FakeFleet(config.pop("names", ("a",)))
    return Stepper(DT, SteppingConfig(**config), fleet, clock), fleet, clock


def test_free_run_at_real_time_publishes_every_publishing_instant_and_clocks_between():
    s, fleet, clock = make(publish_rate_hz=50.0, clock_rate_hz=100.0)
    clock.t += 0.1 + 1e-9
    s.tick()
    assert s.steps == 20                                  # 0.1 s of wall time at factor 1: 20 steps of 5 ms
    assert fleet.outputs_at() == [4, 8, 12, 16, 20]       # every 20 ms of sim time
    assert [e[1] for e in fleet.log if e[0] == "clock"] == [2, 6, 10, 14, 18]     # /clock at 100 Hz between
    clock.t += 0.1
    s.set(real_time_factor=2.0)                           # anchored now: nothing owed from before
    s.tick()
    assert s.steps == 20
    clock.t += 0.05 + 1e-9
    s.tick()
    assert s.steps == 40                                  # 0.05 s of wall time at 2x: 0.1 s of sim time


def test_paused_or_faulted_the_clock_stands_and_the_held_state_goes_out_at_the_publishing_rate():
    s, fleet, clock = make(publish_rate_hz=4.0)
    fleet.stopped_names.add("a")
    for _ in range(10):
        clock.t += 0.125                                  # (binary fractions: no rounding in the comparisons)
        s.tick()
    assert s.steps == 0 and len(fleet.outputs_at()) == 5        # 1.25 s of wall time at 4 Hz
    fleet.stopped_names.clear()
    clock.t += 0.01
    s.tick()
    assert s.steps <= 2                                   # anchored while held: no catching up on the pause


def test_the_step_service_steps_only_when_asked_and_says_why_it_cannot():
    s, fleet, clock = make(lockstep=True, lockstep_steps=3)
    clock.t += 1.0
    s.tick()
    assert s.steps == 0                                   # the timer does not move a lock-stepped clock
    ok, text = s.step_service()
    assert ok and s.steps == 3 and "t = 0.015000 s" in text
    assert [e[0] for e in fleet.log] == ["clock", "clock", "outputs"]
    fleet.faulted["a"] = "SlackCable"
    ok, text = s.step_service()
    assert not ok and "SlackCable" in text and s.steps == 3
    s.set(lockstep=False)
    assert s.step_service() == (False, "not in lock-step mode (set parameter lockstep:=true)")


def test_the_controller_lockstep_waits_for_every_vehicle_then_goes_on_at_once():
    s, fleet, clock = make(names=("a", "b"), publish_rate_hz=50.0, clock_rate_hz=100.0, controller_lockstep=True)
    s.tick()                                              # the first frame, at 0
    assert fleet.outputs_at() == [0] and s.steps == 0
    s.command_arrived("a", 0.0)
    assert s.steps == 0                                   # b has not answered
    s.command_arrived("b", -1.0)                          # stamped before the frame: not an answer
    assert s.steps == 0
    s.command_arrived("b", 0.0)
    assert s.steps == 4 and fleet.log[-1] == ("outputs", 4, (2,))      # the frame, with the /clock it passed
    for name in ("a", "b"):
        s.command_arrived(name, 4 * DT)
    assert s.steps == 8


def test_the_controller_lockstep_resends_the_frame_then_times_out_counted():
    s, fleet, clock = make(controller_lockstep=True, controller_timeout_s=1.0)
    s.tick()
    n = len(fleet.outputs_at())
    clock.t += CONTROLLER_RESEND_S + 0.01
    s.tick()
    assert len(fleet.outputs_at()) == n + 1 and fleet.outputs_at()[-1] == 0 and s.steps == 0   # the same frame
    clock.t += 1.0
    s.tick()
    assert s.controller_timeouts == 1 and s.steps == 4 and fleet.warnings      # gone on without it
    s.set(controller_lockstep=False)
    assert not s.awaiting


@pytest.mark.parametrize("publish_hz, clock_hz, per, per_clock", [(50.0, 100.0, 4, 2), (200.0, 5000.0, 1, 1),
                                                                   (0.5, 1.0, 400, 200)])
def test_instants_follow_the_rates_and_the_clock_never_outruns_the_physics(publish_hz, clock_hz, per, per_clock):
    s, _, _ = make(publish_rate_hz=publish_hz, clock_rate_hz=clock_hz)
    assert (s.steps_per_publish(), s.steps_per_clock()) == (per, per_clock)
    assert s.tick_period_s() > 0
    with pytest.raises(AttributeError):
        s.set(no_such=1)
