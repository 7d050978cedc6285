"""The aerostat_estimator node across processes (docs/estimation.md): on the sim's sensor topics it aligns and
publishes odom/estimate at each IMU sample's stamp, near the truth and within its covariance, with odom ->
base_link_estimate on /tf; a GNSS outage shows in its status and the fix brings it back; bad messages, stamps and
parameters are refused by reason and counted, it never publishes a non-finite estimate, and its reset service
starts it again."""

import math
import re

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistWithCovarianceStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import Parameter
from rcl_interfaces.srv import SetParameters
from sensor_msgs.msg import FluidPressure, Imu, MagneticField, NavSatFix
from std_srvs.srv import Trigger
from tf2_msgs.msg import TFMessage

from aerostat_ros import contract
from aerostat_ros.parameters import sensors
from ros_helpers import Probe, diagnostic_level, diagnostic_values, parameter_value, step_sim, wait_diagnostic

SIM = contract.load("aerostat_sim")
EST = contract.load("aerostat_estimator")
T = {k: t.resolved for k, t in SIM.topics.items()}
E = {k: t.resolved for k, t in EST.topics.items()}
STEP = SIM.services["step"].resolved
RESET = EST.services["reset"].resolved

pytestmark = [pytest.mark.integration, pytest.mark.usefixtures("ros")]


@pytest.fixture
def probe():
    p = Probe("estimator_probe")
    p.listen(Odometry, E["odom_estimate"], 1000)
    p.listen(Odometry, T["odom"], 1000)
    p.listen(TFMessage, "/tf", 1000)
    p.listen(DiagnosticArray, "/diagnostics", 100)
    yield p
    p.destroy()


def t_of(m):
    return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9


IMU_PERIOD_S = 1.0 / next(p.default for p in sensors.PARAMS if p.name == "imu_rate_hz")


def step_until(probe, seconds):
    """Step the lock-stepped sim until its odometry reaches ``seconds`` of sim time, each step once the probe has
    the estimate of the step's last IMU sample: paced by the probe, the estimator's publisher (10 deep) never
    runs more than a step ahead of it, however fast the machine steps."""
    unheard = 0
    while not probe.messages[T["odom"]] or t_of(probe.last(T["odom"])) < seconds - 1e-6:
        answer = step_sim(probe, STEP)
        assert answer is None or answer.success, answer.message
        if answer is None:
            continue
        t_s = float(re.search(r"t = (\S+) s", answer.message).group(1))   # "stepped 10 to t = 12.340000 s"
        last_sample_s = math.floor(t_s / IMU_PERIOD_S + 1e-6) * IMU_PERIOD_S - 1e-6
        if probe.messages[E["odom_estimate"]]:
            last_estimate(probe, last_sample_s)
        elif not probe.wait_for(lambda: bool(probe.messages[E["odom_estimate"]]), 5.0):
            # before its first estimate, the sim's IMU writer may not have matched the estimator's reader yet
            # (the samples went to no one): step again, a few times at most
            unheard += 1
            assert unheard < 4, "the estimator heard none of the IMU samples of 4 steps"
    probe.spin_for(0.05)


def estimator_up(probe) -> bool:
    """Its reset service is there (its diagnostics wait for sim time to move) and it has subscribed to the IMU."""
    client = probe.node.create_client(Trigger, RESET)
    try:
        return client.wait_for_service(timeout_sec=30) and probe.wait_for(
            lambda: probe.node.count_subscribers(T["imu"]) >= 1, 30)
    finally:
        probe.node.destroy_client(client)


def estimator_level(probe) -> int:
    level = diagnostic_level(probe, "aerostat_estimator")
    return ord(level) if isinstance(level, bytes) else level


def estimator_values(probe):
    return diagnostic_values(probe, "aerostat_estimator")


def last_estimate(probe, sim_s, timeout=10.0):
    """The estimate at the end of a run: the latest, once one stamped at or after ``sim_s`` has come."""
    m = lambda: probe.last(E["odom_estimate"])  # noqa: E731
    got = probe.wait_for(lambda: m() is not None and t_of(m()) >= sim_s, timeout)
    stamps = [round(t_of(e), 3) for _, e in probe.messages[E["odom_estimate"]]]
    assert got, f"no estimate at {sim_s} s in {timeout} s: {len(stamps)} so far, {stamps[:3]}...{stamps[-3:]}"
    return probe.last(E["odom_estimate"])


def wait_settled(probe, stamp_s, timeout=10.0):
    """The values of the first status from the estimator after it has fused the IMU up to ``stamp_s`` (its status
    goes out on the wall clock while the readings are still coming in: the one before may count a part of them)."""
    return wait_diagnostic(probe, "aerostat_estimator", "estimate_stamp_s", lambda v: v and float(v) >= stamp_s,
                           timeout)


def test_it_aligns_and_tracks_the_truth_within_its_covariance_on_sim_time(probe, start_node):
    start_node("aerostat_ros.nodes.sim_node", lockstep=True, lockstep_steps=10)
    # its status every 3 s of wall time, longer than the whole run: as on a machine that steps 30 s of sim time
    # before the status comes, the status read must be one published after the run
    start_node("aerostat_ros.nodes.estimator_node", use_sim_time=True, diagnostics_rate_hz=1.0 / 3.0)
    assert estimator_up(probe)
    step_until(probe, 30.0)
    last_estimate(probe, 29.9)
    est = {round(t_of(m), 6): m for _, m in probe.messages[E["odom_estimate"]]}
    truth = {round(t_of(m), 6): m for _, m in probe.messages[T["odom"]]}
    stamps = sorted(est)
    assert np.allclose(np.diff(stamps), 0.02)                        # one per IMU sample, each its own stamp
    aligned = [t for t in stamps if est[t].pose.covariance[0] > 0.0]
    assert aligned[0] < 0.5 and all(est[t].pose.covariance[0] == -1.0 for t in stamps if t < aligned[0])
    m = est[stamps[-1]]
    assert m.header.frame_id == "odom" and m.child_frame_id == "base_link_estimate"
    common = [t for t in stamps if t in truth and t >= 10.0]
    assert len(common) > 100
    inside = []
    for t in common:
        e, x = est[t].pose, truth[t].pose.pose.position
        err = np.array([e.pose.position.x - x.x, e.pose.position.y - x.y, e.pose.position.z - x.z])
        sigma = np.sqrt(np.array(e.covariance)[[0, 7, 14]])
        inside.append(bool((np.abs(err) <= 3.0 * sigma).all()))
        assert np.linalg.norm(err) < 6.0
        assert all(math.isfinite(v) for v in list(e.covariance) + list(est[t].twist.covariance))
    assert np.mean(inside) > 0.9
    q = m.pose.pose.orientation
    assert math.isclose(math.hypot(q.w, q.x, q.y, q.z), 1.0, abs_tol=1e-9)
    tf = {round(t_of(tr), 6): tr for _, msg in probe.messages["/tf"] for tr in msg.transforms
          if tr.child_frame_id == "base_link_estimate"}
    assert tf and all(tr.header.frame_id == "odom" for tr in tf.values())
    same = [t for t in stamps if t in tf and est[t].pose.covariance[0] > 0.0]
    assert same and all(tf[t].transform.translation.x == est[t].pose.pose.position.x for t in same)
    values = wait_settled(probe, 29.9)           # the status of the estimator that has fused the whole run
    assert values["aligned"] == "true" and values["position_ok"] == "true" and values["gnss_fresh"] == "true"
    assert values["refused_readings"] == "0" and values["late_readings"] == "0" and values["imu_gaps"] == "0"
    assert int(values["gnss_accepted"]) > 100 and estimator_level(probe) == 0


def set_parameters(probe, node, **values):
    req = SetParameters.Request(parameters=[Parameter(name=k, value=parameter_value(v)) for k, v in values.items()])
    return probe.call(SetParameters, f"/aerostat/{node}/set_parameters", req).results


def test_an_outage_makes_it_coast_and_drop_the_position_then_the_fix_brings_it_back(probe, start_node):
    start_node("aerostat_ros.nodes.sim_node", lockstep=True, lockstep_steps=20)
    start_node("aerostat_ros.nodes.estimator_node", use_sim_time=True, horizontal_sigma_limit_m=2.0)
    assert estimator_up(probe)
    step_until(probe, 20.0)
    assert wait_settled(probe, 19.9)["position_ok"] == "true"
    assert all(r.successful for r in set_parameters(probe, "aerostat_sim", gnss_fault_duration_s=40.0))
    assert all(r.successful for r in set_parameters(probe, "aerostat_sim", gnss_fault="dropout"))
    step_until(probe, 25.0)
    assert wait_settled(probe, 24.9)["gnss_fresh"] == "false"
    assert estimator_level(probe) >= 1           # WARN coasting (or ERROR)
    step_until(probe, 58.0)
    assert wait_settled(probe, 57.9)["position_ok"] == "false"
    assert estimator_level(probe) == 2
    coasting_sigma = math.sqrt(last_estimate(probe, 57.9).pose.covariance[0])
    step_until(probe, 75.0)                                          # the fix back at 60 s
    values = wait_settled(probe, 74.9)
    assert values["position_ok"] == "true" and values["gnss_fresh"] == "true"
    assert math.sqrt(last_estimate(probe, 74.9).pose.covariance[0]) < 0.8 * coasting_sigma


def stamp(t_s):
    sec = math.floor(t_s)
    return Time(sec=int(sec), nanosec=int(round((t_s - sec) * 1e9)))


def imu(t_s, accel=None, gyro=(0.0, 0.0, 0.0)):
    accel = accel if accel is not None else (1e-6 * math.sin(1000.0 * t_s), 0.0, 9.8)   # live: never repeated
    m = Imu()
    m.header.stamp = stamp(t_s)
    m.header.frame_id = "imu_link"
    m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z = accel
    m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z = gyro
    return m


def fix(t_s, lat=31.025, status=0, cov_type=NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN, variance=2.6):
    m = NavSatFix()
    m.header.stamp = stamp(t_s)
    m.status.status = status
    m.latitude, m.longitude, m.altitude = lat, 121.433, 3.0 + 1e-3 * math.sin(1000.0 * t_s)
    m.position_covariance = [variance, 0.0, 0.0, 0.0, variance, 0.0, 0.0, 0.0, 9.0]
    m.position_covariance_type = cov_type
    return m


def velocity(t_s, vx=0.0):
    m = TwistWithCovarianceStamped()
    m.header.stamp = stamp(t_s)
    m.twist.twist.linear.x = vx + 1e-6 * math.sin(1000.0 * t_s)
    cov = [0.0] * 36
    cov[0] = cov[7] = cov[14] = 0.0025
    m.twist.covariance = cov
    return m


def test_bad_messages_stamps_and_parameters_are_refused_and_counted_and_it_never_publishes_non_finite(
        probe, start_node):
    node = start_node("aerostat_ros.nodes.estimator_node")           # wall clock, fed by this test alone
    pubs = {"imu": probe.node.create_publisher(Imu, T["imu"], 100),
            "fix": probe.node.create_publisher(NavSatFix, T["gnss_fix"], 100),
            "vel": probe.node.create_publisher(TwistWithCovarianceStamped, T["gnss_velocity"], 100),
            "baro": probe.node.create_publisher(FluidPressure, T["baro_pressure"], 100),
            "mag": probe.node.create_publisher(MagneticField, T["mag_field"], 100)}
    assert probe.wait_for(lambda: probe.messages["/diagnostics"] and estimator_values(probe), 20), node.output()
    import time
    t0 = math.floor(time.time())                                     # the node's clock is the wall's

    def feed(seconds, start):
        for k in range(int(seconds * 50)):
            t = start + 0.02 * k
            pubs["imu"].publish(imu(t))
            if k % 10 == 0:
                pubs["fix"].publish(fix(t))
                pubs["vel"].publish(velocity(t))
            probe.spin_for(0.002)
        return start + 0.02 * int(seconds * 50)

    t = feed(1.0, t0 - 5.0)
    assert probe.wait_for(lambda: probe.messages[E["odom_estimate"]], 10), node.output()
    good = len(probe.messages[E["odom_estimate"]])
    bad = [("imu", imu(t, accel=(math.nan, 0.0, 9.8))), ("imu", imu(t, gyro=(math.inf, 0.0, 0.0))),
           ("imu", imu(t, accel=(1e300, 0.0, 0.0))), ("imu", imu(t - 0.5)), ("imu", imu(t + 3600.0)),
           ("fix", fix(t, lat=math.nan)), ("fix", fix(t, status=-1)), ("fix", fix(t, lat=1e9)),
           ("fix", fix(t, cov_type=NavSatFix.COVARIANCE_TYPE_UNKNOWN)), ("fix", fix(t, variance=-1.0)),
           ("vel", velocity(t, vx=math.inf))]
    # another vehicle's IMU, half a second ahead: taken, it would make the next 24 real samples "not after" it
    elsewhere = imu(t + 0.5)
    elsewhere.header.frame_id = "aerostat2/imu_link"
    bad.append(("imu", elsewhere))
    baro = FluidPressure()
    baro.header.stamp, baro.fluid_pressure = stamp(t), -100.0
    mag = MagneticField()
    mag.header.stamp = stamp(t)
    mag.magnetic_field.x = math.nan
    bad += [("baro", baro), ("mag", mag)]
    for key, msg in bad:
        pubs[key].publish(msg)
        probe.spin_for(0.01)
    t = feed(1.0, t + 0.02)
    values = wait_settled(probe, t - 0.021)                          # it has fused the good samples after them
    refused = int(values["refused_messages"])
    assert refused >= 10, values                                     # each bad message, counted
    assert int(values["refused: IMU sample not finite, not 3 axes, or beyond range"]) == 3
    assert int(values["refused: IMU stamp not after the last sample's"]) == 1       # imu(t - 0.5) alone
    assert int(values["refused: stamp ahead of the clock"]) == 1
    assert node.alive()
    published = [m for _, m in probe.messages[E["odom_estimate"]]]
    assert len(published) > good                                     # it went on after them
    for m in published:
        p, tw = m.pose.pose, m.twist.twist
        numbers = [p.position.x, p.position.y, p.position.z, p.orientation.w, tw.linear.x, tw.angular.z,
                   *m.pose.covariance, *m.twist.covariance]
        assert all(math.isfinite(v) for v in numbers)
    # the parameters: a bad value is refused with its reason and counted, a good one taken
    results = set_parameters(probe, "aerostat_estimator", horizontal_sigma_limit_m=math.nan)
    assert not results[0].successful
    results = set_parameters(probe, "aerostat_estimator", fusion_delay_s=0.3)
    assert not results[0].successful and "read-only" in results[0].reason.lower()
    assert set_parameters(probe, "aerostat_estimator", horizontal_sigma_limit_m=3.0)[0].successful
    # the reset: no estimate until the next fix aligns it again
    assert probe.call(Trigger, RESET, Trigger.Request()).success
    probe.spin_for(0.3)
    before = len(probe.messages[E["odom_estimate"]])
    for k in range(5):
        pubs["imu"].publish(imu(t + 0.02 * k))
    assert probe.wait_for(lambda: len(probe.messages[E["odom_estimate"]]) >= before + 5, 5)
    unaligned = [m for _, m in probe.messages[E["odom_estimate"]][before:]]
    assert all(m.pose.covariance[0] == -1.0 for m in unaligned)          # no state until the next fix aligns it
    feed(1.0, t + 0.2)
    assert probe.wait_for(lambda: probe.last(E["odom_estimate"]).pose.covariance[0] > 0.0, 5)
    assert probe.wait_for(lambda: estimator_values(probe)["resets"] == "1", 5)


def test_imu_samples_stamped_ahead_of_the_clock_are_refused_and_reset_nothing(probe, start_node):
    start_node("aerostat_ros.nodes.sim_node", lockstep=True, lockstep_steps=10)
    start_node("aerostat_ros.nodes.estimator_node", use_sim_time=True)
    assert estimator_up(probe)
    forged = probe.node.create_publisher(Imu, T["imu"], 100)
    step_until(probe, 5.0)
    # four a second for 4 s, each 1.5 s ahead of the sim (inside the old 10 s bound: the next real sample then
    # looked like sim time going back, and the estimator reset itself each time)
    for second in range(4):
        for quarter in range(4):
            now = t_of(probe.last(T["odom"]))
            forged.publish(imu(now + 1.5))
            probe.spin_for(0.02)
            step_until(probe, now + 0.25)
    values = wait_settled(probe, t_of(probe.last(T["odom"])) - 0.05)
    assert int(values["refused: stamp ahead of the clock"]) >= 14, values
    assert values["time_jump_resets"] == "0" and values["resets"] == "0" and values["aligned"] == "true"
    assert last_estimate(probe, 8.9).pose.covariance[0] > 0.0         # aligned throughout
    # the failing case: the sim's own reset takes its clock back, and that resets the estimator
    assert probe.call(Trigger, SIM.services["reset"].resolved, Trigger.Request()).success
    step_until(probe, 1.0)
    assert probe.wait_for(lambda: estimator_values(probe)["time_jump_resets"] == "1", 10), estimator_values(probe)


@pytest.mark.parametrize("param, value, reason", [
    ("fusion_delay_s", "-1.0", "fusion_delay_s"),
    ("gnss_error_sigma_m", "[1.0, 2.0]", "gnss_error_sigma_m"),
    ("innovation_gate", ".nan", "innovation_gate"),
    ("child_frame_id", "7", "child_frame_id"),
])
def test_a_bad_parameter_at_start_stops_it_with_a_reason(start_node, param, value, reason):
    node = start_node("aerostat_ros.nodes.estimator_node", **{param: value})
    node.proc.wait(30)
    assert node.proc.returncode == 2 and reason in node.output()
