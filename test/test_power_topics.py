"""The sim's power topics across processes (docs/energy.md): power/battery, power/sun and power/flow on sim time in
the lock-step, against the sun's position (pvlib's SPA) and the battery's figures; the power status on
/diagnostics; bad energy parameters refused by name; an empty battery at night limiting the thrust, said once
in the log and in the status."""

import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from rcl_interfaces.msg import Parameter
from rcl_interfaces.srv import SetParametersAtomically
from sensor_msgs.msg import BatteryState, JointState
from std_msgs.msg import Float64MultiArray

from aerostat_ros import contract
from aerostat_ros.energy.clock import start_time_unix_s
from aerostat_ros.energy.params import PARAMS
from aerostat_ros.energy.sun import solar_position
from aerostat_ros.model.atmosphere import isa_temperature_pressure
from aerostat_ros.param import by_name
from ros_helpers import Probe, diagnostic_values, parameter_value
from test_sensor_topics import set_params, step

C = contract.load("aerostat_sim")
T = {k: t.resolved for k, t in C.topics.items()}
SET = "/aerostat/aerostat_sim/set_parameters"
JOINTS = C.topics["thruster_command"].joints
ENERGY = by_name(PARAMS)

pytestmark = [pytest.mark.integration, pytest.mark.usefixtures("ros")]


@pytest.fixture
def probe():
    p = Probe()
    p.listen(BatteryState, T["power_battery"], 100)
    p.listen(Vector3Stamped, T["power_sun"], 100)
    p.listen(Float64MultiArray, T["power_flow"], 100)
    p.listen(JointState, T["thruster_state"], 100)
    p.listen(DiagnosticArray, T["diagnostics"])
    p.cmd_pub = p.node.create_publisher(JointState, T["thruster_command"], 10)
    yield p
    p.destroy()


def flow(message) -> dict:
    return dict(zip(message.layout.dim[0].label.split(","), message.data))


def test_the_battery_and_the_sun_on_sim_time(probe, start_node):
    start_node("aerostat_ros.nodes.sim_node", lockstep=True, lockstep_steps=4, model_preset="stratospheric")
    step(probe, 100)                                                 # 2 s of sim time at 200 Hz
    assert probe.wait_for(lambda: len(probe.messages[T["power_flow"]]) >= 4, 10)
    battery = [m for _, m in probe.messages[T["power_battery"]]]
    stamps = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in battery]
    assert np.allclose(np.diff(stamps), 0.5)                         # power_rate_hz = 2 of sim time
    b = battery[-1]
    assert b.percentage == pytest.approx(0.8, abs=1e-3)              # battery_initial_soc, still, charging a little
    assert b.capacity > 0.0 and b.charge == pytest.approx(b.percentage * b.capacity, rel=1e-6)   # float32
    assert 14 * 3.0 < b.voltage < 14 * 4.2 and len(b.cell_voltage) == 14
    assert b.power_supply_technology == BatteryState.POWER_SUPPLY_TECHNOLOGY_LIPO and math.isnan(b.temperature)
    # 08:06 local solar time at home: the sun in the east-south-east, about 25 degrees up
    sun = probe.last(T["power_sun"])
    t = start_time_unix_s(ENERGY["start_time_utc"].default) + stamps[-1]
    temperature_k, pressure_pa = isa_temperature_pressure(20_000.0)
    el, az, _ = solar_position([t], 31.025, 121.433, 20_000.0, pressure_pa, temperature_k)
    v = np.array([sun.vector.x, sun.vector.y, sun.vector.z])         # base_link (FLU), the hull level heading north
    assert np.linalg.norm(v) == pytest.approx(1.0)
    assert math.degrees(math.asin(v[2])) == pytest.approx(el[0], abs=0.05)
    assert (math.degrees(math.atan2(-v[1], v[0])) % 360.0) == pytest.approx(az[0], abs=0.05)
    f = flow(probe.last(T["power_flow"]))
    assert f["solar_w"] > 5_000.0 and f["hotel_w"] == 250.0 and f["thrusters_w"] == 0.0
    assert f["battery_w"] > 0.0 and f["thrust_scale"] == 1.0
    values = diagnostic_values(probe, "aerostat_sim/power", T["diagnostics"])
    assert probe.wait_for(lambda: diagnostic_values(probe, "aerostat_sim/power", T["diagnostics"]), 5), values


def test_bad_energy_values_are_refused_by_name_and_good_ones_set_live(probe, start_node):
    start_node("aerostat_ros.nodes.sim_node", lockstep=True, lockstep_steps=4)
    step(probe, 10)
    for name, value, says in (("battery_capacity_wh", math.nan, ""), ("battery_capacity_wh", 0.0, ""),
                              ("motor_efficiency", 0.0, "above 0"), ("solar_array_coverage", -0.5, ""),
                              ("battery_ocv_cell_v", [4.2 - 0.1 * k for k in range(12)], "rise"),
                              ("battery_ocv_cell_v", [3.0, 4.0], "as many"),
                              ("battery_ocv_soc", [0.5], "at least 2"),
                              ("start_time_utc", "2026-01-01T00:00:00Z", "read-only")):
        result = set_params(probe, **{name: value})[0]
        assert not result.successful and says in result.reason, (name, result.reason)
    # a curve of another length: both halves at once (set one by one, the first has the other's old length)
    assert not all(r.successful for r in set_params(probe, battery_ocv_soc=[0.0, 1.0], battery_ocv_cell_v=[3.0, 4.2]))
    req = SetParametersAtomically.Request(parameters=[
        Parameter(name="battery_ocv_soc", value=parameter_value([0.0, 1.0])),
        Parameter(name="battery_ocv_cell_v", value=parameter_value([3.0, 4.2]))])
    assert probe.call(SetParametersAtomically, SET + "_atomically", req).result.successful
    assert set_params(probe, hotel_day_w=1000.0)[0].successful
    probe.messages[T["power_flow"]].clear()
    step(probe, 20)
    assert probe.wait_for(lambda: probe.messages[T["power_flow"]], 10)
    assert flow(probe.last(T["power_flow"]))["hotel_w"] == 1000.0
    assert probe.last(T["power_battery"]).percentage == pytest.approx(0.8, abs=1e-3)     # the charge kept


def test_an_empty_battery_at_night_limits_the_thrust(probe, start_node):
    sim = start_node("aerostat_ros.nodes.sim_node", lockstep=True, lockstep_steps=20, start_armed=True,
                     model_preset="stratospheric", start_time_utc="2026-03-20T16:00:00Z",   # midnight at home
                     battery_capacity_wh=10.0, battery_max_discharge_c=100.0, battery_reserve_soc=0.0,
                     command_timeout_s=1000.0)
    step(probe, 2)
    command = JointState(name=list(JOINTS), position=[0.0] * 4, effort=[60.0] * 4)
    for _ in range(200):                                            # 10 Wh at about 1.5 kW: 25 s
        probe.cmd_pub.publish(command)
        step(probe, 5)
        if probe.messages[T["power_battery"]] and probe.last(T["power_battery"]).percentage == 0.0:
            break
    step(probe, 5)
    assert probe.wait_for(lambda: probe.last(T["power_battery"]).percentage == 0.0, 10)
    assert probe.wait_for(lambda: flow(probe.last(T["power_flow"]))["thrust_scale"] == 0.0, 10)
    f = flow(probe.last(T["power_flow"]))
    assert f["solar_w"] == 0.0 and f["unserved_w"] > 0.0 and math.isfinite(f["available_w"])
    assert max(probe.last(T["thruster_state"]).effort) < 1.0
    assert probe.wait_for(lambda: diagnostic_values(probe, "aerostat_sim/power", T["diagnostics"])
                          .get("limit_binding") == "true", 5)
    assert int(diagnostic_values(probe, "aerostat_sim/power", T["diagnostics"])["limit_events"]) == 1
    sim.stop()
    log = sim.log_path.read_text()
    assert log.count("the energy left limits the thrust") == 1, log[-2000:]


def test_a_refused_atomic_set_changes_nothing(probe, start_node):
    from geometry_msgs.msg import Vector3Stamped as Wind
    from rcl_interfaces.srv import GetParameters

    probe.listen(Wind, T["wind"], 100)
    start_node("aerostat_ros.nodes.sim_node", lockstep=True, lockstep_steps=4)
    step(probe, 10)

    def atomically(**values):
        req = SetParametersAtomically.Request(parameters=[Parameter(name=k, value=parameter_value(v))
                                                          for k, v in values.items()])
        return probe.call(SetParametersAtomically, SET + "_atomically", req).result

    def wind_after_steps():
        probe.messages[T["wind"]].clear()
        step(probe, 10)
        assert probe.wait_for(lambda: probe.messages[T["wind"]], 10)
        v = probe.last(T["wind"]).vector
        return math.hypot(v.x, v.y)

    # the wind is made first; the voltage curve, refused with its other half's length, after it: nothing may stay
    result = atomically(wind_speed_mps=8.0, hotel_day_w=1000.0, battery_ocv_soc=[0.0, 1.0])
    assert not result.successful and "energy refused" in result.reason
    assert wind_after_steps() < 0.5
    got = probe.call(GetParameters, "/aerostat/aerostat_sim/get_parameters",
                     GetParameters.Request(names=["wind_speed_mps", "hotel_day_w"])).values
    assert [g.double_value for g in got] == [0.0, 250.0]
    # the failing case: without the bad fault the same set takes
    assert atomically(wind_speed_mps=8.0, hotel_day_w=1000.0).successful
    assert wind_after_steps() == pytest.approx(8.0, abs=0.5)
