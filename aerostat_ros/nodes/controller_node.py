"""aerostat_controller: the reference station-keeping and path-following controller (aerostat_ros.control) as a
ROS 2 node.  An adapter: it turns odometry (the estimator's odom/estimate, or the sim's odom with state_source
truth) and the nacelle's swing into the controller's state, setpoints into its setpoints, and its wrench into a
request for the allocator, stamped with the odometry it answers (so it runs in the sim's controller lock-step).
It reads nothing a real vehicle would not have: no true wind.

Modes: idle (the start: it publishes nothing, so a ground station's MANUAL flying is not fought), and the ones a
setpoint selects: a PoseStamped on controller/position_setpoint -> position_hold, a TwistStamped on
controller/velocity_setpoint -> velocity, a Path on controller/path -> path; controller/hold holds where it is,
controller/idle stops.  No odometry for odometry_timeout_s (on the node clock: sim time in a stack): a zero
request and ERROR.
"""

from __future__ import annotations

import math

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node

from aerostat_ros import contract, frames
from aerostat_ros.control.controller import (MAX_PATH_WAYPOINTS, Mode, PathSetpoint, PositionSetpoint,
                                             SetpointRejected, StationKeepingController, VelocitySetpoint)
from aerostat_ros.control.design import design, max_forward_speed
from aerostat_ros.control.params import TABLE, ControllerParams
from aerostat_ros.model.dynamics import Model
from aerostat_ros.model.params import ParameterError
from aerostat_ros.model.state import (EULER, LX, LX_DOT, LY, LY_DOT, POSITION, PSI, RATES, STATE_SIZE, VELOCITY,
                                      WRENCH_FORCE, WRENCH_MOMENT, WRENCH_SIZE)
from aerostat_ros.nodes.diagnostics import diagnostic_status
from aerostat_ros.nodes.guard import ThrottledLog
from aerostat_ros.nodes.node_parameters import CheckedParameters, declare_parameters, model_params_of
from aerostat_ros.nodes.runner import run_node
from aerostat_ros.nodes.topics import checked_subscription, prefixed, qos_of, seconds_of, vehicle_name
from aerostat_ros.parameters.controller import PARAMS

STATE_SOURCES = {"estimate": "odom_estimate", "truth": "odom"}     # state_source -> the odometry topic's key


def path_speed_mps(start_ned_m, waypoints_ned_m, duration_s: float):
    """A path's speed from its stamps: its length, from where the vehicle is through every waypoint, over the last
    pose's stamp less the path's; None (path_speed_mps) when the poses are not stamped later than the path."""
    if not (math.isfinite(duration_s) and duration_s > 0.0) or not waypoints_ned_m:
        return None
    points = np.vstack([np.asarray(start_ned_m, dtype=float), np.asarray(waypoints_ned_m, dtype=float)])
    length = float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))
    return length / duration_s if length > 0.0 else None


class ControllerNode(CheckedParameters, Node):
    """aerostat_controller: odometry and setpoints in, a wrench request stamped like the odometry out."""
    def __init__(self, **kwargs):
        self.contract = contract.load("aerostat_controller")
        super().__init__(self.contract.node, namespace=contract.DEFAULT_NAMESPACE, **kwargs)
        p = declare_parameters(self, PARAMS)
        self.state_source = p["state_source"]
        self.model_params = model_params_of(p)
        try:
            self.params = ControllerParams.from_dict({k: p[k] for k in TABLE})
        except ValueError as exc:
            raise ParameterError("controller", str(exc)) from None
        model = Model(self.model_params)
        speeds = np.linspace(0.0, max_forward_speed(model, p["max_forward_force_n"]), p["schedule_points"])
        self.controller = StationKeepingController(design(model, speeds), self.params)
        self.add_on_set_parameters_callback(self._on_set_parameters)

        t = self.contract.topics
        self.frame_world = prefixed(p["frame_prefix"], self.contract.frames["world"])
        self.frame_body = prefixed(p["frame_prefix"], self.contract.frames["body"])
        req = t["wrench_request"]
        self.pub_request = self.create_publisher(req.msg_class, req.name, qos_of(req))
        self.pub_diag = self.create_publisher(t["diagnostics"].msg_class, t["diagnostics"].name,
                                              qos_of(t["diagnostics"]))
        for key, handler in (("nacelle_joint_states", self._on_swing), ("achieved", self._on_achieved),
                             (STATE_SOURCES[self.state_source], self._on_odom),
                             ("position_setpoint", self._on_position),
                             ("velocity_setpoint", self._on_velocity), ("path", self._on_path)):
            topic = t[key]
            checked_subscription(self, topic, handler, self._refused, key)
        s = self.contract.services
        self.create_service(s["hold"].srv_class, s["hold"].name, self._on_hold)
        self.create_service(s["idle"].srv_class, s["idle"].name, self._on_idle)
        self.m_request = req.msg_class()
        self.m_request.header.frame_id = self.frame_body

        self.throttled = ThrottledLog(self.get_logger())
        self.x = None                        # the last state estimate (16, NED/FRD)
        self.odom_stamp_s = None
        self.odom_arrival_s = None           # when it arrived, on the node clock
        self.sling = np.zeros(4)             # lx, ly, lx_dot, ly_dot from the swing angles
        self.achieved = None
        self.pending = None                  # (stamp s, state, stamp) of odometry waiting for its swing, achieved
        self.swing_stamp_s = self.achieved_stamp_s = self.request_stamp_s = None
        self.last = None                     # the last ControlOutput
        self.counts = {"setpoints_accepted": 0, "setpoints_rejected": 0, "odometry_rejected": 0,
                       "odometry_without_state": 0, "odometry_unpaired": 0,
                       "stale_zero_requests": 0, "requests": 0, "path_resends": 0}
        self.last_path = None                # (stamp sec, nanosec, PathSetpoint) of the path last taken
        self.stale = False
        self.create_timer(1.0 / p["stale_check_rate_hz"], self._check_stale)
        self.create_timer(1.0, self._publish_diagnostics)
        self.get_logger().info(f"aerostat_controller: gain schedule over 0..{speeds[-1]:.2f} m/s "
                               f"({len(speeds)} trims), idle until a setpoint arrives")

    # --- parameters ---------------------------------------------------------------------------------------
    def _on_set_parameters(self, changes):
        values = {prm.name: prm.value for prm in changes if prm.name in TABLE}
        if values:
            current = {k: getattr(self.controller.params, k) for k in TABLE}
            try:
                new = ControllerParams.from_dict({**current, **values})
            except ValueError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
            self.controller.params = self.params = new
        return SetParametersResult(successful=True)

    # --- inputs -------------------------------------------------------------------------------------------
    def _refused(self, key, exc):
        name = ("odometry_rejected" if key in ("odom", "odom_estimate", "nacelle_joint_states", "achieved")
                else "setpoints_rejected")
        self.counts[name] += 1
        self.throttled.warning(key, f"{key} refused ({self.counts[name]} {name.replace('_', ' ')} so far), "
                                    f"keeping the last good one: {exc}")

    def _check_frame(self, msg):
        if msg.header.frame_id not in ("", self.frame_world):
            raise SetpointRejected(f"frame_id {msg.header.frame_id!r}: setpoints are in {self.frame_world!r} (ENU)")

    def _on_odom(self, msg):
        if msg.pose.covariance[0] < 0.0:              # no state (the estimator aligning, the sim faulted)
            self._no_state(msg)
            return
        p, o = msg.pose.pose.position, msg.pose.pose.orientation
        lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
        values = [p.x, p.y, p.z, o.w, o.x, o.y, o.z, lin.x, lin.y, lin.z, ang.x, ang.y, ang.z]
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f"odometry not finite: {values}")
        stamp = seconds_of(msg.header.stamp)
        if not (math.isfinite(stamp) and stamp >= 0):
            raise ValueError(f"odometry stamp {stamp} s")
        pos, q, _, vel_frd, rates = frames.odometry_to_ned([p.x, p.y, p.z], [o.w, o.x, o.y, o.z],
                                                          [lin.x, lin.y, lin.z], [ang.x, ang.y, ang.z])
        if not 0.5 < float(np.linalg.norm([o.w, o.x, o.y, o.z])) < 2.0:
            raise ValueError("odometry orientation is not a rotation")
        x = np.zeros(STATE_SIZE)
        x[POSITION], x[VELOCITY], x[RATES] = pos, vel_frd, rates
        x[EULER] = frames.euler_zyx_from_quat(q / np.linalg.norm(q))
        self.odom_arrival_s = self._now_s()
        self.stale = False
        if self.pending is not None:                  # its swing or achieved wrench never came: go on without
            self.counts["odometry_unpaired"] += 1
            self._answer()
        self.pending = (stamp, x, msg.header.stamp)
        self._answer_when_ready()

    def _answer_when_ready(self):
        """Answer the pending odometry once its frame's swing and the achieved wrench of the last request are in
        (each only once its topic has been heard): whatever order the topics arrive in, the same inputs give the
        same answer, so the lock-step stays repeatable."""
        if self.pending is None:
            return
        stamp = self.pending[0]
        if self.swing_stamp_s is not None and self.swing_stamp_s < stamp - 1e-9:
            return
        if (self.achieved_stamp_s is not None and self.request_stamp_s is not None
                and self.achieved_stamp_s < self.request_stamp_s - 1e-9):
            return
        self._answer()

    def _answer(self):
        stamp, x, stamp_msg = self.pending
        self.pending = None
        x[LX], x[LY], x[LX_DOT], x[LY_DOT] = self.sling
        self.x, self.odom_stamp_s = x, stamp
        if self.controller.mode == Mode.IDLE:
            return
        self.last = self.controller.update(stamp, x, self.achieved)
        self._publish(self.last.wrench_frd, stamp_msg)

    def _no_state(self, msg):
        """Odometry flagged as holding no state: counted; a zero request stamped like it (the lock-step's answer)
        unless idle, and the last state kept."""
        stamp = seconds_of(msg.header.stamp)
        if not (math.isfinite(stamp) and stamp >= 0):
            raise ValueError(f"odometry stamp {stamp} s")
        self.counts["odometry_without_state"] += 1
        self.odom_arrival_s = self._now_s()
        self.stale = False
        if self.controller.mode != Mode.IDLE:
            self._publish(np.zeros(WRENCH_SIZE), msg.header.stamp)

    def _on_swing(self, msg):
        if len(msg.position) != 2 or len(msg.velocity) != 2:
            raise ValueError(f"swing needs 2 angles and 2 rates, got {len(msg.position)} and {len(msg.velocity)}")
        vals = [float(v) for v in list(msg.position) + list(msg.velocity)]
        if not all(math.isfinite(v) and abs(v) < 100.0 for v in vals):
            raise ValueError(f"swing not finite or beyond +-100: {vals}")
        self.sling = np.array(frames.sling_from_swing_angles(*vals, self.model_params.sling_length_m))
        self.swing_stamp_s = seconds_of(msg.header.stamp)
        self._answer_when_ready()

    def _on_achieved(self, msg):
        f, m = msg.wrench.force, msg.wrench.torque
        vals = [f.x, f.y, f.z, m.x, m.y, m.z]
        if not all(math.isfinite(v) and abs(v) < 1e7 for v in vals):
            raise ValueError(f"achieved wrench not finite or huge: {vals}")
        self.achieved = frames.wrench_flu_to_frd(vals[:3], vals[3:])
        self.achieved_stamp_s = seconds_of(msg.header.stamp)
        self._answer_when_ready()

    def _on_position(self, msg):
        self._check_frame(msg)
        p, o = msg.pose.position, msg.pose.orientation
        q = [o.w, o.x, o.y, o.z]
        heading = None
        if any(q):
            if not all(math.isfinite(v) for v in q) or not 0.5 < float(np.linalg.norm(q)) < 2.0:
                raise SetpointRejected(f"orientation {q} is not a rotation (all zero: keep the heading)")
            qn = frames.q_ned_frd_from_enu_flu(np.asarray(q) / np.linalg.norm(q))
            heading = float(frames.euler_zyx_from_quat(qn)[2])
        sp = PositionSetpoint(tuple(frames.enu_to_ned([p.x, p.y, p.z]).tolist()), heading)
        same = self.controller.mode == Mode.POSITION_HOLD and self.controller.setpoint == sp
        self.controller.set_position(sp, self.x)
        self._accepted(None if same else "holding position ({:.2f}, {:.2f}, {:.2f}) m NED".format(*sp.position_ned_m))

    def _on_velocity(self, msg):
        self._check_frame(msg)
        v, w = msg.twist.linear, msg.twist.angular
        sp = VelocitySetpoint(tuple(frames.enu_to_ned([v.x, v.y, v.z])), -float(w.z))   # ENU yaw rate -> NED
        self.controller.set_velocity(sp)
        self._accepted(None)

    def _on_path(self, msg):
        self._check_frame(msg)
        if self.x is None:
            raise SetpointRejected("a path needs odometry first (it starts from where the vehicle is)")
        if len(msg.poses) > MAX_PATH_WAYPOINTS:       # before converting them: a huge path costs nothing
            raise SetpointRejected(f"a path has at most {MAX_PATH_WAYPOINTS} poses, got {len(msg.poses)}")
        waypoints = tuple(tuple(frames.enu_to_ned([ps.pose.position.x, ps.pose.position.y, ps.pose.position.z]))
                          for ps in msg.poses)
        start_s = seconds_of(msg.header.stamp)
        end_s = seconds_of(msg.poses[-1].header.stamp) if msg.poses else start_s
        key = (msg.header.stamp.sec, msg.header.stamp.nanosec, end_s, waypoints)
        if key == self.last_path:                # the same path again, same stamps: a resend, not a new leg
            self.counts["path_resends"] += 1
            return
        sp = PathSetpoint(waypoints, path_speed_mps(self.x[POSITION], waypoints, end_s - start_s))
        self.last_path = key
        self.controller.set_path(sp, self.x)
        speed = f"{sp.speed_mps:.2f} m/s" if sp.speed_mps is not None else "path_speed_mps"
        self._accepted(f"flying a path of {len(sp.waypoints_ned_m)} waypoints at {speed}")

    def _accepted(self, text):
        self.counts["setpoints_accepted"] += 1
        if text:
            self.get_logger().info(text)

    def _on_hold(self, request, response):
        if self.x is None:
            response.success, response.message = False, "no odometry yet: nothing to hold"
            return response
        self.controller.set_position(PositionSetpoint(tuple(self.x[POSITION]), float(self.x[PSI])), self.x)
        response.success, response.message = True, "holding the position and heading it has"
        return response

    def _on_idle(self, request, response):
        self.controller.idle()
        response.success, response.message = True, "idle: no wrench requests"
        return response

    # --- outputs ------------------------------------------------------------------------------------------
    def _publish(self, wrench_frd, stamp):
        m = self.m_request
        m.header.stamp = stamp
        force, torque = frames.frd_to_flu(wrench_frd[WRENCH_FORCE]), frames.frd_to_flu(wrench_frd[WRENCH_MOMENT])
        m.wrench.force.x, m.wrench.force.y, m.wrench.force.z = force.tolist()
        m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z = torque.tolist()
        self.pub_request.publish(m)
        self.request_stamp_s = seconds_of(stamp)
        self.counts["requests"] += 1

    def _now_s(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _check_stale(self):
        if self.pending is not None and self._now_s() - self.odom_arrival_s > self.params.odometry_timeout_s / 2:
            self.counts["odometry_unpaired"] += 1    # its swing or achieved wrench is not coming: answer without
            self._answer()
        if self.controller.mode == Mode.IDLE:
            return
        age = math.inf if self.odom_arrival_s is None else self._now_s() - self.odom_arrival_s
        if age > self.params.odometry_timeout_s:
            if not self.stale:
                self.get_logger().error(f"odometry stale ({age:.2f} s old): zero wrench request, the integrators "
                                        "held")
            self.stale = True
            self.controller.hold()
            self.counts["stale_zero_requests"] += 1
            self._publish(np.zeros(WRENCH_SIZE), self.get_clock().now().to_msg())

    def _publish_diagnostics(self):
        mode = self.controller.mode.value
        if self.stale:
            level, message = "error", "odometry stale: zero wrench request"
        elif self.last is not None and self.last.saturated and mode != "idle":
            level, message = "warn", f"{mode}: request saturated"
        else:
            level, message = "ok", mode
        out = self.last
        values = {"mode": mode, "state_source": self.state_source, "stale": str(self.stale).lower(),
                  "position_error_m": f"{out.position_error_m:.3f}" if out else "",
                  "velocity_error_mps": f"{out.velocity_error_mps:.3f}" if out else "",
                  "saturated": str(bool(out and out.saturated)).lower(),
                  "integrator_n": ", ".join(f"{v:.2f}" for v in out.integrator_n) if out else "",
                  "path_index": str(out.path_index) if out else "-1",
                  **{k: str(v) for k, v in self.counts.items()}}
        st = diagnostic_status("aerostat_controller", vehicle_name(self), level, message, values)
        msg = self.contract.topic("diagnostics").msg_class()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.status = [st]
        self.pub_diag.publish(msg)


def main(args=None):
    return run_node("aerostat_controller", ControllerNode, (ParameterError, ValueError, OSError), args)


if __name__ == "__main__":
    import sys

    sys.exit(main())
