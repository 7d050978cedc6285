"""The ROS-free simulation engine: its chunked fast path is exact, the watchdog fires on time, faults hold."""

import math

import numpy as np
import pytest

from aerostat_ros.model.actuators import ThrusterActuators
from aerostat_ros.model.dynamics import Model
from aerostat_ros.model.params import preset
from aerostat_ros.model.wind import MAX_WIND_MPS
from aerostat_ros.model.state import make_state
from aerostat_ros.sim.engine import CommandRejected, SimEngine

NAMES = ["thruster_1", "thruster_2", "thruster_3", "thruster_4"]


FORWARD = ([0.0, -1.0, 0.0, 1.0], [0.0, 30.0, 0.0, 30.0])     # (tilt rad, thrust N) of T1..T4


def test_engine_equals_the_library_step_by_step_while_the_command_is_fresh():
    params = preset("demo_15m")
    eng = SimEngine(params, 200.0, command_timeout_s=10.0, initial_state=make_state(u=1.0), start_armed=True)
    eng.command(NAMES, *FORWARD)
    eng.step(400)
    model, act, x = Model(params), ThrusterActuators(params), make_state(u=1.0)
    for _ in range(400):
        act.step(np.array(FORWARD[1]), np.array(FORWARD[0]), eng.dt)
        x = model.step(x, act.wrench(), eng.dt)
    assert np.array_equal(eng.x, x)


def test_chunked_steps_equal_single_steps_through_a_watchdog_expiry():
    """The fast path (one kernel call for many steps once the actuators settle) is exact."""
    params = preset("demo_15m")
    chunked, single = (SimEngine(params, 200.0, command_timeout_s=0.5, initial_state=make_state(u=1.0),
                                 start_armed=True)
                       for _ in range(2))
    for eng in (chunked, single):
        eng.command(NAMES, *FORWARD)
    chunked.step(400)
    for _ in range(400):
        single.step(1)
    assert np.array_equal(chunked.x, single.x) and chunked.t_s == single.t_s == pytest.approx(2.0)


def test_moving_actuators_chunked_in_turbulence_with_sensors_equal_single_steps():
    """The actuators' compiled chunk (commands changing, the watchdog firing between them, turbulence, the sensors'
    samples ending chunks) is the step-by-step path, bit for bit."""
    from aerostat_ros.model.wind import WindConfig
    from aerostat_ros.sensors.suite import SensorConfig, SensorSuite

    params = preset("demo_15m")
    engines = []
    for _ in range(2):
        e = SimEngine(params, 200.0, command_timeout_s=0.37, start_armed=True,
                      wind=WindConfig(mean_ned_mps=(0.0, -1.5, 0.0), turbulence="moderate", seed=3))
        e.attach_sensors(SensorSuite(SensorConfig(), params.altitude_m, params.gravity_mps2))
        engines.append(e)
    chunked, single = engines
    readings = [0, 0]
    for k in range(120):
        for j, e in enumerate(engines):
            if k % 7 != 3:                                    # a gap: the watchdog fires
                e.command(NAMES, [0.2 * math.sin(k), -0.3, 0.1, 0.5 * math.cos(k)],
                          (30.0 + 20.0 * np.sin(0.3 * k + np.arange(4))).tolist())
            if e is chunked:
                e.step(23)
            else:
                for _ in range(23):
                    e.step(1)
            readings[j] += len(e.sensors.take_ready(e.t_s))
    assert np.array_equal(chunked.x, single.x)
    assert np.array_equal(chunked.actuators.thrust_n, single.actuators.thrust_n)
    assert np.array_equal(chunked.wrench, single.wrench)
    assert readings[0] == readings[1] > 1000


def test_the_watchdog_fires_once_the_timeout_has_passed_and_the_thrust_dies():
    eng = SimEngine(preset("demo_15m"), 200.0, command_timeout_s=0.5, start_armed=True)
    eng.command(NAMES, *FORWARD)
    fresh_until = None
    while not eng.command_stale:
        fresh_until = eng.t_s
        eng.step(1)
    assert fresh_until == pytest.approx(0.5) and eng.t_s == pytest.approx(0.505)
    eng.step(400)
    assert np.all(eng.actuators.thrust_n < 1e-3 * max(FORWARD[1]))
    assert np.array_equal(eng.actuators.tilt_rad, np.array(FORWARD[0]))     # tilt held
    eng.command(NAMES, *FORWARD)                                            # a new command revives it
    assert not eng.command_stale


def test_rejected_command_keeps_the_last_good_one():
    eng = SimEngine(preset("demo_15m"))
    eng.command(NAMES, [0.1] * 4, [1.0] * 4)
    with pytest.raises(CommandRejected, match="thruster_3"):
        eng.command(NAMES, [0.1] * 4, [1.0, 1.0, math.inf, 1.0])
    assert np.all(eng.thrust_cmd_n == 1.0) and eng.counters.commands_rejected == 1


def test_fault_holds_the_last_good_state_and_reset_clears_it():
    eng = SimEngine(preset("demo_15m").replace(thrust_max_n=1e5, tilt_rate_limit_radps=1e3,
                                               thrust_time_constant_s=0.0), command_timeout_s=100.0, start_armed=True)
    eng.command(NAMES, [math.pi] * 4, [1e5] * 4)
    done = eng.step(100)
    assert eng.fault is not None and done < 100 and np.all(np.isfinite(eng.x))
    assert eng.t_s == pytest.approx(done * eng.dt)
    from aerostat_ros.model.state import TAU_Z
    from aerostat_ros.model.thrusters import wrench_from_thrusters      # the wrench the actuators held then
    a = eng.actuators
    assert np.array_equal(eng.wrench, wrench_from_thrusters(a.thrust_n, a.tilt_rad, a.arm_m))
    assert eng.wrench[TAU_Z] > 1e5
    assert eng.step(10) == 0
    eng.reset()
    assert eng.fault is None and eng.t_s == 0.0 and np.all(eng.x == 0.0)


def test_tilts_turn_the_short_way_round_across_pi():
    params = preset("demo_15m")
    act = ThrusterActuators(params)
    act.tilt_rad = np.array([3.10, -3.10, 0.0, 1.0])
    cmd = np.array([-3.10, 3.10, 0.0, 1.0])            # 0.083 rad away across +-pi, not 6.2 rad
    dt = 0.01
    steps = 0
    while not act.settled(np.zeros(4), cmd):
        act.step(np.zeros(4), cmd, dt)
        assert np.all(np.abs(act.tilt_rad) <= np.pi)
        assert np.all(np.abs(act.tilt_rate_radps) <= params.tilt_rate_limit_radps + 1e-12)
        steps += 1
        assert steps < 100
    assert steps == math.ceil((2 * np.pi - 6.2) / (params.tilt_rate_limit_radps * dt))
    assert act.tilt_rate_radps[0] > 0 > act.tilt_rate_radps[1]       # T1 turned up through +pi, T2 down


def test_the_engine_starts_disarmed_and_a_disarmed_engine_gives_no_thrust():
    eng = SimEngine(preset("demo_15m"), 200.0, command_timeout_s=10.0)
    assert not eng.armed
    eng.command(NAMES, *FORWARD)
    eng.step(100)
    assert np.all(eng.actuators.thrust_n == 0.0) and np.all(eng.x == 0.0)
    eng.armed = True
    eng.step(100)
    assert eng.actuators.thrust_n[1] > 0.0
    eng.reset()
    assert not eng.armed                          # reset goes back to the start's disarmed state


def test_a_faulted_model_is_not_armed_until_reset_and_disarming_is_always_taken():
    """One rule with the MAVLink vehicle's pre-arm check: no arming while the model is faulted."""
    eng = SimEngine(preset("demo_15m").replace(thrust_max_n=1e5, tilt_rate_limit_radps=1e3,
                                               thrust_time_constant_s=0.0), command_timeout_s=100.0, start_armed=False)
    assert eng.arm(True) == "" and eng.armed
    eng.command(NAMES, [math.pi] * 4, [1e5] * 4)
    eng.step(100)
    assert eng.fault is not None
    assert eng.arm(False) == "" and not eng.armed
    refusal = eng.arm(True)
    assert "model fault, reset first" in refusal and not eng.armed
    eng.reset()
    assert eng.arm(True) == "" and eng.armed


def _flown_on_inputs(inputs, seconds, rate=None, every_s=0.1):
    """An engine at rest fed wind inputs (a function of sim time, NED) every ``every_s``; (engine, winds)."""
    import aerostat_ros.sim.engine as engine_module

    saved = engine_module.WIND_INPUT_MAX_RATE_MPS2
    if rate is not None:
        engine_module.WIND_INPUT_MAX_RATE_MPS2 = rate
    try:
        e = SimEngine(preset("demo_15m"), 200.0, command_timeout_s=1e9, wind_input_timeout_s=1.0)
        winds = []
        while e.t_s < seconds and e.fault is None:
            e.wind_input(inputs(e.t_s))
            e.step(int(round(every_s * 200)))
            winds.append(e.wind_ned_mps.copy())
        return e, np.array(winds)
    finally:
        engine_module.WIND_INPUT_MAX_RATE_MPS2 = saved


def test_an_external_wind_follows_its_input_at_the_bounded_rate():
    from aerostat_ros.sim.engine import WIND_INPUT_MAX_RATE_MPS2 as RATE

    e, winds = _flown_on_inputs(lambda t: [10.0, 0.0, 0.0], 150.0)
    assert np.all(np.linalg.norm(np.diff(winds, axis=0), axis=1) <= RATE * 0.1 + 1e-12)
    assert winds[9, 0] == pytest.approx(RATE * 1.0, abs=1e-9)               # 1 s in: RATE m/s of the 10
    np.testing.assert_allclose(winds[-1], [10.0, 0.0, 0.0])                  # there after 10 / RATE s


@pytest.mark.parametrize("inputs, seconds", [
    (lambda t: [MAX_WIND_MPS, 0.0, 0.0], 1050.0),                             # the largest input there is
    (lambda t: [0.0, 0.0, MAX_WIND_MPS if t % 1.8 < 0.9 else -MAX_WIND_MPS], 300.0),   # bang-bang at the swing
    (lambda t: [MAX_WIND_MPS if t % 200.0 < 100.0 else -MAX_WIND_MPS, 0.0, 0.0], 800.0),
    (lambda t: [MAX_WIND_MPS if int(t) % 2 else -MAX_WIND_MPS, 0.0, 0.0], 200.0),       # the attack's +-99
])
def test_no_wind_input_within_the_range_faults_the_model(inputs, seconds):
    e, _ = _flown_on_inputs(inputs, seconds)
    assert e.fault is None and e.t_s >= seconds - 1e-9


def test_an_input_followed_faster_than_the_bound_faults_the_model():
    """The failing case: the attack's +-100 m/s switched each second, followed at 1 m/s^2, lays the sling flat."""
    e, _ = _flown_on_inputs(lambda t: [MAX_WIND_MPS if int(t) % 2 else -MAX_WIND_MPS, 0.0, 0.0], 200.0, rate=1.0)
    assert e.fault is not None
