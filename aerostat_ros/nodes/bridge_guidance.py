"""The navigator's guidance to the controller node, for aerostat_mavlink_bridge: each new setpoint on the
controller's setpoint topics (position, velocity, path), an idle one as its idle service (and, for a stop, a zero
wrench request).  A position, velocity or path is sent again every RESEND_S, so a controller that missed it or
started later still gets it; a path again as the same message, which the controller takes as the same path, not a
new leg.  A path carries its speed: its poses are stamped with when the vehicle is to be there (the contract's
controller/path), from where the vehicle is now at the setpoint's speed."""

from __future__ import annotations

import math
import time

import numpy as np
from builtin_interfaces.msg import Time as TimeMsg
from geometry_msgs.msg import PoseStamped

from aerostat_ros import contract, frames
from aerostat_ros.control.controller import IdleSetpoint, PathSetpoint, PositionSetpoint, VelocitySetpoint
from aerostat_ros.model.state import WRENCH_SIZE
from aerostat_ros.nodes.topics import prefixed, qos_of, seconds_of, stamp_of

RESEND_S = 1.0


def path_stamps(start_ned_m, waypoints_ned_m, speed_mps: float, start_s: float) -> list:
    """When each waypoint is reached flying from ``start_ned_m`` through them at ``speed_mps``, from ``start_s``
    (s): t_i = t_0 + (sum of the leg lengths up to waypoint i) / speed."""
    out, t, here = [], start_s, np.asarray(start_ned_m, dtype=float)
    for wp in waypoints_ned_m:
        wp = np.asarray(wp, dtype=float)
        t += float(np.linalg.norm(wp - here)) / speed_mps
        out.append(t)
        here = wp
    return out


class GuidanceSender:
    """Sends one vehicle's guidance (``send`` from the bridge's poll) to its controller node."""

    def __init__(self, node, zero_wrench):
        self.node = node
        self.zero_wrench = zero_wrench           # callable: a zero wrench request, for a stop
        t = node.contract.topics
        self.topics = {k: t[k] for k in ("position_setpoint", "velocity_setpoint", "path")}
        self.pubs = {k: node.create_publisher(v.msg_class, v.name, qos_of(v)) for k, v in self.topics.items()}
        ctl = contract.load("aerostat_controller")
        self.idle_client = node.create_client(ctl.service("idle").srv_class, ctl.service("idle").name)
        self.frame = prefixed(node.frame_prefix, ctl.frames["world"])
        self.last = None
        self.last_sent_s = -math.inf
        self.message = None                  # the setpoint's message as first sent (a resend sends it again)
        self.sent = 0

    def send(self, g, position_ned_m):
        """The guidance ``g`` (a controller setpoint), the vehicle at ``position_ned_m`` (NED)."""
        now = time.monotonic()
        streamed = isinstance(g, (PositionSetpoint, VelocitySetpoint, PathSetpoint))
        if g is self.last and not (streamed and now - self.last_sent_s > RESEND_S):
            return
        first = g is not self.last
        self.last, self.last_sent_s = g, now
        if isinstance(g, IdleSetpoint):
            if first and (g.stop or self.sent):            # MANUAL at start: nothing to stop yet
                if self.idle_client.service_is_ready():
                    self.idle_client.call_async(self.idle_client.srv_type.Request())
                if g.stop:
                    self.zero_wrench(np.zeros(WRENCH_SIZE))
            return
        if first:
            self.message = self._message(g, position_ned_m, self.node.get_clock().now().to_msg())
        key = ("velocity_setpoint" if isinstance(g, VelocitySetpoint) else
               "position_setpoint" if isinstance(g, PositionSetpoint) else "path")
        self.pubs[key].publish(self.message)
        self.sent += 1

    def _message(self, g, position_ned_m, stamp: TimeMsg):
        if isinstance(g, VelocitySetpoint):
            m = self.topics["velocity_setpoint"].msg_class()
            m.header.stamp, m.header.frame_id = stamp, self.frame
            m.twist.linear.x, m.twist.linear.y, m.twist.linear.z = frames.ned_to_enu(g.velocity_ned_mps).tolist()
            m.twist.angular.z = -float(g.yaw_rate_radps)          # NED yaw rate -> ENU
            return m
        if isinstance(g, PositionSetpoint):
            m = self.topics["position_setpoint"].msg_class()
            m.header.stamp, m.header.frame_id = stamp, self.frame
            self._pose(m.pose, g.position_ned_m, g.heading_rad)
            return m
        m = self.topics["path"].msg_class()
        m.header.stamp, m.header.frame_id = stamp, self.frame
        start_s = seconds_of(stamp)
        times = ([start_s] * len(g.waypoints_ned_m) if g.speed_mps is None else
                 path_stamps(position_ned_m, g.waypoints_ned_m, g.speed_mps, start_s))
        for wp, t_s in zip(g.waypoints_ned_m, times):
            ps = PoseStamped()
            ps.header.frame_id = self.frame
            ps.header.stamp = stamp_of(t_s) if t_s > start_s else stamp
            self._pose(ps.pose, wp, None)
            m.poses.append(ps)
        return m

    @staticmethod
    def _pose(pose, position_ned, heading_rad):
        pose.position.x, pose.position.y, pose.position.z = frames.ned_to_enu(position_ned).tolist()
        if heading_rad is not None:            # else all zero: the controller keeps its heading
            q = frames.q_enu_flu_from_ned_frd(frames.quat_from_euler_zyx(0.0, 0.0, heading_rad))
            pose.orientation.w, pose.orientation.x, pose.orientation.y, pose.orientation.z = (float(v) for v in q)
        else:
            pose.orientation.w = 0.0
