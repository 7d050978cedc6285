"""The fuzz harness, ROS-free part: every input surface of the libraries the nodes are thin adapters over, fed
hypothesis-generated input.  For each: nothing raises but the documented refusal, every output is finite and
within its limits, and the counters add up.  Seeded with the defects found by hand (the `example`s).
`make test` runs a bounded number of examples (derandomized, the same every run); `make fuzz` ten times more."""

import math

import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from aerostat_ros.mavlink import mavlink2 as mav
from aerostat_ros.mavlink.links import Links
from aerostat_ros.mavlink.telemetry import TelemetryRejected
from aerostat_ros.mavlink.param_protocol import ParameterStore
from aerostat_ros.mavlink.vehicle import Actions, Vehicle, VehicleConfig
from aerostat_ros.model.allocation import ConstrainedAllocator, PseudoInverseAllocator
from aerostat_ros.model.params import ParameterError, from_mapping, preset
from aerostat_ros.model.state import WRENCH_SIZE
from aerostat_ros.model.thrusters import THRUSTER_COUNT
from aerostat_ros.sim.engine import CommandRejected, SimEngine
from fuzz_strategies import (TROUBLE, fuzz_settings, mavlink_messages, mission_uploads, numbers, odd_sizes,
                             wrenches)

PARAMS = preset("demo_15m")
JOINTS = ["thruster_1", "thruster_2", "thruster_3", "thruster_4"]


class Clock:
    t = 1000.0

    def __call__(self):
        return self.t


class Store(ParameterStore):
    """Two parameters with ranges, refusing what is outside (as the bridge's store does)."""

    values = {"SIM_RTF": 1.0, "MAN_Z_CENTER": 500.0}
    ranges = {"SIM_RTF": (0.0, 1e4), "MAN_Z_CENTER": (0.0, 500.0)}

    def ids(self):
        return list(self.values)

    def get(self, pid):
        return self.values[pid], mav.MAV_PARAM_TYPE_REAL32

    def set(self, pid, value, done):
        low, high = self.ranges[pid]
        if math.isfinite(value) and low <= value <= high:
            self.values[pid] = value
            done(True, "")
        else:
            done(False, f"{low:g}..{high:g}, got {value}")


class Quiet(Actions):
    def arm(self, armed, done):
        done(mav.MAV_RESULT_ACCEPTED, "")

    def reset_simulation(self, done):
        done(mav.MAV_RESULT_ACCEPTED, "")

    def manual_wrench(self, wrench_frd):
        assert np.all(np.isfinite(wrench_frd)), wrench_frd


def fresh_vehicle():
    v = Vehicle(VehicleConfig(state_source="truth"), Quiet(), Store(), clock=Clock())
    v.intake.take_pose(1.0, [0.0, 0.0, -10.0], [1.0, 0, 0, 0], [0.5, 0, 0], [0.5, 0, 0], [0, 0, 0])
    return v


PACKER = mav.MAVLink(None, 1, 1)
GCS = mav.MAVLink(None, 255, 190)


def packs(msg):
    """A message packs; None is a conditional stream with nothing to say (no target, no fence)."""
    if msg is not None:
        msg.pack(PACKER)
    return msg


def assert_guidance_sane(v):
    """Whatever came in, what the controller is told to fly is finite and within bounds."""
    g = v.guidance
    numbers = {k: x for k, x in vars(g).items() if x is not None and not isinstance(x, bool)}
    values = [c for x in numbers.values() for c in (
        (c for w in x for c in (w if isinstance(w, tuple) else (w,))) if isinstance(x, tuple) else (x,))]
    assert all(math.isfinite(x) for x in values), g
    assert all(abs(x) <= 1e6 for x in values), g
    assert abs(getattr(g, "speed_mps", 0.0) or 0.0) <= 20.0 and abs(getattr(g, "yaw_rate_radps", 0.0)) <= 2.0, g


def counted(v):
    c = v.counters
    return c.messages + c.malformed + c.unsigned_refused


# --- MAVLink in ---------------------------------------------------------------------------------------------

@fuzz_settings(300)
@given(st.lists(mavlink_messages, min_size=1, max_size=5))
@example([mav.MAVLink_param_set_message(1, 1, b"MAN_Z_CENTER", 1e20, mav.MAV_PARAM_TYPE_INT32)])
@example([mav.MAVLink_param_set_message(1, 1, b"MAN_Z_CENTER", 3.4e38, mav.MAV_PARAM_TYPE_INT32)])
@example([mav.MAVLink_command_long_message(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0, math.nan, *[math.inf] * 6)])
@example([mav.MAVLink_manual_control_message(0, 32767, -32768, 32767, -32768, 65535)])
def test_any_mavlink_message_is_handled_answered_packably_and_counted(messages):
    v = fresh_vehicle()
    parser = mav.MAVLink(None, 1, 1)
    for msg in messages:
        (parsed,) = parser.parse_buffer(msg.pack(GCS))
        out = []
        before = counted(v)
        v.handle(parsed, out.append, out.append)
        assert counted(v) == before + 1
        for reply in out:
            packs(reply)
            if reply.get_type() == "PARAM_VALUE":
                assert math.isfinite(reply.param_value)
        if parsed.get_type() == "PARAM_SET" and parsed.target_system in (0, 1) and parsed.target_component in (0, 1):
            pid = parsed.param_id
            assert pid not in Store.values or [m.get_type() for m in out] == ["PARAM_VALUE"], out
    v.clock.t += 5.0
    for m in v.due():
        packs(m)
    assert all(math.isfinite(x) and 0 <= x <= 1e4 for x in (Store.values["SIM_RTF"],))
    assert_guidance_sane(v)


@pytest.mark.slow
@fuzz_settings(300)
@given(mission_uploads, st.lists(mavlink_messages, max_size=3))
def test_any_mission_upload_is_loaded_whole_or_refused_and_what_flies_stays_sane(upload, then):
    v = fresh_vehicle()
    v.telemetry.armed = True
    parser = mav.MAVLink(None, 1, 1)
    def send(messages):
        acks = []
        for msg in messages:
            (parsed,) = parser.parse_buffer(msg.pack(GCS))
            out = []
            v.handle(parsed, out.append, out.append)
            acks += [m for m in out if m.get_type() == "MISSION_ACK"]
            for m in out:
                packs(m)
        return acks

    acks = send(upload)                  # what the upload loaded, before the messages after it (a clear, say)
    stored = v.missions.stored
    if acks and acks[0].type == mav.MAV_MISSION_ACCEPTED and acks[0].mission_type == 0:
        assert len(stored[0]) == len(upload) - 1 == len(v.nav.mission)
    elif upload[0].mission_type == 0:
        assert len(v.nav.mission) == len(stored[0])        # a refused upload leaves what was loaded
    send(then)
    assert len(v.nav.mission) == len(v.missions.stored[0])
    for mode in (5, 3, 4):
        command_msg = mav.MAVLink_command_long_message(1, 1, mav.MAV_CMD_DO_SET_MODE, 0, 1, mode, 0, 0, 0, 0, 0)
        (parsed,) = parser.parse_buffer(command_msg.pack(GCS))
        v.handle(parsed, packs, packs)
        for k in range(5):
            v.clock.t += 1.0
            v.intake.take_pose(2.0 + k, [0.0, 0.0, -10.0], [1.0, 0, 0, 0], [0.5, 0, 0], [0.5, 0, 0], [0, 0, 0])
            for m in v.due():
                packs(m)
            assert_guidance_sane(v)


@fuzz_settings(300)
@given(st.binary(max_size=300))
@example(b"\xfd" + bytes(40))
@example(b"\xfe\x09" + bytes(20))
def test_any_datagram_parses_to_messages_or_bad_data(data):
    links = Links([], system_id=1)
    v = fresh_vehicle()

    class FakeLink:
        mav = mav.MAVLink(None, 1, 1)

    FakeLink.mav.robust_parsing = True
    for msg in links.parse(FakeLink, data):
        before = counted(v)
        v.handle(msg, lambda m: packs(m), lambda m: packs(m))
        assert counted(v) == before + 1


# --- telemetry in (what the bridge takes from the sim's topics) -----------------------------------------------

@fuzz_settings(300)
@given(st.tuples(numbers, odd_sizes, odd_sizes, odd_sizes, odd_sizes, odd_sizes))
@example((math.nan, [0, 0, 0], [1, 0, 0, 0], [math.nan, 0, 0], [0, 0, 0], [0, 0, 0]))
@example((-5.0, [0, 0, 0], [1, 0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]))
@example((1.0, [0, 0, -1e9], [1, 0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]))
def test_any_odometry_sample_is_taken_or_refused_and_every_message_still_packs(sample):
    v = fresh_vehicle()
    before = v.telemetry.position_ned_m.copy()
    try:
        v.intake.take_pose(*sample)
    except TelemetryRejected:
        assert np.array_equal(v.telemetry.position_ned_m, before) and v.counters.telemetry_rejected == 1
    for msg_id in v.builders:
        packs(v.build(msg_id))


@fuzz_settings(300)
@given(numbers, odd_sizes, odd_sizes, odd_sizes, odd_sizes)
@example(1.0, [math.nan] * 4, [0.0] * 4, [0.0, 0.0], [0.0, 0.0, 1.0])
def test_any_thruster_swing_or_sling_sample_is_taken_or_refused(t, effort, position, swing, force):
    v = fresh_vehicle()
    for take, args in ((v.intake.take_thrusters, (t, effort, position)), (v.intake.take_swing, (t, swing)),
                       (v.intake.take_sling_force, (t, force))):
        try:
            take(*args)
        except TelemetryRejected:
            pass
    tel = v.telemetry
    for values in (tel.thrust_n, tel.tilt_rad, tel.swing_rad, [tel.tension_n]):
        assert np.all(np.isfinite(values))
    for msg_id in v.builders:
        packs(v.build(msg_id))


# --- wrench requests (the allocator) ------------------------------------------------------------------------

@fuzz_settings(300)
@given(st.lists(st.tuples(wrenches, st.one_of(st.none(), numbers)), min_size=1, max_size=4))
@example([([1e307, 0, 0, 0, 0, 0], 0.005)])
@example([([1e167, 1e167, 0, 0, 0, 0], 0.005), ([10.0, 0, 0, 0, 0, 0], 0.005)])
def test_any_wrench_request_gives_a_finite_command_within_limits_or_a_refusal(requests):
    ca = ConstrainedAllocator(PARAMS)
    for tau, dt in requests:
        try:
            a = ca.allocate(tau, dt)
        except ValueError:
            assert np.all(np.isfinite(ca.tilt_rad))
            continue
        assert np.all(np.isfinite(a.thrust_n)) and np.all(np.isfinite(a.tilt_rad))
        assert np.all((a.thrust_n >= 0) & (a.thrust_n <= PARAMS.thrust_max_n))
        assert np.all(np.isfinite(a.achieved)) and np.all(np.isfinite(ca.tilt_rad))
        assert math.isfinite(ca.weighted_residual(a.residual))


@fuzz_settings(200)
@given(wrenches)
def test_the_pseudo_inverse_never_returns_nan(tau):
    try:
        a = PseudoInverseAllocator(PARAMS).allocate(tau)
    except ValueError:
        return
    assert not np.any(np.isnan(a.thrust_n)) and not np.any(np.isnan(a.tilt_rad))


# --- thruster commands (the sim engine) ---------------------------------------------------------------------

names = st.one_of(st.just(JOINTS), st.permutations(JOINTS), st.lists(st.sampled_from(JOINTS + ["x", ""]),
                                                                     max_size=5))


@fuzz_settings(150)
@given(st.lists(st.tuples(names, odd_sizes, odd_sizes), min_size=1, max_size=3), st.integers(1, 50))
@example([(JOINTS, [0.0] * 4, [math.nan] * 4)], 10)
@example([(JOINTS, [1e300] * 4, [50.0] * 4)], 10)
def test_any_thruster_command_is_taken_or_refused_and_the_state_stays_finite(commands, steps):
    eng = SimEngine(PARAMS, 200.0, command_timeout_s=10.0, start_armed=True)
    accepted = rejected = 0
    for cmd in commands:
        try:
            eng.command(*cmd)
            accepted += 1
        except CommandRejected:
            rejected += 1
        assert np.all(np.isfinite(eng.thrust_cmd_n)) and np.all(np.isfinite(eng.tilt_cmd_rad))
        assert np.all((0 <= eng.thrust_cmd_n) & (eng.thrust_cmd_n <= PARAMS.thrust_max_n))
    eng.step(steps)
    assert np.all(np.isfinite(eng.x))
    assert (eng.counters.commands_accepted, eng.counters.commands_rejected) == (accepted, rejected)
    assert eng.actuators.thrust_n.shape == (THRUSTER_COUNT,)


# --- parameter files ----------------------------------------------------------------------------------------

FIELDS = ["nacelle_mass_kg", "sling_length_m", "hull_semi_axis_a_m", "hull_semi_axis_c_m", "thrust_max_n",
          "air_density_kgpm3", "wind_ned_mps", "drag_coefficient_cd0", "min_sling_lz_ratio", "preset", "nonsense",
          "aero_table", "hull_inertia_kgm2", "main_body_mass_kg"]
values = st.one_of(numbers, st.text(max_size=5), st.none(), st.booleans(), st.lists(numbers, max_size=4),
                   st.dictionaries(st.text(max_size=4), numbers, max_size=3))


@fuzz_settings(300)
@given(st.dictionaries(st.sampled_from(FIELDS), values, max_size=4))
@example({"nacelle_mass_kg": -1.0})
@example({"wind_ned_mps": [math.nan, 0, 0]})
@example({"hull_semi_axis_c_m": 10.0})
def test_any_parameter_mapping_gives_a_valid_set_or_a_named_refusal(mapping):
    try:
        p = from_mapping(mapping)
    except ParameterError as exc:
        assert exc.key
        return
    d = p.derived
    for v in (d.main_body_mass_kg, d.volume_m3, d.m11_kg, d.m33_kg, d.m44_kgm2, p.sling_length_m):
        assert math.isfinite(v) and v > 0


def test_the_troublesome_numbers_are_in_the_strategies():
    assert math.nan in [x for x in TROUBLE if x != x] or any(x != x for x in TROUBLE)
    assert 1e307 in TROUBLE and -math.inf in TROUBLE


@pytest.mark.parametrize("value", TROUBLE)
def test_each_troublesome_number_as_every_wrench_component(value):
    ca = ConstrainedAllocator(PARAMS)
    for i in range(WRENCH_SIZE):
        tau = np.zeros(WRENCH_SIZE)
        tau[i] = value
        try:
            a = ca.allocate(tau, 0.005)
        except ValueError:
            continue
        assert np.all(np.isfinite(a.thrust_n)) and np.all(np.isfinite(ca.tilt_rad))


# --- the estimator ----------------------------------------------------------------------------------------------
def _estimator_readings():
    from aerostat_ros.estimation.feed import FieldSample, GnssFix, ImuSample, PressureSample

    three = st.lists(numbers, min_size=0, max_size=4)
    stamps = st.one_of(numbers, st.floats(0.0, 100.0))
    return st.one_of(
        st.tuples(st.just("imu"), st.builds(ImuSample, stamps, three, three)),
        st.tuples(st.just("gnss"), st.builds(GnssFix, stamps, three, three, numbers, numbers, numbers)),
        st.tuples(st.just("baro"), st.builds(PressureSample, stamps, numbers)),
        st.tuples(st.just("mag"), st.builds(FieldSample, stamps, three)),
        st.tuples(st.sampled_from(["lidar", ""]), st.builds(PressureSample, stamps, numbers)))


@fuzz_settings(200)
@given(st.lists(_estimator_readings(), min_size=1, max_size=60))
def test_the_estimator_takes_any_readings_and_never_estimates_anything_non_finite(readings):
    import numpy as np

    from aerostat_ros.estimation.estimator import Estimator
    from aerostat_ros.estimation.feed import GnssFix, ImuSample

    est = Estimator()
    good = 0.0
    for k in range(30):                                  # aligned first, so the bad ones meet a working filter
        t = 0.02 * k
        est.add("imu", ImuSample(t, (1e-4 * math.sin(k), 0.0, -9.8), (0.0, 0.0, 0.0)))
        if k % 10 == 0:
            est.add("gnss", GnssFix(t, (1e-3 * k, 0.0, -3.0), (0.0, 0.0, 0.0), 1.6, 3.0, 0.05))
        good = t
    before = sum(est.refused.values())
    for sensor, reading in readings:
        reason = est.add(sensor, reading, now_s=good + 1.0)
        assert isinstance(reason, str)
        x = est.estimate()
        if x is not None:
            numbers_ = np.concatenate([x.position_ned_m, x.velocity_ned_mps, x.q_ned_frd, x.rates_frd_radps,
                                       x.position_cov.ravel(), x.velocity_cov.ravel(), x.attitude_cov.ravel()])
            assert np.isfinite(numbers_).all()
    s = est.status()
    assert all(math.isfinite(v) or math.isnan(v) for v in (s.horizontal_sigma_m, s.velocity_test_ratio))
    assert sum(est.refused.values()) >= before


def _still_estimator_run(forged):
    """An estimator on a still vehicle (IMU at 50 Hz, a fix every tenth sample, each reading a little noisy so none
    is stuck): 10 s to settle, then each forged IMU sample (its slot: clean samples before it; its acceleration,
    FRD) 10 ms after a real one, then 4 s clean.  The final estimate's position and velocity."""
    from aerostat_ros.estimation.estimator import Estimator
    from aerostat_ros.estimation.feed import GnssFix, ImuSample

    est, k = Estimator(), 0

    def clean(n):
        nonlocal k
        for _ in range(n):
            t = 0.02 * k
            est.add("imu", ImuSample(t, (1e-4 * math.sin(k), 0.0, -9.80665), (0.0, 0.0, 0.0)))
            if k % 10 == 0:
                wobble = 0.01 * np.array([math.sin(k), math.cos(k), math.sin(2 * k)])
                est.add("gnss", GnssFix(t, tuple(np.array([0.0, 0.0, -3.0]) + wobble), (0.0, 0.0, 0.0), 1.6, 3.0,
                                        0.05))
            k += 1
    clean(500)
    for slot, accel in forged:
        clean(slot)
        est.add("imu", ImuSample(0.02 * (k - 1) + 0.01, accel, (0.0, 0.0, 0.0)))
    clean(200)
    x = est.estimate()
    return x.position_ned_m.copy(), x.velocity_ned_mps.copy()


IN_RANGE_ACCEL = st.tuples(*[st.floats(-157.0, 157.0)] * 3)          # the sim's IMU's 16 g, each axis


@fuzz_settings(40)
@given(st.lists(st.tuples(st.integers(0, 30), IN_RANGE_ACCEL), min_size=1, max_size=3))
def test_forged_imu_samples_within_the_range_are_overruled_by_the_fixes(forged):
    """Up to three forged samples, each within the part's range: 4 s later the estimate is where it would be
    without them (the fixes overrule the IMU: docs/estimation.md §5)."""
    clean_p, _ = _still_estimator_run([])
    p, v = _still_estimator_run(forged)
    assert np.linalg.norm(p - clean_p) < 0.5 and np.linalg.norm(v) < 0.1, (p, v)
