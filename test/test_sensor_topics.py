"""The sim's sensor topics across processes (docs/sensors.md): what each carries against the truth and the
contract, stamped on sim time in the lock-step; the mounts on /tf_static; parameters set live, faults injected
and counted in /diagnostics; bad values refused by name, the sensors going on."""

import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistWithCovarianceStamped
from rcl_interfaces.msg import Parameter
from rcl_interfaces.srv import SetParameters
from rclpy.qos import DurabilityPolicy, QoSProfile
from sensor_msgs.msg import FluidPressure, Imu, MagneticField, NavSatFix, Temperature
from tf2_msgs.msg import TFMessage

from aerostat_ros import contract
from aerostat_ros.model.atmosphere import isa
from ros_helpers import Probe, diagnostic_values, parameter_value, step_sim

C = contract.load("aerostat_sim")
T = {k: t.resolved for k, t in C.topics.items()}
S = {k: s.resolved for k, s in C.services.items()}
SET = "/aerostat/aerostat_sim/set_parameters"
TYPES = {"imu": Imu, "gnss_fix": NavSatFix, "gnss_velocity": TwistWithCovarianceStamped,
         "baro_pressure": FluidPressure, "baro_temperature": Temperature, "mag_field": MagneticField}

pytestmark = [pytest.mark.integration, pytest.mark.usefixtures("ros")]


@pytest.fixture
def probe():
    p = Probe()
    for key, cls in TYPES.items():
        p.listen(cls, T[key], 100)
    p.listen(DiagnosticArray, T["diagnostics"])
    p.listen(TFMessage, T["tf_static"], QoSProfile(depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    yield p
    p.destroy()


def step(probe, times):
    for _ in range(times):
        res = step_sim(probe, S["step"])
        assert res is None or res.success, res.message


def stamps(probe, key):
    return [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for _, m in probe.messages[T[key]]]


def set_params(probe, **values):
    req = SetParameters.Request(parameters=[Parameter(name=k, value=parameter_value(v)) for k, v in values.items()])
    return probe.call(SetParameters, SET, req).results


def test_every_sensor_reads_the_still_vehicle_on_sim_time_with_its_mount_on_tf_static(probe, start_node):
    start_node("aerostat_ros.nodes.sim_node", lockstep=True, lockstep_steps=4)
    assert probe.wait_for(lambda: probe.messages[T["tf_static"]], 10)
    step(probe, 100)                                                # 2 s of sim time
    assert probe.wait_for(lambda: len(probe.messages[T["imu"]]) >= 100 and len(probe.messages[T["gnss_fix"]]) >= 9,
                          10), {k: len(probe.messages[T[k]]) for k in TYPES}
    imu = [m for _, m in probe.messages[T["imu"]]]
    assert np.allclose(np.diff(stamps(probe, "imu")), 0.02)         # 50 Hz of sim time, each its own stamp
    assert np.mean([m.linear_acceleration.z for m in imu]) == pytest.approx(9.81, abs=0.05)   # REP-145: up
    assert imu[0].orientation_covariance[0] == -1.0 and imu[0].header.frame_id == "imu_link"
    assert imu[0].angular_velocity_covariance[0] > 0.0
    fix = probe.last(T["gnss_fix"])
    assert fix.latitude == pytest.approx(31.025, abs=1e-4) and fix.longitude == pytest.approx(121.433, abs=1e-4)
    assert fix.altitude == pytest.approx(3.0, abs=15.0)             # the antenna on a demo hull in sea-level air
    assert fix.position_covariance_type == NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
    assert np.allclose(np.diff(stamps(probe, "gnss_fix")), 0.2)
    pressure = [m.fluid_pressure for _, m in probe.messages[T["baro_pressure"]]]
    assert abs(np.mean(pressure) - isa(-2.5).pressure_pa) < 4.0 * math.sqrt(probe.last(T["baro_pressure"]).variance)
    assert probe.last(T["baro_temperature"]).temperature == pytest.approx(15.0, abs=0.5)        # degC
    field = probe.last(T["mag_field"]).magnetic_field
    assert 2e-5 < math.hypot(field.x, field.y, field.z) < 6e-5
    children = {t.child_frame_id: t.transform.translation for _, m in probe.messages[T["tf_static"]]
                for t in m.transforms}
    assert {"imu_link", "gnss_link", "baro_link", "mag_link"} <= set(children)
    assert children["gnss_link"].z == pytest.approx(3.0)            # the antenna on top of the hull
    values = diagnostic_values(probe, "aerostat_sim/sensors", T["diagnostics"])
    assert probe.wait_for(lambda: int(diagnostic_values(probe, "aerostat_sim/sensors",
                                                        T["diagnostics"]).get("imu_samples", 0)) >= 100, 5), values


def test_rates_faults_and_bad_values_set_live(probe, start_node):
    start_node("aerostat_ros.nodes.sim_node", lockstep=True, lockstep_steps=4)
    step(probe, 10)
    # bad values: refused by name, nothing changes
    for name, value, says in (("imu_rate_hz", 500.0, "physics_rate_hz"), ("imu_position_m", [0.0, 1.0], "3 numbers"),
                              ("imu_position_m", [0.0, math.nan, 0.0], "finite"),
                              ("gnss_fault_offset", [1e9, 0.0, 0.0], "within"),
                              ("gnss_fault", "bias", "one of '', 'dropout', 'stuck', 'jump'; got 'bias'"),
                              ("baro_fault", "melt", "one of '', 'dropout', 'stuck', 'bias'; got 'melt'"),
                              ("mag_rate_hz", math.inf, "")):
        result = set_params(probe, **{name: value})[0]
        assert not result.successful and says in result.reason, (name, result.reason)
    # a rate set live, a sensor switched off, a GNSS dropout for 1 s and a jump
    assert all(r.successful for r in set_params(probe, imu_rate_hz=25.0, mag_enabled=False))
    assert set_params(probe, gnss_fault_duration_s=1.0)[0].successful
    assert set_params(probe, gnss_fault="dropout")[0].successful
    for key in TYPES:
        probe.messages[T[key]].clear()
    step(probe, 150)                                                # 3 s
    assert probe.wait_for(lambda: len(probe.messages[T["imu"]]) >= 70, 10)
    assert np.allclose(np.diff(stamps(probe, "imu")), 0.04)
    assert not probe.messages[T["mag_field"]]
    gnss = stamps(probe, "gnss_fix")
    assert gnss and not [t for t in gnss if 0.2 + 1e-9 < t < 1.2 - 1e-9]   # nothing in the second of the dropout
    assert probe.wait_for(lambda: diagnostic_values(probe, "aerostat_sim/sensors", T["diagnostics"])
                          .get("gnss_dropped") == "4", 5)             # 0.4 .. 1.0 s
    assert set_params(probe, gnss_fault_offset=[0.0, 100.0, 0.0], gnss_fault_duration_s=0.0)[0].successful
    assert set_params(probe, gnss_fault="jump")[0].successful
    probe.messages[T["gnss_fix"]].clear()
    step(probe, 50)
    assert probe.wait_for(lambda: len(probe.messages[T["gnss_fix"]]) >= 4, 10)
    north_m = (probe.last(T["gnss_fix"]).latitude - 31.025) * 111_000.0
    assert north_m > 80.0                                           # jumped 100 m north
    values = diagnostic_values(probe, "aerostat_sim/sensors", T["diagnostics"])
    assert probe.wait_for(lambda: "jump" in diagnostic_values(probe, "aerostat_sim/sensors", T["diagnostics"])
                          .get("gnss_fault", ""), 5), values
