"""aerostat_estimator: the navigation filter of one vehicle (aerostat_ros.estimation) as a ROS 2 node.

An adapter: it turns the sensor topics into the estimator's readings (frames from aerostat_ros.frames, fixes read
about home), and the estimate into odom/estimate (nav_msgs/Odometry with the filter's covariance), the transform
odom -> base_link_estimate on /tf, and its status on /diagnostics.  It publishes once per IMU sample, stamped with
that sample's sim time, so in the controller lock-step the controller answers each frame from the estimate; before
it is aligned, an odometry with no state (covariance[0] = -1), which a controller answers with a zero request.

Every reading the estimator refuses is counted by reason and logged (throttled); the node keeps its last good
estimate and never publishes a non-finite one.  estimator/reset starts it again; so does the node's clock going
back (the sim was reset), never a message's stamp: a reading stamped ahead of the clock is refused.
"""

from __future__ import annotations

import math

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from aerostat_ros import contract, frames
from aerostat_ros.estimation.ekf import FilterConfig
from aerostat_ros.estimation.estimator import Estimator, EstimatorConfig
from aerostat_ros.estimation.feed import FieldSample, GnssFix, ImuSample, PressureSample
from aerostat_ros.model.params import ParameterError, bounded
from aerostat_ros.nodes.diagnostics import diagnostic_status
from aerostat_ros.nodes.guard import ThrottledLog
from aerostat_ros.nodes.node_parameters import CheckedParameters, declare_parameters, model_params_of
from aerostat_ros.nodes.runner import run_node
from aerostat_ros.nodes.topics import checked_subscription, prefixed, qos_of, seconds_of, stamp_of, vehicle_name
from aerostat_ros.param import config_from, replaced
from aerostat_ros.parameters.estimator import PARAMS, RUNTIME

NAVSAT_STATUS_NO_FIX = -1
COVARIANCE_TYPE_UNKNOWN = 0
TIME_JUMP_BACK_S = 1.0             # the node's clock this far behind where it was: the sim was reset


def filter_config_of(p: dict, model) -> FilterConfig:
    """The filter's settings from the node's parameters (by the names its fields give, estimation/params.py) and
    the model (its gravity, and its altitude: the NED origin's)."""
    return config_from(FilterConfig, PARAMS, p, gravity_mps2=model.gravity_mps2, altitude_origin_m=model.altitude_m)


def _vec(v) -> tuple:
    return (float(v.x), float(v.y), float(v.z))


def _sigma(*variances) -> float:
    """The largest of the axes' sigmas; NaN (refused by the estimator) when a variance is negative (unknown)."""
    return math.sqrt(max(variances)) if min(variances) >= 0 else math.nan


def _block(c, rows, cols, n=6) -> list:
    """A 3x3 block into an n x n row-major covariance."""
    out = [0.0] * (n * n)
    for i in range(3):
        for j in range(3):
            out[(rows + i) * n + cols + j] = float(c[i, j])
    return out


def in_frame(frame_id: str, handler):
    """``handler`` for readings in ``frame_id`` (the contract's, with the frame prefix) or in none given; one in
    another frame (another vehicle's sensor, a sensor elsewhere) is refused with both names."""
    def checked(msg):
        if msg.header.frame_id not in ("", frame_id):
            raise ValueError(f"frame_id {bounded(repr(msg.header.frame_id), 80)} is not {frame_id!r}")
        handler(msg)
    return checked


class EstimatorNode(CheckedParameters, Node):
    """aerostat_estimator: sensor topics in; odom/estimate, /tf and /diagnostics out."""

    def __init__(self, **kwargs):
        self.contract = contract.load("aerostat_estimator")
        super().__init__(self.contract.node, namespace=contract.DEFAULT_NAMESPACE, **kwargs)
        p = declare_parameters(self, PARAMS)
        self.params = p
        self.model_params = model_params_of(p)
        try:
            self.estimator = Estimator(filter_config_of(p, self.model_params), config_from(EstimatorConfig, PARAMS, p))
        except ValueError as exc:
            raise ParameterError("estimator", str(exc)) from None
        self.home = (p["home_lat_deg"], p["home_lon_deg"], self.model_params.altitude_m)
        self.add_on_set_parameters_callback(self._on_set_parameters)

        t = self.contract.topics
        self.frame_world = prefixed(p["frame_prefix"], self.contract.frames["world"])
        self.frame_estimate = prefixed(p["frame_prefix"], p["child_frame_id"])
        self.pub_odom = self.create_publisher(t["odom_estimate"].msg_class, t["odom_estimate"].name,
                                              qos_of(t["odom_estimate"]))
        self.pub_tf = (self.create_publisher(t["tf"].msg_class, t["tf"].name, qos_of(t["tf"]))
                       if p["publish_tf"] else None)
        self.pub_diag = self.create_publisher(t["diagnostics"].msg_class, t["diagnostics"].name,
                                              qos_of(t["diagnostics"]))
        self.pub_status = self.create_publisher(t["status"].msg_class, t["status"].name, qos_of(t["status"]))
        for key, handler in (("imu", self._on_imu), ("gnss_fix", self._on_fix), ("gnss_velocity", self._on_velocity),
                             ("baro_pressure", self._on_pressure), ("mag_field", self._on_field)):
            topic = t[key]
            checked = in_frame(prefixed(p["frame_prefix"], topic.frame), handler)
            checked_subscription(self, topic, checked, self._refused, key)
        s = self.contract.services["reset"]
        self.create_service(s.srv_class, s.name, self._on_reset)

        self.m_odom = t["odom_estimate"].msg_class()
        self.m_odom.header.frame_id = self.frame_world
        self.m_odom.child_frame_id = self.frame_estimate
        self.m_unaligned = t["odom_estimate"].msg_class()
        self.m_unaligned.header.frame_id, self.m_unaligned.child_frame_id = self.frame_world, self.frame_estimate
        self.m_unaligned.pose.pose.orientation.w = 1.0
        self.m_unaligned.pose.covariance = [-1.0] + [0.0] * 35
        self.m_unaligned.twist.covariance = [-1.0] + [0.0] * 35
        if self.pub_tf is not None:
            from geometry_msgs.msg import TransformStamped
            self.m_tf = t["tf"].msg_class(transforms=[TransformStamped()])
            self.m_tf.transforms[0].header.frame_id = self.frame_world
            self.m_tf.transforms[0].child_frame_id = self.frame_estimate
        self.throttled = ThrottledLog(self.get_logger())
        # (stamp s, position NED, horizontal sigma, vertical sigma) awaiting its velocity
        self.fix = None
        self.clock_s = None                       # the node's clock at the last IMU sample (sim time going back)
        self.velocity = None                # (stamp s, velocity NED, sigma)
        self.counts = {"refused_messages": 0, "unpaired_fixes": 0, "published": 0, "published_unaligned": 0,
                       "not_published_not_finite": 0,
                       "parameters_rejected": 0, "time_jump_resets": 0}
        # the status on the wall clock, as the bridge's freshness check is: a slow or paused sim does not age it
        self.create_timer(1.0 / p["diagnostics_rate_hz"], self._publish_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(f"aerostat_estimator: fusion horizon {p['fusion_delay_s']:g} s behind the IMU, "
                               f"publishing {self.frame_world} -> {self.frame_estimate}; aligning on the first fix")

    # --- parameters ---------------------------------------------------------------------------------------
    def _on_set_parameters(self, changes):
        values = {prm.name: prm.value for prm in changes if prm.name in RUNTIME}
        if not values:
            return SetParametersResult(successful=True)
        est = self.estimator
        try:
            config = replaced(est.config, PARAMS, values)
            gate = float(values.get("innovation_gate", est.nav.config.gate))
            if not (math.isfinite(gate) and gate >= 1.0):
                raise ValueError(f"innovation_gate must be finite and at least 1, got {gate}")
        except (TypeError, ValueError) as exc:
            self.counts["parameters_rejected"] += 1
            return SetParametersResult(successful=False, reason=str(exc))
        est.config = config
        est.nav.config = replaced(est.nav.config, PARAMS, {"innovation_gate": gate})
        return SetParametersResult(successful=True)

    # --- inputs -------------------------------------------------------------------------------------------
    def _refused(self, key, exc):
        self.counts["refused_messages"] += 1
        self.throttled.warning(key, f"{key} refused ({self.counts['refused_messages']} messages refused so far), "
                                    f"keeping the last good estimate: {exc}")

    def _now_s(self):
        ns = self.get_clock().now().nanoseconds
        return ns * 1e-9 if ns > 0 else None          # no clock yet: no future check

    def _add(self, sensor, reading):
        reason = self.estimator.add(sensor, reading, self._now_s())
        if reason:
            raise ValueError(reason)

    def _on_imu(self, msg):
        stamp = seconds_of(msg.header.stamp)
        now = self._now_s()
        # a reset needs the clock itself to go back (the sim was reset): a message's stamp says nothing of it, and
        # a sample stamped ahead of the clock is refused (max_future_s), never believed
        if now is not None and self.clock_s is not None and now < self.clock_s - TIME_JUMP_BACK_S:
            self.counts["time_jump_resets"] += 1
            self.estimator.reset()
            self.get_logger().warning(f"sim time went back ({self.clock_s:.2f} s -> {now:.2f} s): estimator reset, "
                                      "aligning on the next fix")
        if now is not None:
            self.clock_s = now
        a, w = msg.linear_acceleration, msg.angular_velocity
        self._add("imu", ImuSample(stamp, tuple(frames.flu_to_frd(_vec(a)).tolist()),
                                   tuple(frames.flu_to_frd(_vec(w)).tolist())))
        x = self.estimator.estimate()
        if x is None:
            self._publish_unaligned(msg.header.stamp)
        else:
            self._publish(x)

    def _on_fix(self, msg):
        if msg.status.status <= NAVSAT_STATUS_NO_FIX:
            raise ValueError(f"no fix (status {msg.status.status})")
        values = [msg.latitude, msg.longitude, msg.altitude]
        if not (all(math.isfinite(v) for v in values) and abs(msg.latitude) <= 90.0 and abs(msg.longitude) <= 180.0
                and abs(msg.altitude) < 1e6):
            raise ValueError(f"fix not finite or off the Earth: {values}")
        c = msg.position_covariance
        if msg.position_covariance_type == COVARIANCE_TYPE_UNKNOWN:
            raise ValueError("fix without a covariance (type UNKNOWN): its accuracy is needed")
        position = frames.geodetic_to_ned(*values, *self.home)
        self._pair_fix((seconds_of(msg.header.stamp), tuple(position.tolist()), _sigma(c[0], c[4]), _sigma(c[8])),
                       None)

    def _on_velocity(self, msg):
        c = msg.twist.covariance
        velocity = frames.enu_to_ned(_vec(msg.twist.twist.linear))
        self._pair_fix(None, (seconds_of(msg.header.stamp), tuple(velocity.tolist()), _sigma(c[0], c[7], c[14])))

    def _pair_fix(self, fix, velocity):
        """A fix goes in with the velocity of the same stamp (two topics, one reading); one left without its pair
        when a newer stamp comes is counted."""
        if fix is not None:
            if self.fix is not None:
                self.counts["unpaired_fixes"] += 1
            self.fix = fix
        if velocity is not None:
            if self.velocity is not None:
                self.counts["unpaired_fixes"] += 1
            self.velocity = velocity
        if self.fix is None or self.velocity is None:
            return
        if abs(self.fix[0] - self.velocity[0]) > 1e-6:           # keep the newer, wait for its pair
            if self.fix[0] < self.velocity[0]:
                self.fix = None
            else:
                self.velocity = None
            self.counts["unpaired_fixes"] += 1
            return
        (t, position, h, v), (_, velocity_ned, sigma) = self.fix, self.velocity
        self.fix = self.velocity = None
        self._add("gnss", GnssFix(t, position, velocity_ned, h, v, sigma))

    def _on_pressure(self, msg):
        self._add("baro", PressureSample(seconds_of(msg.header.stamp), float(msg.fluid_pressure)))

    def _on_field(self, msg):
        self._add("mag", FieldSample(seconds_of(msg.header.stamp),
                                     tuple(frames.flu_to_frd(_vec(msg.magnetic_field)).tolist())))

    def _on_reset(self, request, response):
        self.estimator.reset()
        self.fix = self.velocity = None
        response.success, response.message = True, "estimator reset: aligning on the next GNSS fix"
        self.get_logger().info(response.message)
        return response

    # --- outputs ------------------------------------------------------------------------------------------
    def _publish(self, x):
        if x is None:
            return
        q_enu = frames.q_enu_flu_from_ned_frd(x.q_ned_frd)
        position = frames.ned_to_enu(x.position_ned_m)
        R = frames.quat_to_matrix(x.q_ned_frd)
        velocity_flu = frames.frd_to_flu(R.T @ x.velocity_ned_mps)
        rates_flu = frames.frd_to_flu(x.rates_frd_radps)
        pose_cov = np.add(_block(frames.covariance_ned_to_enu(x.position_cov), 0, 0),
                          _block(frames.covariance_ned_to_enu(R @ x.attitude_cov @ R.T), 3, 3))
        twist_cov = np.add(_block(frames.covariance_frd_to_flu(R.T @ x.velocity_cov @ R), 0, 0),
                           _block(frames.covariance_frd_to_flu(x.rates_cov), 3, 3))
        numbers = np.concatenate([position, q_enu, velocity_flu, rates_flu, pose_cov, twist_cov])
        if not np.isfinite(numbers).all():
            self.counts["not_published_not_finite"] += 1
            self.throttled.warning("not_finite", "estimate not finite: not published, estimator reset")
            self.estimator.reset()
            return
        m = self.m_odom
        m.header.stamp = stamp_of(x.t_s)
        pose, twist = m.pose.pose, m.twist.twist
        pose.position.x, pose.position.y, pose.position.z = position.tolist()
        pose.orientation.w, pose.orientation.x, pose.orientation.y, pose.orientation.z = q_enu.tolist()
        twist.linear.x, twist.linear.y, twist.linear.z = velocity_flu.tolist()
        twist.angular.x, twist.angular.y, twist.angular.z = rates_flu.tolist()
        m.pose.covariance = pose_cov.tolist()
        m.twist.covariance = twist_cov.tolist()
        self.pub_odom.publish(m)
        self.counts["published"] += 1
        if self.pub_tf is not None:
            tf = self.m_tf.transforms[0]
            tf.header.stamp = m.header.stamp
            tr, rot = tf.transform.translation, tf.transform.rotation
            tr.x, tr.y, tr.z = pose.position.x, pose.position.y, pose.position.z
            rot.w, rot.x, rot.y, rot.z = q_enu.tolist()
            self.pub_tf.publish(self.m_tf)

    def _publish_unaligned(self, stamp):
        """Before alignment: odometry at the IMU sample's stamp with no state (covariance[0] = -1, as the sim flags
        invalid data), so a controller in the lock-step answers the frame and nothing flies on it."""
        m = self.m_unaligned
        m.header.stamp = stamp
        self.pub_odom.publish(m)
        self.counts["published_unaligned"] += 1

    def _publish_diagnostics(self):
        s = self.estimator.status()
        level, message = s.level_and_message
        values = {"aligned": s.aligned, "attitude_ok": s.attitude_ok, "velocity_ok": s.velocity_ok,
                  "horizontal_position_ok": s.horizontal_position_ok, "vertical_position_ok": s.vertical_position_ok,
                  "position_ok": s.position_ok, "gnss_fresh": s.gnss_fresh, "gnss_glitching": s.gnss_glitching}
        out = {k: str(v).lower() for k, v in values.items()}
        for key in ("horizontal_sigma_m", "vertical_sigma_m", "velocity_sigma_mps", "attitude_sigma_rad",
                    "velocity_test_ratio", "horizontal_position_test_ratio", "vertical_position_test_ratio",
                    "heading_test_ratio"):
            out[key] = f"{getattr(s, key):.6g}"
        est = self.estimator
        out["estimate_stamp_s"] = f"{est.newest_imu_s:.6f}" if est.newest_imu_s is not None else ""
        out.update({k: str(v) for k, v in est.counters().items()})
        out.update({k: str(v) for k, v in self.counts.items()})
        out.update({f"refused: {reason}": str(n) for reason, n in sorted(est.refused.items())})
        st = diagnostic_status("aerostat_estimator", vehicle_name(self), level, message, out)
        msg = self.contract.topic("diagnostics").msg_class()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.status = [st]
        self.pub_diag.publish(msg)
        self.pub_status.publish(st)          # the same, on the estimator's own topic: what the bridge trusts


def main(args=None):
    return run_node("aerostat_estimator", EstimatorNode, (ParameterError, ValueError, OSError), args)


if __name__ == "__main__":
    import sys

    sys.exit(main())
