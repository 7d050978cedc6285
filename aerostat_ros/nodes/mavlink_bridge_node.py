"""aerostat_mavlink_bridge: the simulated aerostat as a MAVLink vehicle for QGroundControl, MAVProxy and MAVSDK.

A thin adapter: the protocol is aerostat_ros.mavlink.vehicle (no ROS), the sockets aerostat_ros.mavlink.links,
the frame conversions aerostat_ros.frames.  This node feeds the vehicle the sim's topics, arms through the sim's
arm service, turns manual control into wrench requests for the allocator, sends the flight modes' guidance (the
vehicle's navigator: LOITER, RTL, AUTO, ...) to the controller as its setpoints, and serves the parameter protocol
over its own parameters and the sim's (the table is in msg_schemas/aerostat_mavlink_bridge.yaml).  One timer polls
the sockets and sends the streams that are due, so the heartbeat stops if the node's main loop does.
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_value_to_python
from geometry_msgs.msg import PoseStamped
from rclpy.parameter_client import AsyncParameterClient

from aerostat_ros import contract, frames
from aerostat_ros.control.navigator import NavConfig
from aerostat_ros.mavlink import mavlink2 as mav
from aerostat_ros.mavlink.links import MAX_PEERS, EndpointError, Links, load_signing_key
from aerostat_ros.mavlink.param_protocol import ParameterStore
from aerostat_ros.mavlink.streams import STREAMS
from aerostat_ros.mavlink.vehicle import Actions, Vehicle, VehicleConfig
from aerostat_ros.model.params import ParameterError
from aerostat_ros.model.state import WRENCH_SIZE
from aerostat_ros.nodes.common import (Taps, ThrottledLog, declare_parameters, guarded, model_params_of, prefixed,
                                       qos_of, run_node, seconds_of, vehicle_name)
from aerostat_ros.parameters.bridge import NAV_FIELDS, PARAMS, mavlink_table

SIM_PARAM_REFRESH_S = 2.0
REQUEST_TIMEOUT_S = 3.0   # an arm or reset request the sim has not answered by then is FAILED
ARMED_HOLD_S = 1.5        # after an arm answer, trust it over a sim/armed sample that may be older
TRANSFER_WAIT_S = 0.004   # while a mission upload runs, a poll waits this long for the next item
TELEMETRY_DEPTH = 200     # messages each telemetry tap keeps between polls (a 100 ms stall at 20x is 100 frames)


# Every parameter goes over MAVLink as REAL32 holding its value: the one encoding QGroundControl, MAVProxy,
# MAVSDK and pymavlink all read the same for a generic autopilot (C-cast integers are read bytewise by MAVSDK and
# QGroundControl, bytewise integers as floats by MAVProxy).  Integers and booleans are exact in a float32 up to
# 2^24; the table's integer parameters stay far below it (tested).
PARAM_TYPE = mav.MAV_PARAM_TYPE_REAL32
FLOAT32_EXACT_INT = 2 ** 24


def _from_float(current, value: float, low=None, high=None):
    """The MAVLink float as the ROS parameter's type within [low, high], or ValueError naming the valid range."""
    span = f"{low:g}..{high:g}" if low is not None and high is not None else None
    if not math.isfinite(value):
        raise ValueError(f"{span + ', ' if span else ''}got {value}")
    if isinstance(current, bool):
        if value not in (0.0, 1.0):
            raise ValueError(f"0 or 1, got {value:g}")
        return bool(value)
    if isinstance(current, int):
        if value != math.floor(value) or abs(value) > FLOAT32_EXACT_INT:
            raise ValueError(f"{'an integer ' + span if span else 'an integer'}, got {value:g}")
        new = int(value)
    else:
        new = float(value)
    if span is not None and not low <= new <= high:
        raise ValueError(f"{span}, got {value:g}")
    return new


class BridgeParameters(ParameterStore):
    """The MAVLink parameter table (parameters/bridge.py ``mavlink_table``) over this node's parameters and the
    sim's (cached, refreshed from the sim node)."""

    def __init__(self, node: "MavlinkBridgeNode", table: dict):
        self.node = node
        self.table = table               # MAVLink id -> (owner "sim" or "bridge", Param)
        self._ids = list(table)
        self.sim_values = {}
        self.sim_node = node.get_parameter("sim_node").value   # beside the bridge, or a fleet's one /aerostat_sim
        self.sim_client = AsyncParameterClient(node, self.sim_node)

    def ids(self):
        return self._ids

    def value(self, pid):
        owner, p = self.table[pid]
        if owner == "bridge":
            return self.node.get_parameter(p.name).value
        return self.sim_values.get(p.name)

    def get(self, pid):
        v = self.value(pid)
        if v is None:
            return None
        return float(v), PARAM_TYPE

    def set(self, pid, value, done):
        owner, p = self.table[pid]
        current = self.value(pid)
        if current is None:
            done(False, "value not known yet")
            return
        try:
            new = _from_float(current, value, p.low, p.high)
        except ValueError as exc:
            done(False, str(exc))
            return
        if owner == "bridge":
            try:
                result = self.node.set_parameters([Parameter(p.name, value=new)])[0]
            except Exception as exc:  # noqa: BLE001 - read-only, wrong type: all refusals
                done(False, str(exc) or type(exc).__name__)
                return
            done(result.successful, result.reason)
            return
        if not self.sim_client.services_are_ready():
            done(False, f"{self.sim_node} not reachable")
            return
        future = self.sim_client.set_parameters([Parameter(p.name, value=new)])

        def finished(f):
            try:
                r = f.result().results[0]
            except Exception as exc:  # noqa: BLE001
                done(False, f"{self.sim_node}: {exc}")
                return
            if r.successful:
                self.sim_values[p.name] = new
            done(r.successful, r.reason)

        future.add_done_callback(finished)

    def refresh(self):
        if not self.sim_client.services_are_ready():
            return
        names = [p.name for owner, p in self.table.values() if owner == "sim"]
        future = self.sim_client.get_parameters(names)

        def finished(f):
            try:
                values = f.result().values
            except Exception:  # noqa: BLE001 - try again at the next refresh
                return
            for n, v in zip(names, values):
                value = parameter_value_to_python(v)
                if value is not None:
                    self.sim_values[n] = value

        future.add_done_callback(finished)


class BridgeActions(Actions):
    def __init__(self, node: "MavlinkBridgeNode"):
        self.node = node
        self.pending = []        # [deadline, future, done, what] of requests not answered yet

    def arm(self, armed, done):
        self._call(self.node.arm_client, self.node.arm_client.srv_type.Request(data=bool(armed)), done, "Arm",
                   hold_armed=True)

    def reset_simulation(self, done):
        self._call(self.node.reset_client, self.node.reset_client.srv_type.Request(), done, "Reboot")

    def _call(self, client, request, done, what, hold_armed=False):
        """Ask the sim; FAILED after REQUEST_TIMEOUT_S without an answer.  The sim refuses a request that reaches it
        later than its max_request_age_s (below REQUEST_TIMEOUT_S), so a request given up on here never takes effect
        there; an answer that comes after the time-out is logged and otherwise ignored."""
        n = self.node
        if not client.service_is_ready():
            done(mav.MAV_RESULT_TEMPORARILY_REJECTED, f"{what}: simulator not reachable")
            return
        future = client.call_async(request)
        entry = [time.monotonic() + REQUEST_TIMEOUT_S, future, done, what]
        self.pending.append(entry)

        def finished(f):
            if entry not in self.pending:           # timed out: answered FAILED already
                if not f.cancelled() and f.exception() is None and f.result() is not None:
                    n.get_logger().warning(f"late answer to a {what} request that had timed out: "
                                           f"{f.result().message}")
                return
            self.pending.remove(entry)
            try:
                r = f.result()
            except Exception as exc:  # noqa: BLE001
                done(mav.MAV_RESULT_FAILED, f"{what}: {exc}")
                return
            if r is None:
                done(mav.MAV_RESULT_FAILED, f"{what}: no answer")
                return
            if r.success and hold_armed:
                n.armed_hold_until = time.monotonic() + ARMED_HOLD_S
            done(mav.MAV_RESULT_ACCEPTED if r.success else mav.MAV_RESULT_FAILED, r.message)

        future.add_done_callback(finished)

    def expire(self, now):
        for entry in list(self.pending):
            deadline, _, done, what = entry
            if now > deadline:
                self.pending.remove(entry)          # the late answer, if any, is only logged (see _call)
                done(mav.MAV_RESULT_FAILED, f"{what}: the simulator did not answer")

    def manual_wrench(self, wrench_frd):
        n = self.node
        force_flu_n, torque_flu_nm = frames.wrench_frd_to_flu(wrench_frd)
        msg = n.wrench_topic.msg_class()
        msg.header.stamp = n.get_clock().now().to_msg()
        msg.header.frame_id = prefixed(n.frame_prefix, n.wrench_topic.frame)
        msg.wrench.force.x, msg.wrench.force.y, msg.wrench.force.z = (float(v) for v in force_flu_n)
        msg.wrench.torque.x, msg.wrench.torque.y, msg.wrench.torque.z = (float(v) for v in torque_flu_nm)
        n.pub_wrench.publish(msg)


class Guide:
    """The navigator's Guidance to the controller node: each new one as the controller's setpoint topics
    (position, velocity, path); 'none' and 'zero' as its idle service (and, for zero, a zero wrench request).  A
    position, velocity or path is sent again every RESEND_S, so a controller that missed it or started later still
    gets it; a path again with its first stamp, which the controller takes as the same path, not a new leg."""

    RESEND_S = 1.0

    def __init__(self, node: "MavlinkBridgeNode", controller_node: str):
        self.node = node
        t = node.contract.topics
        self.topics = {k: t[k] for k in ("position_setpoint", "velocity_setpoint", "path")}
        self.pubs = {k: node.create_publisher(v.msg_class, v.name, qos_of(v)) for k, v in self.topics.items()}
        ctl = contract.load("aerostat_controller")
        self.idle_client = node.create_client(ctl.service("idle").srv_class, ctl.service("idle").name)
        self.params = AsyncParameterClient(node, controller_node)
        self.frame = prefixed(node.frame_prefix, ctl.frames["world"])
        self.last = None
        self.last_sent_s = -math.inf
        self.first_stamp = None              # the stamp the current guidance was first sent with
        self.speed_set = None
        self.sent = 0

    def send(self, g):
        now = time.monotonic()
        resend_due = g.kind in ("position", "velocity", "path") and now - self.last_sent_s > self.RESEND_S
        if g is self.last and not resend_due:
            return
        first = g is not self.last
        self.last, self.last_sent_s = g, now
        n = self.node
        if g.kind in ("none", "zero"):
            if first and (g.kind == "zero" or self.sent):            # MANUAL at start: nothing to stop yet
                if self.idle_client.service_is_ready():
                    self.idle_client.call_async(self.idle_client.srv_type.Request())
                if g.kind == "zero":
                    n.actions.manual_wrench(np.zeros(WRENCH_SIZE))
            return
        stamp = n.get_clock().now().to_msg()
        if first:
            self.first_stamp = stamp
        if g.kind == "velocity":
            m = self.topics["velocity_setpoint"].msg_class()
            m.header.stamp, m.header.frame_id = stamp, self.frame
            m.twist.linear.x, m.twist.linear.y, m.twist.linear.z = frames.ned_to_enu(g.velocity_ned_mps).tolist()
            m.twist.angular.z = -float(g.yaw_rate_radps)          # NED yaw rate -> ENU
            self.pubs["velocity_setpoint"].publish(m)
        elif g.kind == "position":
            m = self.topics["position_setpoint"].msg_class()
            m.header.stamp, m.header.frame_id = stamp, self.frame
            self._pose(m.pose, g.position_ned_m, g.heading_rad)
            self.pubs["position_setpoint"].publish(m)
        elif g.kind == "path":
            self._speed(g.speed_mps)
            m = self.topics["path"].msg_class()
            m.header.stamp, m.header.frame_id = self.first_stamp, self.frame     # a resend: the same stamp
            for wp in g.waypoints_ned_m:
                ps = PoseStamped()
                ps.header = m.header
                self._pose(ps.pose, wp, None)
                m.poses.append(ps)
            self.pubs["path"].publish(m)
        self.sent += 1

    def _pose(self, pose, position_ned, heading_rad):
        pose.position.x, pose.position.y, pose.position.z = frames.ned_to_enu(position_ned).tolist()
        if heading_rad is not None:            # else all zero: the controller keeps its heading
            q = frames.q_enu_flu_from_ned_frd(frames.quat_from_euler_zyx(0.0, 0.0, heading_rad))
            pose.orientation.w, pose.orientation.x, pose.orientation.y, pose.orientation.z = (float(v) for v in q)
        else:
            pose.orientation.w = 0.0

    def _speed(self, speed_mps):
        """The controller's path speed, set when it changes (an asynchronous parameter set)."""
        if speed_mps == self.speed_set or not self.params.services_are_ready():
            return
        self.speed_set = speed_mps
        self.params.set_parameters([Parameter("path_speed_mps", value=float(speed_mps))])


class MavlinkBridgeNode(Node):
    def __init__(self, **kwargs):
        self.contract = contract.load("aerostat_mavlink_bridge")
        super().__init__(self.contract.node, namespace=contract.DEFAULT_NAMESPACE, **kwargs)
        p = declare_parameters(self, PARAMS)
        model = model_params_of(p)
        self.frame_prefix = p["frame_prefix"]
        config = VehicleConfig(
            system_id=p["system_id"], home_lat_deg=p["home_lat_deg"], home_lon_deg=p["home_lon_deg"],
            home_alt_m=p["home_alt_m"], thrust_max_n=model.thrust_max_n,
            manual_max_force_n=p["manual_max_force_n"], manual_max_moment_nm=p["manual_max_moment_nm"],
            manual_timeout_s=p["manual_timeout_s"], manual_z_center=p["manual_z_center"],
            nav=NavConfig(**{f: p[name] for name, f in NAV_FIELDS.items()}),
            rates_hz={name: p[f"rate_{name}_hz"] for name in STREAMS})
        sim = contract.load("aerostat_sim")
        self.arm_client = self.create_client(sim.service("arm").srv_class, sim.service("arm").name)
        self.reset_client = self.create_client(sim.service("reset").srv_class, sim.service("reset").name)
        self.armed_hold_until = -math.inf
        self.actions = BridgeActions(self)
        self.store = BridgeParameters(self, mavlink_table())
        self.vehicle = Vehicle(config, self.actions, self.store)
        key = load_signing_key(p["signing_key_file"]) if p["signing_key_file"] else None
        self.signing = key is not None
        self.links = Links(p["endpoints"], p["system_id"], mav.MAV_COMP_ID_AUTOPILOT1, p["bind_address"],
                           signing_key=key, allow_unsigned=self.vehicle.allow_unsigned, max_peers=p["max_peers"])
        self.add_on_set_parameters_callback(self._on_set_parameters)

        t = self.contract.topics
        self.wrench_topic = t["wrench_request"]
        self.pub_wrench = self.create_publisher(self.wrench_topic.msg_class, self.wrench_topic.name,
                                                qos_of(self.wrench_topic))
        self.pub_diag = self.create_publisher(t["diagnostics"].msg_class, t["diagnostics"].name,
                                              qos_of(t["diagnostics"]))
        self.guidance = Guide(self, p["controller_node"])
        self.throttled = ThrottledLog(self.get_logger())
        self.rejected = {}           # topic key -> messages refused
        # the sim's frames (50 Hz of sim time, thousands a wall second when it runs fast) wait in taps that each poll
        # drains, every message handled in order, without an executor callback apiece (nodes/common.py Taps); the
        # latched status topics are callbacks
        self.telemetry = []
        for key_, handler in (("odom", self._on_odom), ("thruster_state", self._on_thrusters),
                              ("nacelle_joint_states", self._on_swing), ("sling_wrench", self._on_sling),
                              ("wind", self._on_wind)):
            topic = t[key_]
            qos = qos_of(topic)
            qos.depth = max(qos.depth, TELEMETRY_DEPTH)
            self.telemetry.append((Taps.of(self).add(topic.msg_class, topic.name, qos),
                                   guarded(handler, self._refused, key_)))
        for key_, handler in (("sim_armed", self._on_sim_armed), ("sim_fault", self._on_sim_fault)):
            topic = t[key_]
            self.create_subscription(topic.msg_class, topic.name, guarded(handler, self._refused, key_),
                                     qos_of(topic))

        self._logged = {}
        self.datagrams = 0
        # the links run on the wall clock: with use_sim_time a paused or lock-stepped sim must not stop the heartbeat
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(1.0 / p["poll_rate_hz"], self._poll, clock=steady)
        self.create_timer(1.0, self._publish_diagnostics, clock=steady)
        self.create_timer(SIM_PARAM_REFRESH_S, self.store.refresh, clock=steady)
        self.store.refresh()
        self.get_logger().info(
            f"aerostat_mavlink_bridge: system {p['system_id']} component 1, MAVLink 2"
            f"{', signed' if self.signing else ''}, links {', '.join(p['endpoints'])}")

    # --- parameters ---------------------------------------------------------------------------------------
    def _on_set_parameters(self, changes):
        c = self.vehicle.config
        for prm in changes:
            if prm.name.startswith("rate_") and prm.name.endswith("_hz"):
                name = prm.name[len("rate_"):-len("_hz")]
                c.rates_hz[name] = prm.value
                self.vehicle.set_rate(name, prm.value)
            elif prm.name in ("manual_max_force_n", "manual_max_moment_nm", "manual_timeout_s", "manual_z_center"):
                setattr(c, prm.name, prm.value)
            elif prm.name in NAV_FIELDS:
                setattr(c.nav, NAV_FIELDS[prm.name], prm.value)
        return SetParametersResult(successful=True)

    # --- ROS inputs: converted here, checked by the vehicle (aerostat_ros.mavlink.telemetry) ----------------
    def _refused(self, topic, exc):
        self.rejected[topic] = self.rejected.get(topic, 0) + 1
        self.throttled.warning(f"rejected_{topic}", f"{topic} refused ({self.rejected[topic]} so far), keeping the "
                                                   f"last good state: {exc}")

    def _on_odom(self, msg):
        p, o = msg.pose.pose.position, msg.pose.pose.orientation
        lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
        with np.errstate(all="ignore"):
            pos, q, vel_ned, vel_frd, rates = frames.odometry_to_ned([p.x, p.y, p.z], [o.w, o.x, o.y, o.z],
                                                                     [lin.x, lin.y, lin.z], [ang.x, ang.y, ang.z])
        self.vehicle.take_pose(seconds_of(msg.header.stamp), pos, q, vel_ned, vel_frd, rates)

    def _on_thrusters(self, msg):
        self.vehicle.take_thrusters(seconds_of(msg.header.stamp), msg.effort, msg.position)

    def _on_swing(self, msg):
        self.vehicle.take_swing(seconds_of(msg.header.stamp), msg.position)

    def _on_sling(self, msg):
        f = msg.wrench.force
        self.vehicle.take_sling_force(seconds_of(msg.header.stamp), [f.x, f.y, f.z])

    def _on_wind(self, msg):
        v = msg.vector
        self.vehicle.take_wind(seconds_of(msg.header.stamp), frames.enu_to_ned([v.x, v.y, v.z]))

    def _on_sim_armed(self, msg):
        if time.monotonic() > self.armed_hold_until:     # an arm answer just in is newer than a latched sample
            self.vehicle.telemetry.armed = bool(msg.data)

    def _on_sim_fault(self, msg):
        self.vehicle.take_sim_fault(msg.data)

    # --- MAVLink loop -------------------------------------------------------------------------------------
    def _take_telemetry(self):
        for sub, handler in self.telemetry:
            for msg, _ in Taps.drain(sub):
                handler(msg)

    def _poll(self):
        now = time.monotonic()
        self._take_telemetry()
        self._receive(now)
        # a mission upload in flight: its next item comes back within a millisecond or two, so wait for it here
        # for up to TRANSFER_WAIT_S rather than a poll period per item (100 items in about 0.2 s, not 0.5)
        deadline = now + TRANSFER_WAIT_S
        while self.vehicle.missions.upload is not None and self.links.wait_readable(deadline - time.monotonic()):
            self._receive(time.monotonic())
        self.actions.expire(now)
        for m in self.vehicle.due(now):
            self.links.broadcast(m, now)
        self.guidance.send(self.vehicle.guidance)
        self._log_refusals()

    def _receive(self, now):
        for link, addr, data in self.links.receive():
            self.datagrams += 1

            def reply(m, link=link, addr=addr):
                self.links.send_to(link, addr, m)

            for msg in self.links.parse(link, data):
                self.links.heard(link, addr, now, msg)
                try:
                    self.vehicle.handle(msg, reply, self.links.broadcast)
                except Exception as exc:  # noqa: BLE001 - a message must never stop the vehicle
                    self.vehicle.counters.malformed += 1
                    self.throttled.warning("handle", f"MAVLink {msg.get_type()} could not be handled: {exc!r}")

    def _log_refusals(self):
        """A throttled warning for each kind of input the vehicle refused since the last one (counts in
        /diagnostics)."""
        c = dict(vars(self.vehicle.counters), datagrams_dropped_by_kernel=self.links.kernel_drops)
        for key, what in (("malformed", "malformed MAVLink data"), ("wrong_target", "messages for another system"),
                          ("unsigned_refused", "unsigned messages refused (signing is on)"),
                          ("param_sets_rejected", "parameter sets refused"),
                          ("mode_changes_denied", "mode changes denied"),
                          ("datagrams_dropped_by_kernel", "datagrams dropped by the kernel, receive buffer full")):
            if c[key] > self._logged.get(key, 0):
                before = self._logged.get(key, 0)
                if self.throttled.period_passed(key):
                    self.throttled.warning(key, f"{what}: {c[key] - before} more, {c[key]} in all")
                    self._logged[key] = c[key]

    def _publish_diagnostics(self):
        self.links.refresh_kernel_drops()
        msg = self.pub_diag.msg_type()
        msg.header.stamp = self.get_clock().now().to_msg()
        st = DiagnosticStatus(name="aerostat_mavlink_bridge", hardware_id=vehicle_name(self))
        v = self.vehicle
        if not v.telemetry.received:
            st.level, st.message = DiagnosticStatus.WARN, "no simulator data yet"
        elif not v.telemetry_fresh:
            st.level, st.message = DiagnosticStatus.ERROR, "simulator data stale"
        else:
            st.level, st.message = DiagnosticStatus.OK, "streaming"
        now = time.monotonic()
        values = {"links": ", ".join(link.name for link in self.links.links),
                  "peers": str(self.links.peer_count(now)),
                  "peers_refused": str(self.links.peers_refused),
                  "signing": str(self.signing).lower(),
                  "datagrams": str(self.datagrams),
                  "datagrams_dropped_by_kernel": (str(self.links.kernel_drops) if self.links.counts_drops
                                                  else "not reported on this platform"),
                  "messages_sent": str(self.links.sent),
                  "mode": str(v.mode),
                  "failsafe": v.nav.failsafe or "none",
                  "mission_items": str(len(v.nav.mission)),
                  "mission_state": v.nav.progress.state,
                  "mission_current": str(v.nav.progress.current),
                  "guidance": v.guidance.kind,
                  "guidance_sent": str(self.guidance.sent),
                  **{f"mission_{k}": str(n) for k, n in v.missions.counters.items()},
                  **{k: str(val) for k, val in vars(v.counters).items()},
                  **{f"rejected_{topic}": str(n) for topic, n in self.rejected.items()}}
        st.values = [KeyValue(key=k, value=val) for k, val in values.items()]
        msg.status = [st]
        self.pub_diag.publish(msg)

    def destroy_node(self):
        self.links.close()
        Taps.of(self).destroy()
        return super().destroy_node()


def main(args=None):
    return run_node("aerostat_mavlink_bridge", MavlinkBridgeNode, (ParameterError, EndpointError, OSError, ValueError), args)


if __name__ == "__main__":
    sys.exit(main())
