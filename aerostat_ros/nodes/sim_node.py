"""aerostat_sim: the real-time ROS 2 node over the simulation engine.

A thin adapter: names, types, frames and QoS come from msg_schemas/aerostat_sim.yaml; the physics, the
actuators, the watchdog and the command checks live in aerostat_ros.sim.engine; frame conversions in
aerostat_ros.frames.  Time: the engine integrates on its own fixed step; a wall-clock timer paces it at
real_time_factor (0 = as fast as it can); in lock-step mode only the step service advances it.  Every
message is stamped with sim time.
"""

from __future__ import annotations

import math
import sys

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from aerostat_ros import contract, frames
from aerostat_ros.model.errors import ModelFault
from aerostat_ros.model.params import ParameterError
from aerostat_ros.nodes.common import (B, D, FRAME_PARAMETERS, I, MODEL_PARAMETERS, ThrottledLog, declare_parameters,
                                       model_params_of, prefixed, qos_of, request_age_s, run_node, seconds_of, stamp_of,
                                       vehicle_name)
from aerostat_ros.model.state import (AUX_AERO_FORCE, AUX_AERO_MOMENT, AUX_LZ, AUX_TENSION, AUX_SLING_FORCE, AUX_SLING_MOMENT, LX,
                                      LX_DOT, LY, LY_DOT, PHI, POSITION, PSI, RATES, THETA, VELOCITY)
from aerostat_ros.sim.engine import CommandRejected, SimEngine
from aerostat_ros.sim.pacing import Pacer

COVARIANCE = 1e-9     # small non-zero diagonal: this is ground truth
CONTROLLER_RESEND_S = 0.2    # controller lock-step: the awaited frame is sent again this often (wall time)
MIN_REAL_TIME_FACTOR = 1e-3   # below it (other than 0, as fast as possible) sim time would all but stop


# name: (default, type, description, low, high, read_only)
PARAMETERS = {
    "physics_rate_hz": (200.0, D, "RK4 step rate, Hz (sim time)", 10.0, 5000.0, True),
    "publish_rate_hz": (50.0, D, "output publishing rate, Hz (sim time)", 0.1, 1000.0, False),
    "real_time_factor": (1.0, D, "sim seconds per wall second; 0 = as fast as possible", 0.0, 10000.0, False),
    "lockstep": (False, B, "advance only on the step service", None, None, False),
    "lockstep_steps": (1, I, "physics steps per step-service call (at most MAX_LOCKSTEP_STEPS: one call stays "
                             "under about half a second of wall time)", 1, 10_000, False),
    "command_timeout_s": (0.5, D, "sim seconds without a command before thrust goes to zero", 0.01, 3600.0, False),
    "publish_clock": (True, B, "publish /clock with sim time", None, None, True),
    "clock_rate_hz": (100.0, D, "/clock rate, Hz of sim time (at most physics_rate_hz; in lock-step modes /clock "
                                "goes out every physics step)", 1.0, 5000.0, True),
    "controller_lockstep": (False, B, "wait for the controller: after each published frame advance only once a "
                                      "thruster command stamped at or after it has arrived (or the timeout)",
                            None, None, False),
    "controller_timeout_s": (1.0, D, "wall seconds a controller lock-step frame waits for its command before it "
                                     "goes on with the last one (counted)", 0.001, 60.0, False),
    "max_request_age_s": (2.0, D, "arm and reset requests older than this (sent, then not served in time: the sender has "
                                  "given up on them) are refused", 0.1, 60.0, False),
    "start_armed": (False, B, "armed at start and after reset (disarmed: zero thrust)", None, None, True),
    **FRAME_PARAMETERS,
    **MODEL_PARAMETERS,
}


class AerostatSimNode(Node):
    def __init__(self, **kwargs):
        self.contract = contract.load("aerostat_sim")
        super().__init__(self.contract.node, namespace=contract.DEFAULT_NAMESPACE, **kwargs)
        p = declare_parameters(self, PARAMETERS)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        model_params = model_params_of(p)
        self.params = model_params
        self.engine = SimEngine(model_params, p["physics_rate_hz"], p["command_timeout_s"],
                                start_armed=p["start_armed"])
        for name in ("publish_rate_hz", "real_time_factor"):
            reason = self._refusal(name, p[name])
            if reason:
                raise ParameterError(name, reason)
        self.publish_rate_hz = p["publish_rate_hz"]
        self.pacer = Pacer(self.engine.dt, p["real_time_factor"])
        self.lockstep = p["lockstep"]
        self.lockstep_steps = p["lockstep_steps"]
        self.clock_rate_hz = min(p["clock_rate_hz"], 1.0 / self.engine.dt)
        self.controller_lockstep = p["controller_lockstep"]
        self.controller_timeouts = 0
        self._awaiting_s = None          # controller lock-step: the frame (sim time) whose command is awaited
        self._awaiting_since = 0.0
        self.publish_clock = p["publish_clock"]

        t = self.contract.topics
        self.frame_prefix = p["frame_prefix"]
        self.frame_world = prefixed(self.frame_prefix, self.contract.frames["world"])
        self.frame_body = prefixed(self.frame_prefix, self.contract.frames["body"])
        self.pubs = {key: self.create_publisher(topic.msg_class, topic.name, qos_of(topic))
                     for key, topic in t.items()
                     if topic.direction == "publish" and (key != "clock" or self.publish_clock)}
        cmd = t["thruster_command"]
        self.create_subscription(cmd.msg_class, cmd.name, self._on_command, qos_of(cmd))
        s = self.contract.services
        self.reset_service = self.create_service(s["reset"].srv_class, s["reset"].name, self._on_reset)
        self.create_service(s["pause"].srv_class, s["pause"].name, self._on_pause)
        self.arm_service = self.create_service(s["arm"].srv_class, s["arm"].name, self._on_arm)
        self.create_service(s["step"].srv_class, s["step"].name, self._on_step)
        self._make_messages()

        self.throttled = ThrottledLog(self.get_logger())
        self._reported_fault = None
        self._held_published_s = -math.inf
        self._status_sent = {}
        # the sim keeps its own pace on the wall clock whatever use_sim_time says: it is the source of /clock
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.timer = self.create_timer(self.pacer.tick_period_s(), self._on_tick, clock=self.steady)
        self.create_timer(1.0, self._publish_diagnostics, clock=self.steady)
        self._publish_outputs()
        self.get_logger().info(
            f"aerostat_sim: {1.0 / self.engine.dt:g} Hz physics, {self.publish_rate_hz:g} Hz publishing, "
            f"real_time_factor {self.pacer.real_time_factor:g}{', lock-step' if self.lockstep else ''}")

    # --- parameters ---------------------------------------------------------------------------------------
    def _on_set_parameters(self, changes):
        for prm in changes:
            reason = self._refusal(prm.name, prm.value)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        for prm in changes:
            if prm.name == "publish_rate_hz":
                self.publish_rate_hz = prm.value
            elif prm.name == "real_time_factor":
                self.pacer.set_real_time_factor(prm.value, self.engine.steps)
                self._reset_timer()
            elif prm.name == "lockstep":
                self.lockstep = prm.value
                self._anchor()
            elif prm.name == "lockstep_steps":
                self.lockstep_steps = prm.value
            elif prm.name == "controller_lockstep":
                self.controller_lockstep = prm.value
                self._awaiting_s = None
                self._anchor()
            elif prm.name == "command_timeout_s":
                self.engine.command_timeout_s = prm.value
        return SetParametersResult(successful=True)

    def _refusal(self, name, value):
        """Why a value the descriptor's range lets through is still refused ('' when it is fine)."""
        if name == "publish_rate_hz" and value > 1.0 / self.engine.dt:
            return f"publish_rate_hz must not exceed physics_rate_hz ({1.0 / self.engine.dt:g})"
        if name == "real_time_factor" and 0.0 < value < MIN_REAL_TIME_FACTOR:
            return f"real_time_factor: 0 (as fast as possible) or {MIN_REAL_TIME_FACTOR:g}..10000, got {value:g}"
        return ""

    # --- time (the pace itself is aerostat_ros.sim.pacing) -----------------------------------------------------
    def _reset_timer(self):
        self.timer.cancel()
        self.destroy_timer(self.timer)
        self.timer = self.create_timer(self.pacer.tick_period_s(), self._on_tick, clock=self.steady)

    def _anchor(self):
        self.pacer.anchor(self.engine.steps)

    def _on_tick(self):
        if self.controller_lockstep and not self.lockstep and not self.engine.paused and self.engine.fault is None:
            self._controller_tick()
        elif self.lockstep or self.engine.paused or self.engine.fault is not None:
            self._anchor()
            if not self.lockstep:
                self._publish_held()
        else:
            self.pacer.tick(self.engine.steps, self._advance, self._steps_per_publish())
        self._check_fault()

    def _publish_held(self):
        """Paused or faulted, the state does not move, but it is still published at the publishing rate (of wall
        time, sim time standing still), so subscribers see a live simulator holding its state, not silence."""
        now = self.steady.now().nanoseconds * 1e-9
        if now - self._held_published_s >= 1.0 / self.publish_rate_hz:
            self._held_published_s = now
            self._publish_outputs()

    def _steps_per_publish(self):
        return max(1, int(round(1.0 / (self.publish_rate_hz * self.engine.dt))))

    def _steps_per_clock(self):
        return max(1, int(round(1.0 / (self.clock_rate_hz * self.engine.dt))))

    def _advance(self, n):
        """Step up to n, never past the next publishing or /clock instant, and publish what is due there."""
        per, per_clock = self._steps_per_publish(), self._steps_per_clock()
        steps = self.engine.steps
        done = self.engine.step(min(n, per - steps % per, per_clock - steps % per_clock))
        if done and self.engine.steps % per == 0:
            self._publish_outputs()
        elif done and self.engine.steps % per_clock == 0:
            self._publish_clock()
        return done

    # --- controller lock-step: the sim waits for the controller (as PX4 SITL's lock-step with Gazebo) --------------
    def _controller_frame(self):
        """Advance one publishing period and publish the frame; then wait for a command stamped at or after it."""
        per = self._steps_per_publish()
        target = self.engine.steps + (per - self.engine.steps % per)
        while self.engine.steps < target:
            if not self.engine.step(1):
                break
            if self.engine.steps < target:
                self._publish_clock()               # every physics step, in lock-step
        self._publish_outputs()
        self._awaiting_s = self.engine.t_s
        self._awaiting_since = self.steady.now().nanoseconds * 1e-9

    def _controller_tick(self):
        """From the timer: start, re-send the awaited frame now and then (a controller that joins late sees it),
        or give up waiting after controller_timeout_s (counted)."""
        if self._awaiting_s is None and self.engine.steps == 0:
            self._awaiting_s, self._awaiting_since = 0.0, self.steady.now().nanoseconds * 1e-9   # the first frame
            self._publish_outputs()
            return
        if self._awaiting_s is not None:
            now = self.steady.now().nanoseconds * 1e-9
            waited = now - self._awaiting_since
            if waited < self.get_parameter("controller_timeout_s").value:
                if now - self._held_published_s >= CONTROLLER_RESEND_S:
                    self._held_published_s = now
                    self._publish_outputs()         # the same frame again: same stamp, same state
                return
            self.controller_timeouts += 1
            self.throttled.warning("controller", f"no command stamped >= {self._awaiting_s:.3f} s within "
                                                 f"controller_timeout_s ({self.controller_timeouts} so far): going "
                                                 "on with the last one")
        self._controller_frame()

    def _command_arrived(self, stamp_s):
        if self._awaiting_s is not None and stamp_s >= self._awaiting_s - 1e-9:
            self._awaiting_s = None
            if self.controller_lockstep and not self.engine.paused and self.engine.fault is None:
                self._controller_frame()            # at once: the round trip sets the pace

    def _publish_status(self):
        """The typed, latched status topics (armed, fault), each published when it changes."""
        e = self.engine
        fault = str(e.fault) if e.fault is not None else ""
        if e.armed != self._status_sent.get("armed"):
            self._status_sent["armed"] = e.armed
            self.m_armed.data = bool(e.armed)
            self.pubs["armed"].publish(self.m_armed)
        if fault != self._status_sent.get("fault"):
            self._status_sent["fault"] = fault
            self.m_fault.data = fault
            self.pubs["fault"].publish(self.m_fault)

    def _check_fault(self):
        self._publish_status()
        fault = self.engine.fault
        if fault is not None and fault is not self._reported_fault:
            self._reported_fault = fault
            self.get_logger().error(f"model fault, holding the last good state until reset: {fault}")
            self._publish_diagnostics()

    # --- commands and services ----------------------------------------------------------------------------
    def _on_command(self, msg):
        try:
            self.engine.command(msg.name, msg.position, msg.effort)
            self._command_arrived(seconds_of(msg.header.stamp))
        except CommandRejected as exc:
            self.throttled.warning("command", f"thruster command rejected ({self.engine.counters.commands_rejected}"
                                            f" so far), keeping the last good one: {exc}")
        except Exception as exc:  # noqa: BLE001 - the node never dies from input it receives
            self.throttled.warning("command", f"thruster command could not be read: {exc!r}")

    def _on_reset(self, request, response):
        if self._too_old(self.reset_service, "reset", response):
            return response
        self.engine.reset()
        self._reported_fault = None
        self._publish_status()
        self._anchor()
        self._publish_outputs()
        response.success, response.message = True, "reset to the initial state"
        self.get_logger().info("reset to the initial state")
        return response

    def _on_pause(self, request, response):
        self.engine.paused = bool(request.data)
        self._anchor()
        response.success = True
        response.message = "paused" if self.engine.paused else "running"
        return response

    def _too_old(self, service, what, response):
        """True (and the response filled) for a request that waited longer than max_request_age_s."""
        age = request_age_s(service)
        limit = self.get_parameter("max_request_age_s").value
        if age <= limit:
            return False
        response.success = False
        response.message = (f"{what} request sent {age:.1f} s ago (more than max_request_age_s = {limit:g} s): "
                            "ignored, its sender has given up on it")
        self.get_logger().warning(response.message)
        return True

    def _on_arm(self, request, response):
        if self._too_old(self.arm_service, "arm" if request.data else "disarm", response):
            return response
        self.engine.armed = bool(request.data)
        self._publish_status()
        response.success = True
        response.message = "armed" if self.engine.armed else "disarmed: thrust held at zero"
        self.get_logger().info(response.message)
        return response

    def _on_step(self, request, response):
        if not self.lockstep:
            response.success, response.message = False, "not in lock-step mode (set parameter lockstep:=true)"
            return response
        if self.engine.fault is not None:
            self._publish_outputs()              # the held state, flagged, for a controller waiting on it
            response.success, response.message = False, f"model fault, reset first: {self.engine.fault}"
            return response
        done = 0
        for _ in range(self.lockstep_steps):       # /clock every physics step, the outputs at the end
            if not self.engine.step(1):
                break
            done += 1
            if done < self.lockstep_steps:
                self._publish_clock()
        self._publish_outputs()
        self._check_fault()
        ok = done == self.lockstep_steps
        response.success = ok
        response.message = (f"stepped {done} to t = {self.engine.t_s:.6f} s" if ok
                            else f"stepped {done} of {self.lockstep_steps}: "
                                 f"{'paused' if self.engine.paused else self.engine.fault}")
        return response

    # --- outputs ------------------------------------------------------------------------------------------
    def _make_messages(self):
        t = self.contract.topics
        self.m_odom = t["odom"].msg_class()
        fp = self.frame_prefix
        self.m_odom.header.frame_id = prefixed(fp, t["odom"].frame)
        self.m_odom.child_frame_id = prefixed(fp, t["odom"].child_frame)
        cov = np.zeros(36)
        cov[::7] = COVARIANCE
        self.m_odom.pose.covariance = cov.tolist()
        self.m_odom.twist.covariance = cov.tolist()
        self.m_offset = t["nacelle_offset"].msg_class()
        self.m_offset.header.frame_id = prefixed(fp, t["nacelle_offset"].frame)
        self.m_swing = t["nacelle_joint_states"].msg_class()
        self.m_swing.header.frame_id = prefixed(fp, t["nacelle_joint_states"].frame)
        self.m_swing.name = list(t["nacelle_joint_states"].joints)
        self.m_wrench = {k: t[k].msg_class() for k in ("thrust_wrench", "aero_wrench", "sling_wrench")}
        for k, m in self.m_wrench.items():
            m.header.frame_id = prefixed(fp, t[k].frame)
        self.m_thrusters = t["thruster_state"].msg_class()
        self.m_thrusters.name = list(t["thruster_state"].joints)
        if "clock" in self.pubs:
            self.m_clock = t["clock"].msg_class()
        self.m_armed = t["armed"].msg_class()
        self.m_fault = t["fault"].msg_class()

    def _publish_outputs(self):
        e = self.engine
        x = e.x
        aux = e.outputs()
        stamp = stamp_of(e.t_s)

        o = self.m_odom
        o.header.stamp = stamp
        # a held state after a model fault is flagged as the sensor messages flag invalid data: covariance[0] = -1
        flag = -1.0 if e.fault is not None else COVARIANCE
        if o.pose.covariance[0] != flag:
            o.pose.covariance[0] = o.twist.covariance[0] = flag
        pos = frames.ned_to_enu(x[POSITION])
        o.pose.pose.position.x, o.pose.pose.position.y, o.pose.pose.position.z = pos.tolist()
        q = frames.attitude_enu_flu(x[PHI], x[THETA], x[PSI])
        ori = o.pose.pose.orientation
        ori.w, ori.x, ori.y, ori.z = q.tolist()
        lin = frames.frd_to_flu(x[VELOCITY])
        ang = frames.frd_to_flu(x[RATES])
        o.twist.twist.linear.x, o.twist.twist.linear.y, o.twist.twist.linear.z = lin.tolist()
        o.twist.twist.angular.x, o.twist.twist.angular.y, o.twist.twist.angular.z = ang.tolist()
        self.pubs["odom"].publish(o)

        lz = aux[AUX_LZ]
        off = frames.frd_to_flu([x[LX], x[LY], e.params.derived.suspension_point_m[2] + lz])
        self.m_offset.header.stamp = stamp
        self.m_offset.vector.x, self.m_offset.vector.y, self.m_offset.vector.z = off.tolist()
        self.pubs["nacelle_offset"].publish(self.m_offset)

        angles, rates = frames.nacelle_swing_angles(x[LX], x[LY], x[LX_DOT], x[LY_DOT], e.params.sling_length_m)
        self.m_swing.header.stamp = stamp
        self.m_swing.position = list(angles)
        self.m_swing.velocity = list(rates)
        self.pubs["nacelle_joint_states"].publish(self.m_swing)

        for key, wrench in (("thrust_wrench", e.wrench),
                            ("aero_wrench", np.r_[aux[AUX_AERO_FORCE], aux[AUX_AERO_MOMENT]]),
                            ("sling_wrench", np.r_[aux[AUX_SLING_FORCE], aux[AUX_SLING_MOMENT]])):
            m = self.m_wrench[key]
            m.header.stamp = stamp
            force, torque = frames.wrench_frd_to_flu(wrench)
            m.wrench.force.x, m.wrench.force.y, m.wrench.force.z = force.tolist()
            m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z = torque.tolist()
            self.pubs[key].publish(m)

        th = self.m_thrusters
        th.header.stamp = stamp
        th.position = e.actuators.tilt_rad.tolist()
        th.velocity = e.actuators.tilt_rate_radps.tolist()
        th.effort = e.actuators.thrust_n.tolist()
        self.pubs["thruster_state"].publish(th)

        self._publish_clock(stamp)

    def _publish_clock(self, stamp=None):
        if "clock" in self.pubs:
            self.m_clock.clock = stamp if stamp is not None else stamp_of(self.engine.t_s)
            self.pubs["clock"].publish(self.m_clock)

    def _publish_diagnostics(self):
        e = self.engine
        msg = self.contract.topic("diagnostics").msg_class()
        msg.header.stamp = stamp_of(e.t_s)
        st = DiagnosticStatus(name="aerostat_sim", hardware_id=vehicle_name(self))
        stale = e.command_stale
        if e.fault is not None:
            st.level, st.message = DiagnosticStatus.ERROR, f"model fault: {e.fault}"
        elif stale:
            st.level, st.message = DiagnosticStatus.WARN, "thruster command stale: thrust zero, tilt held"
        else:
            st.level, st.message = DiagnosticStatus.OK, "running"
        values = {
            "sim_time_s": f"{e.t_s:.6f}",
            "physics_rate_hz": f"{self.pacer.meter.rate_hz:.1f}",
            "physics_rate_setting_hz": f"{1.0 / e.dt:g}",
            "step_overruns": str(self.pacer.overruns),
            "controller_lockstep": str(self.controller_lockstep).lower(),
            "controller_timeouts": str(self.controller_timeouts),
            "command_stale": str(stale).lower(),
            "commands_accepted": str(e.counters.commands_accepted),
            "commands_rejected": str(e.counters.commands_rejected),
            "tension_n": f"{e.aux[AUX_TENSION]:.3f}",
            "tension_margin_n": f"{e.tension_margin_n:.3f}",
            "armed": str(e.armed).lower(),
            "paused": str(e.paused).lower(),
            "fault": str(e.fault) if e.fault is not None else "",
            "faults": str(e.counters.faults),
        }
        st.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        msg.status = [st]
        self.pubs["diagnostics"].publish(msg)


def main(args=None):
    return run_node("aerostat_sim", AerostatSimNode, (ParameterError, OSError, ModelFault), args)


if __name__ == "__main__":
    sys.exit(main())
