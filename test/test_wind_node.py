"""The wind in the running sim: set live by parameters, driven from outside on wind/input (fresh, then timed out),
gusts on a service, published on wind; bad input rejected, counted, the last good wind kept."""

import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import Parameter
from rcl_interfaces.srv import SetParameters
from std_srvs.srv import Trigger

from aerostat_ros import contract
from ros_helpers import Probe, diagnostic_values, parameter_value, step_sim

C = contract.load("aerostat_sim")
T = {k: t.resolved for k, t in C.topics.items()}
S = {k: s.resolved for k, s in C.services.items()}
SET = "/aerostat/aerostat_sim/set_parameters"
STEPS = 200                      # physics steps per step-service call: 1 s of sim time

pytestmark = [pytest.mark.integration, pytest.mark.usefixtures("ros")]


@pytest.fixture
def probe():
    p = Probe()
    p.listen(Vector3Stamped, T["wind"])
    p.listen(Odometry, T["odom"])
    p.listen(DiagnosticArray, T["diagnostics"])
    p.wind_pub = p.node.create_publisher(Vector3Stamped, T["wind_input"], 10)
    yield p
    p.destroy()


@pytest.fixture
def sim(start_node, probe):
    proc = start_node("aerostat_ros.nodes.sim_node", lockstep=True, lockstep_steps=STEPS, wind_speed_mps=2.0,
                      wind_from_deg=90.0, wind_input_timeout_s=1.5)
    assert probe.wait_for(lambda: probe.last(T["diagnostics"]) is not None, 20)
    res = step_sim(probe, S["step"])                                          # t = 1 s
    assert res is None or res.success
    assert probe.wait_for(lambda: probe.last(T["wind"]) is not None, 10)
    return proc


def stamp_s(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def step(probe):
    """One step-service call; returns the wind message of the frame it published."""
    before = stamp_s(probe.last(T["wind"]))
    res = step_sim(probe, S["step"])
    assert res is None or res.success, res.message
    assert probe.wait_for(lambda: stamp_s(probe.last(T["wind"])) > before + 0.5, 10)
    return probe.last(T["wind"])


def enu(msg):
    return np.array([msg.vector.x, msg.vector.y, msg.vector.z])


def set_params(probe, **values):
    params = [Parameter(name=name, value=parameter_value(v)) for name, v in values.items()]
    return probe.call(SetParameters, SET, SetParameters.Request(parameters=params)).results[0]


def send_wind(probe, east, north, up, frame="odom"):
    m = Vector3Stamped()
    m.header.frame_id = frame
    m.vector.x, m.vector.y, m.vector.z = east, north, up
    probe.wind_pub.publish(m)


def diag(probe):
    return diagnostic_values(probe, "aerostat_sim", T["diagnostics"])


def test_the_mean_wind_is_published_in_enu_and_pushes_the_hull(probe, sim):
    w = probe.last(T["wind"])
    assert w.header.frame_id == "odom"
    np.testing.assert_allclose(enu(w), [-2.0, 0.0, 0.0], atol=1e-12)     # from the east: the air moves west
    for _ in range(20):
        step(probe)
    v = probe.last(T["odom"]).twist.twist.linear           # FLU; the hull faces north, so west is +y (left)
    assert v.y > 0.2 and abs(v.x) < 0.05


def test_wind_parameters_change_it_live_and_bad_ones_are_refused(probe, sim):
    assert set_params(probe, wind_speed_mps=3.0, wind_from_deg=0.0).successful
    np.testing.assert_allclose(enu(step(probe)), [0.0, -3.0, 0.0], atol=1e-12)     # from the north: to the south
    missing = set_params(probe, wind_file="/nonexistent/wind.yaml")
    assert not missing.successful and "wind_file" in missing.reason
    assert not set_params(probe, wind_speed_mps=math.nan).successful
    assert not set_params(probe, wind_speed_mps=1e9).successful
    assert not set_params(probe, wind_turbulence_level=7).successful
    np.testing.assert_allclose(enu(step(probe)), [0.0, -3.0, 0.0], atol=1e-12)     # the last good wind kept
    assert set_params(probe, wind_turbulence_level=2, wind_seed=3).successful
    a, b = enu(step(probe)), enu(step(probe))
    assert not np.allclose(a, b) and np.all(np.abs(a - [0.0, -3.0, 0.0]) < 10.0)    # turbulence: it moves
    assert probe.wait_for(lambda: diag(probe).get("wind_turbulence") == "moderate", 5)


def test_wind_input_is_followed_at_the_bounded_rate_while_fresh_then_the_field_again(probe, sim):
    """The input (1, 2, 0.5) over the field's (-2, 0, 0), ENU: the wind heads for it at 0.1 m/s^2 while it is fresh
    (1.5 s), then back to the field at the same rate, which takes over again where they meet."""
    from aerostat_ros.sim.engine import WIND_INPUT_MAX_RATE_MPS2 as RATE

    field = np.array([-2.0, 0.0, 0.0])
    toward = (np.array([1.0, 2.0, 0.5]) - field) / np.linalg.norm(np.array([1.0, 2.0, 0.5]) - field)
    send_wind(probe, 1.0, 2.0, 0.5)
    assert probe.wait_for(lambda: diag(probe).get("wind_inputs_accepted") == "1", 5)
    np.testing.assert_allclose(enu(step(probe)), field + RATE * 1.0 * toward, atol=1e-9)    # 1 s: RATE m/s of it
    # fresh to 1.5 s (the step that starts there included), then back at the same rate
    np.testing.assert_allclose(enu(step(probe)), field + RATE * 1.0 * toward, atol=2.5 * RATE / 200)
    step(probe)
    np.testing.assert_allclose(enu(step(probe)), field, atol=1e-12)                         # the field again


def test_bad_wind_input_is_rejected_counted_and_the_wind_kept(probe, sim):
    for east, north, up, frame in ((math.nan, 0.0, 0.0, "odom"), (math.inf, 0.0, 0.0, "odom"),
                                   (1e6, 0.0, 0.0, "odom"), (1.0, 0.0, 0.0, "base_link")):
        send_wind(probe, east, north, up, frame)
    assert probe.wait_for(lambda: diag(probe).get("wind_inputs_rejected") == "4", 10)
    np.testing.assert_allclose(enu(step(probe)), [-2.0, 0.0, 0.0], atol=1e-12)
    assert probe.wait_for(lambda: diag(probe).get("wind_inputs_accepted") == "0", 5)
    assert sim.alive


def test_a_triggered_gust_rises_and_falls(probe, sim):
    assert set_params(probe, wind_gust_amplitude_mps=4.0, wind_gust_length_m=4.0, wind_gust_from_deg=180.0
                      ).successful
    res = probe.call(Trigger, S["trigger_gust"], Trigger.Request())
    assert res.success and "4 m/s" in res.message
    # reference speed 2 m/s: the gust rises over 2 s to 4 m/s from the south (air moving north, ENU +y)
    winds = [enu(step(probe)) for _ in range(6)]
    north = np.array([w[1] for w in winds])
    np.testing.assert_allclose(north[:4], [2.0, 4.0, 2.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(north[4:], 0.0, atol=1e-12)
    assert probe.wait_for(lambda: diag(probe).get("gusts") == "1", 5)


def test_a_wind_file_gives_a_profile_and_a_bad_one_is_refused(probe, sim, tmp_path):
    good = tmp_path / "layer.yaml"
    good.write_text("wind:\n  profile_rows: [[-100, 0, 4, 0], [100, 0, 0, 0]]\n")   # at 0 m: half of 4 m/s east
    assert set_params(probe, wind_speed_mps=0.0, wind_file=str(good)).successful
    np.testing.assert_allclose(enu(step(probe)), [2.0, 0.0, 0.0], atol=1e-3)       # the air moving east
    for text in ("wind: [1, 2]\n", "wind:\n  profile_rows: [[0, 1, 2]]\n", "wind:\n  gusts: [{amplitude_mps: x}]\n",
                 "wind:\n  speed: 3\n", "not: [yaml\n"):
        bad = tmp_path / "bad.yaml"
        bad.write_text(text)
        res = set_params(probe, wind_file=str(bad))
        assert not res.successful and "wind" in res.reason, (text, res.reason)
    np.testing.assert_allclose(enu(step(probe)), [2.0, 0.0, 0.0], atol=1e-2)       # the good file's wind kept
    assert sim.alive
