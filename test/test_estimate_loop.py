"""The stack flying on its estimate, as `make run` starts it: sim, allocator, estimator, controller and bridge, the
controller and the bridge on odom/estimate.  A ground station (pymavlink, and MAVProxy) sees EKF_STATUS_REPORT and
ESTIMATOR_STATUS with their flags, SIM_STATE with the truth beside the estimate; a GNSS outage long enough trips
the EKF failsafe (LOITER -> LAND, told by STATUSTEXT, which MAVProxy shows), the position modes are refused while the
estimate coasts, and once the fix is back the position is good again and LOITER can be entered."""

import math
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry

from aerostat_ros import contract
from aerostat_ros.mavlink import mavlink2 as mav
from aerostat_ros.mavlink.modes import NUMBER_OF_NAV
from aerostat_ros.control.navigator import NavMode
from mavlink_helpers import GroundStation, MavProxy, free_udp_ports
from ros_helpers import NodeProcess, Probe, diagnostic_values, parameter_value, ros_args

SIM = contract.load("aerostat_sim")
EST = contract.load("aerostat_estimator")

pytestmark = [pytest.mark.integration, pytest.mark.usefixtures("ros")]


@pytest.fixture(scope="module")
def loop(ros, tmp_path_factory, request):
    logs = tmp_path_factory.mktemp("estimate_loop")
    raw, proxy = free_udp_ports(2)
    sim_time = ros_args(use_sim_time=True)
    # a factor of 2: what a slow 2-core VM keeps with the whole stack (bench_stack_pace); at 4 the bridge, starved,
    # hears the estimator too seldom and its EKF failsafe trips on "no estimator status"
    procs = [NodeProcess("aerostat_ros.nodes.sim_node", ros_args(start_armed=False, real_time_factor=2.0),
                         logs / "sim.log"),
             NodeProcess("aerostat_ros.nodes.allocator_node", sim_time, logs / "allocator.log"),
             NodeProcess("aerostat_ros.nodes.estimator_node", sim_time, logs / "estimator.log"),
             NodeProcess("aerostat_ros.nodes.controller_node", sim_time, logs / "controller.log"),
             NodeProcess("aerostat_ros.nodes.mavlink_bridge_node",
                         sim_time + ros_args(endpoints=[f"udpout:127.0.0.1:{p}" for p in (raw, proxy)]),
                         logs / "bridge.log")]
    for p in procs:
        request.addfinalizer(p.stop)
    probe = Probe("estimate_loop_probe")
    probe.listen(Odometry, EST.topic("odom_estimate").resolved)
    probe.listen(DiagnosticArray, "/diagnostics", 100)
    gcs = GroundStation(raw)
    assert gcs.wait_heartbeat(60) is not None, procs[-1].output()
    yield {"procs": procs, "probe": probe, "gcs": gcs, "proxy_port": proxy}
    gcs.close()
    probe.destroy()


def set_parameter(probe, node, name, value):
    from rcl_interfaces.msg import Parameter
    from rcl_interfaces.srv import SetParameters

    req = SetParameters.Request(parameters=[Parameter(name=name, value=parameter_value(value))])
    result = probe.call(SetParameters, f"/aerostat/{node}/set_parameters", req).results[0]
    assert result.successful, result.reason


class Texts:
    """The STATUSTEXTs a ground station received, each long one's chunks joined."""

    def __init__(self, gcs):
        self.gcs, self.seen, self.chunks = gcs, [], {}

    def wait(self, needle, timeout):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            m = self.gcs.wait("STATUSTEXT", 0.5)
            if m is None:
                continue
            if m.id == 0:
                self.seen.append(m.text)
            else:
                self.chunks[m.id] = self.chunks.get(m.id, "") + m.text
            if any(needle in t for t in self.seen + list(self.chunks.values())):
                return True
        return False


def set_mode(gcs, mode):
    return gcs.command(mav.MAV_CMD_DO_SET_MODE, 1, NUMBER_OF_NAV[mode], timeout=10.0)


def loiter_once_the_position_is_good(gcs, timeout=30.0):
    """LOITER, asked again until the bridge has the estimator's word that the position is good (its status comes
    once a second, the EKF_STATUS_REPORT's flags may be ahead of it)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if set_mode(gcs, NavMode.LOITER).result == mav.MAV_RESULT_ACCEPTED:
            return True
        time.sleep(0.5)
    return False


def test_the_ground_station_sees_the_estimate_its_flags_and_the_truth_beside_it(loop):
    gcs, probe = loop["gcs"], loop["probe"]
    ekf = gcs.wait("EKF_STATUS_REPORT", 30, lambda m: m.flags & mav.EKF_POS_HORIZ_ABS)
    assert ekf is not None and ekf.flags & mav.EKF_ATTITUDE and not ekf.flags & mav.EKF_UNINITIALIZED
    assert 0.0 <= ekf.pos_horiz_variance < 1.0 and 0.0 <= ekf.velocity_variance < 1.0
    est = gcs.wait("ESTIMATOR_STATUS", 10)
    assert est.flags & mav.ESTIMATOR_POS_HORIZ_ABS and 0.1 < est.pos_horiz_accuracy < 5.0
    truth, estimate = gcs.wait("SIM_STATE", 10), gcs.wait("GLOBAL_POSITION_INT", 10)
    assert truth is not None and estimate is not None
    north_m = (estimate.lat - truth.lat_int) * 1e-7 * 111_000.0
    assert 0.0 < abs(north_m) < 10.0                                # the estimate, not the truth, within metres
    status = gcs.wait("SYS_STATUS", 10, lambda m: m.onboard_control_sensors_health & mav.MAV_SYS_STATUS_AHRS)
    assert status is not None
    for node in ("aerostat_controller", "aerostat_mavlink_bridge"):
        assert probe.wait_for(lambda: diagnostic_values(probe, node).get("state_source") == "estimate", 10), node


def test_an_outage_trips_the_ekf_failsafe_and_the_fix_brings_the_position_modes_back(loop, tmp_path):
    gcs, probe = loop["gcs"], loop["probe"]
    texts = Texts(gcs)
    proxy = MavProxy(loop["proxy_port"], tmp_path)
    assert proxy.wait_log("Detected vehicle 1:1"), proxy.text()
    assert gcs.wait("EKF_STATUS_REPORT", 30, lambda m: m.flags & mav.EKF_POS_HORIZ_ABS) is not None
    assert gcs.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1, timeout=10.0).result == mav.MAV_RESULT_ACCEPTED
    assert loiter_once_the_position_is_good(gcs)
    set_parameter(probe, "aerostat_estimator", "horizontal_sigma_limit_m", 1.5)   # trips within ~20 s of coasting
    set_parameter(probe, "aerostat_sim", "gnss_fault_duration_s", 300.0)     # ended below, once checked
    set_parameter(probe, "aerostat_sim", "gnss_fault", "dropout")
    try:
        # the texts first: a wait for another message drops the texts that come meanwhile, and the failsafe may
        # trip within seconds (~15-20 s of sim time coasting)
        assert texts.wait("EKF failsafe", 80)
        coasting = gcs.wait("EKF_STATUS_REPORT", 15, lambda m: m.flags & mav.EKF_CONST_POS_MODE)
        assert coasting is not None                    # still coasting: the dropout goes on
        assert proxy.wait_log("EKF failsafe"), proxy.text()                   # MAVProxy shows it too
        hb = gcs.wait("HEARTBEAT", 10, lambda m: m.custom_mode == NUMBER_OF_NAV[NavMode.LAND]
                      and not m.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)         # LAND: disarmed, afloat
        assert hb is not None
        lost = gcs.wait("EKF_STATUS_REPORT", 5)
        assert not lost.flags & mav.EKF_POS_HORIZ_ABS and lost.flags & mav.EKF_POS_VERT_ABS
        assert set_mode(gcs, NavMode.LOITER).result == mav.MAV_RESULT_DENIED
        assert texts.wait("needs a position (position estimate not good enough", 5)
        set_parameter(probe, "aerostat_sim", "gnss_fault", "")                   # the fix comes back
        back = gcs.wait("EKF_STATUS_REPORT", 120, lambda m: m.flags & mav.EKF_POS_HORIZ_ABS
                        and not m.flags & mav.EKF_CONST_POS_MODE)
        assert back is not None
        assert loiter_once_the_position_is_good(gcs)
        assert gcs.wait("HEARTBEAT", 5, lambda m: m.custom_mode == NUMBER_OF_NAV[NavMode.LOITER]) is not None
        # the probe has not been spun while the ground station was read: wait for a status after the fix's return
        assert probe.wait_for(lambda: diagnostic_values(probe, "aerostat_estimator").get("gnss_fresh") == "true", 10)
        assert math.isfinite(float(diagnostic_values(probe, "aerostat_estimator")["horizontal_sigma_m"]))
    finally:
        proxy.stop()
        set_parameter(probe, "aerostat_sim", "gnss_fault", "")
        set_parameter(probe, "aerostat_estimator", "horizontal_sigma_limit_m", 5.0)
        set_mode(gcs, NavMode.MANUAL)
