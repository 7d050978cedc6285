"""What the vehicle takes from the simulator (``Vehicle.intake``, mavlink/vehicle.py): each sample checked at the
edge (mavlink/telemetry.py's bounds), the last good one kept, every refusal counted as TelemetryRejected.  The
poses (the one flown on and the truth beside it), the sensors, the estimator's and the loop's status, the thrusters,
the swing, the sling, the wind, the battery and the simulator's fault.  No ROS."""

from __future__ import annotations

from . import mavlink2 as mav
from .battery import check_battery
from .telemetry import (Telemetry, TelemetryRejected, check_pose, check_swing, check_tension, check_thrusters,
                        check_time, check_wind)


class Intake:
    """The take_* methods of the vehicle, over the parts it is given: the telemetry flown on and the truth, the
    sensors', estimator's and loop's telemetry, the navigator (a pose updates it), the counters (a refusal is
    counted), the clock, the status text the ground stations are told, and the battery monitor."""

    def __init__(self, telemetry: Telemetry, truth: Telemetry, sensors, estimator, loop, nav, counters, clock,
                 status_text, battery):
        self.telemetry, self.truth, self.battery = telemetry, truth, battery
        self.sensors, self.estimator, self.loop = sensors, estimator, loop
        self.nav, self.counters, self.clock, self.status_text = nav, counters, clock, status_text

    def _take(self, check, *values):
        try:
            return check(*values)
        except (TelemetryRejected, TypeError, ValueError) as exc:
            self.counters.telemetry_rejected += 1
            raise TelemetryRejected(str(exc)) from None

    def take_sensor(self, what: str, *values):
        """A sensor reading or status: ``what`` names the SensorTelemetry method (take_imu, take_gnss, ...);
        TelemetryRejected, counted, if it breaks a bound."""
        self._take(getattr(self.sensors, what), *values)

    def _take_pose_into(self, t: Telemetry, *pose):
        """A checked pose (t, position, q, velocity NED, velocity FRD, rates) into ``t``; TelemetryRejected, counted,
        if it breaks a bound."""
        (t.sim_time_s, t.position_ned_m, t.q_ned_frd, t.velocity_ned_mps, t.velocity_frd_mps,
         t.rates_frd_radps) = self._take(check_pose, *pose)
        t.received = True
        t.updated_monotonic = self.clock()

    def take_pose(self, sim_time_s, position_ned_m, q_ned_frd, velocity_ned_mps, velocity_frd_mps,
                  rates_frd_radps):
        """An odometry sample (MAVLink frames), the pose the vehicle flies on."""
        t = self.telemetry
        self._take_pose_into(t, sim_time_s, position_ned_m, q_ned_frd, velocity_ned_mps, velocity_frd_mps,
                             rates_frd_radps)
        self.nav.update(t.sim_time_s, t.position_ned_m, t.euler()[2], t.armed)

    def take_truth(self, *pose):
        """The simulator's true pose (SIM_STATE), as take_pose takes it."""
        self._take_pose_into(self.truth, *pose)

    def take_estimator_status(self, values: dict):
        """The estimator's status (its estimator/status values); TelemetryRejected, counted, if one is bad or the
        estimates it came with say otherwise."""
        self._take(self.estimator.take_status, values)

    def take_loop_status(self, node: str, values: dict):
        """The sim's ('sim') or the controller's ('controller') /diagnostics values: is the loop keeping up
        (mavlink/loop_health.py); TelemetryRejected, counted, if one is bad."""
        self._take(self.loop.take_sim if node == "sim" else self.loop.take_controller, values)

    def take_thrusters(self, sim_time_s, thrust_n, tilt_rad):
        self._take(check_time, sim_time_s)
        self.telemetry.thrust_n, self.telemetry.tilt_rad = self._take(check_thrusters, thrust_n, tilt_rad)

    def take_swing(self, sim_time_s, swing_rad):
        self._take(check_time, sim_time_s)
        self.telemetry.swing_rad = self._take(check_swing, swing_rad)

    def take_sling_force(self, sim_time_s, force_n):
        self._take(check_time, sim_time_s)
        self.telemetry.tension_n = self._take(check_tension, force_n)

    def take_wind(self, sim_time_s, wind_ned_mps):
        """A wind sample (NED): kept, and folded into the running mean and variance WIND_COV reports."""
        t_s = self._take(check_time, sim_time_s)
        self.telemetry.fold_wind(t_s, self._take(check_wind, wind_ned_mps))

    def take_battery(self, sim_time_s, voltage_v, current_a, charge_ah, capacity_ah, soc, cell_v):
        """The sim's battery state (current > 0 charging, as BatteryState); TelemetryRejected, counted, if one value
        is bad."""
        self.battery.take(self._take(check_battery, sim_time_s, voltage_v, current_a, charge_ah, capacity_ah, soc,
                                     cell_v))

    def take_sim_fault(self, cause: str):
        """The simulator's fault ('' when none): a new one goes to every ground station as a CRITICAL
        STATUSTEXT with its cause, its clearing (a reset) as an INFO one."""
        cause = str(cause)
        if cause == self.telemetry.sim_fault:
            return
        if cause:
            self.status_text(f"Simulator fault: {cause}", mav.MAV_SEVERITY_CRITICAL)
        else:
            self.status_text("Simulator fault cleared", mav.MAV_SEVERITY_INFO)
        self.telemetry.sim_fault = cause
