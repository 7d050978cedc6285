"""aerostat_mavlink_bridge: the simulated aerostat as a MAVLink vehicle for QGroundControl, MAVProxy and MAVSDK.

A thin adapter: the protocol is aerostat_ros.mavlink.vehicle (no ROS), the sockets aerostat_ros.mavlink.links,
the frame conversions aerostat_ros.frames.  This node feeds the vehicle the sim's topics, arms through the sim's
arm service, turns manual control into wrench requests for the allocator, sends the flight modes' guidance (the
vehicle's navigator: LOITER, RTL, AUTO, ...) to the controller as its setpoints (nodes/bridge_guidance.py), and
serves the parameter protocol over its own parameters and the sim's (nodes/bridge_parameters.py, the table made in
parameters/bridge.py).  One timer polls the sockets and sends the streams that are due, so the heartbeat stops if
the node's main loop does.
"""

from __future__ import annotations

import sys
import time

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from aerostat_ros import contract, frames
from aerostat_ros.control.navigator import NavConfig
from aerostat_ros.control.params import NAV_PREFIX
from aerostat_ros.mavlink import mavlink2 as mav
from aerostat_ros.mavlink.links import EndpointError, Links, load_signing_key
from aerostat_ros.mavlink.streams import STREAMS
from aerostat_ros.mavlink.telemetry import TelemetryRejected
from aerostat_ros.mavlink.battery import BatteryConfig
from aerostat_ros.mavlink.vehicle import Actions, Vehicle, VehicleConfig
from aerostat_ros.model.params import ParameterError, bounded
from aerostat_ros.param import apply_changes, config_from
from aerostat_ros.nodes.diagnostics import diagnostic_status
from aerostat_ros.nodes.guard import ThrottledLog, guarded, sized
from aerostat_ros.nodes.node_parameters import CheckedParameters, declare_with_model
from aerostat_ros.nodes.runner import run_node
from aerostat_ros.nodes.timing import Taps
from aerostat_ros.nodes.topics import checked_subscription, prefixed, qos_of, seconds_of, vehicle_name
from aerostat_ros.nodes.bridge_guidance import GuidanceSender
from aerostat_ros.nodes.bridge_parameters import BridgeParameters
from aerostat_ros.parameters.bridge import PARAMS, mavlink_table

SIM_PARAM_REFRESH_S = 2.0
REQUEST_TIMEOUT_S = 3.0   # an arm or reset request the sim has not answered by then is FAILED
TRANSFER_WAIT_S = 0.004   # while a mission upload runs, a poll waits this long for the next item
# the node each status topic must come from, and only from (a status from anyone else is refused)
STATUS_SOURCES = {"sensor_status": "aerostat_sim", "estimator_status": "aerostat_estimator"}
LOOP_STATUSES = {"aerostat_sim": "sim", "aerostat_controller": "controller"}   # is the loop keeping up
TELEMETRY_DEPTH = 200     # messages each telemetry tap keeps between polls (a 100 ms stall at 20x is 100 frames)


class BridgeActions(Actions):
    """What the vehicle asks of the sim, through its services: arming and a reset, each FAILED when not answered
    in time; and manual wrenches, published as wrench requests."""

    def __init__(self, node: "MavlinkBridgeNode"):
        self.node = node
        self.pending = []        # [deadline, future, done, what] of requests not answered yet

    def arm(self, armed, done):
        self._call(self.node.arm_client, self.node.arm_client.srv_type.Request(data=bool(armed)), done, "Arm")

    def reset_simulation(self, done):
        self._call(self.node.reset_client, self.node.reset_client.srv_type.Request(), done, "Reboot")

    def _call(self, client, request, done, what):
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
            except Exception as exc:  # noqa: BLE001 - the call's failure, whatever it is, goes back as the result
                done(mav.MAV_RESULT_FAILED, f"{what}: {exc}")
                return
            if r is None:
                done(mav.MAV_RESULT_FAILED, f"{what}: no answer")
                return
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


class MavlinkBridgeNode(CheckedParameters, Node):
    """The adapter: the sim's topics into the vehicle, the vehicle's messages onto the links, its guidance to the
    controller, its parameter table over ROS parameters, its counters on /diagnostics."""

    def __init__(self, **kwargs):
        self.contract = contract.load("aerostat_mavlink_bridge")
        super().__init__(self.contract.node, namespace=contract.DEFAULT_NAMESPACE, **kwargs)
        p, model = declare_with_model(self, PARAMS)
        self.frame_prefix = p["frame_prefix"]
        config = config_from(VehicleConfig, PARAMS, p, thrust_max_n=model.thrust_max_n,
                             nav=config_from(NavConfig, PARAMS, p, prefix=NAV_PREFIX),
                             battery=config_from(BatteryConfig, PARAMS, p),
                             rates_hz={name: p[f"rate_{name}_hz"] for name in STREAMS})
        sim = contract.load("aerostat_sim")
        self.arm_client = self.create_client(sim.service("arm").srv_class, sim.service("arm").name)
        self.reset_client = self.create_client(sim.service("reset").srv_class, sim.service("reset").name)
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
        self.guidance = GuidanceSender(self, self.actions.manual_wrench)
        self.throttled = ThrottledLog(self.get_logger())
        self.rejected = {}           # topic key -> messages refused
        self.without_state = 0       # odometry flagged as holding no state
        # the sim's frames (50 Hz of sim time, thousands a wall second when it runs fast) wait in taps that each poll
        # drains, every message handled in order, without an executor callback apiece (nodes/timing.py Taps); the
        # latched status topics are callbacks
        self.telemetry = []
        self.vehicle_name = vehicle_name(self)
        poses = (("odom", self._on_truth), ("odom_estimate", self._on_odom)) if p["state_source"] == "estimate" \
            else (("odom", self._on_odom),)
        for key_, handler in (*poses, ("thruster_state", self._on_thrusters),
                              ("nacelle_joint_states", self._on_swing), ("sling_wrench", self._on_sling),
                              ("wind", self._on_wind), ("power_battery", self._on_battery), ("imu", self._on_imu),
                              ("gnss_fix", self._on_gnss_fix),
                              ("gnss_velocity", self._on_gnss_velocity), ("baro_pressure", self._on_pressure),
                              ("baro_temperature", self._on_temperature), ("mag_field", self._on_mag)):
            topic = t[key_]
            qos = qos_of(topic)
            qos.depth = max(qos.depth, TELEMETRY_DEPTH)
            self.telemetry.append((Taps.of(self).add(topic.msg_class, topic.name, qos, raw=True),
                                   guarded(sized(handler, topic.msg_class, topic.max_bytes), self._refused, key_)))
        for key_, handler in (("sim_armed", self._on_sim_armed), ("sim_fault", self._on_sim_fault),
                              ("sim_diagnostics", self._on_sim_diagnostics),
                              ("sensor_status", self._on_sensor_status),
                              ("estimator_status", self._on_estimator_status)):
            topic = t[key_]
            checked_subscription(self, topic, handler, self._refused, key_)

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
        changes = {prm.name: prm.value for prm in changes}         # read-only ones never change (ROS refuses)
        apply_changes(c, PARAMS, changes)
        apply_changes(c.nav, PARAMS, changes, prefix=NAV_PREFIX)
        apply_changes(c.battery, PARAMS, changes)
        return SetParametersResult(successful=True)

    # --- ROS inputs: converted here, checked by the vehicle (aerostat_ros.mavlink.telemetry) ----------------
    def _refused(self, topic, exc):
        self.rejected[topic] = self.rejected.get(topic, 0) + 1
        self.throttled.warning(f"rejected_{topic}", f"{topic} refused ({self.rejected[topic]} so far), keeping the "
                                                   f"last good state: {exc}")

    @staticmethod
    def _pose_of(msg):
        """(stamp s, position NED, q, velocity NED, velocity FRD, rates FRD) of an odometry message."""
        p, o = msg.pose.pose.position, msg.pose.pose.orientation
        lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
        with np.errstate(all="ignore"):
            pose = frames.odometry_to_ned([p.x, p.y, p.z], [o.w, o.x, o.y, o.z], [lin.x, lin.y, lin.z],
                                          [ang.x, ang.y, ang.z])
        return (seconds_of(msg.header.stamp), *pose)

    def _on_odom(self, msg):
        """The pose the vehicle flies on (the estimate, or the truth with state_source truth); one flagged as
        holding no state (covariance[0] = -1: the estimator aligning) is counted and not taken."""
        if self.vehicle.estimator.in_use:
            self.vehicle.estimator.take_estimate(msg.pose.covariance[0] >= 0.0)
            if msg.pose.covariance[0] < 0.0:
                self.without_state += 1
                return
        pose = self._pose_of(msg)
        self.vehicle.intake.take_pose(*pose)
        if not self.vehicle.estimator.in_use:
            self.vehicle.intake.take_truth(*pose)

    def _on_truth(self, msg):
        self.vehicle.intake.take_truth(*self._pose_of(msg))

    def _on_thrusters(self, msg):
        self.vehicle.intake.take_thrusters(seconds_of(msg.header.stamp), msg.effort, msg.position)

    def _on_swing(self, msg):
        self.vehicle.intake.take_swing(seconds_of(msg.header.stamp), msg.position)

    def _on_sling(self, msg):
        f = msg.wrench.force
        self.vehicle.intake.take_sling_force(seconds_of(msg.header.stamp), [f.x, f.y, f.z])

    def _on_wind(self, msg):
        v = msg.vector
        self.vehicle.intake.take_wind(seconds_of(msg.header.stamp), frames.enu_to_ned([v.x, v.y, v.z]))

    def _on_battery(self, msg):
        self.vehicle.intake.take_battery(seconds_of(msg.header.stamp), msg.voltage, msg.current, msg.charge,
                                         msg.capacity, msg.percentage, msg.cell_voltage)

    def _on_imu(self, msg):
        a, w = msg.linear_acceleration, msg.angular_velocity
        self.vehicle.intake.take_sensor("take_imu", seconds_of(msg.header.stamp), frames.flu_to_frd([a.x, a.y, a.z]),
                                 frames.flu_to_frd([w.x, w.y, w.z]))

    def _on_gnss_fix(self, msg):
        c = msg.position_covariance
        self.vehicle.intake.take_sensor("take_gnss", seconds_of(msg.header.stamp), msg.latitude, msg.longitude,
                                 msg.altitude, [c[0], c[4], c[8]])

    def _on_gnss_velocity(self, msg):
        v = msg.twist.twist.linear
        self.vehicle.intake.take_sensor("take_gnss_velocity", seconds_of(msg.header.stamp),
                                 frames.enu_to_ned([v.x, v.y, v.z]), msg.twist.covariance[0])

    def _on_pressure(self, msg):
        self.vehicle.intake.take_sensor("take_pressure", seconds_of(msg.header.stamp), msg.fluid_pressure)

    def _on_temperature(self, msg):
        self.vehicle.intake.take_sensor("take_temperature", seconds_of(msg.header.stamp), msg.temperature)

    def _on_mag(self, msg):
        f = msg.magnetic_field
        self.vehicle.intake.take_sensor("take_mag", seconds_of(msg.header.stamp), frames.flu_to_frd([f.x, f.y, f.z]))

    def _on_sim_diagnostics(self, msg):
        for st in msg.status:
            if st.hardware_id != self.vehicle_name:
                continue
            try:
                self._take_status(st)
            except TelemetryRejected as exc:    # one bad status of an array: refused, counted; the others are read
                self._refused("sim_diagnostics", exc)

    def _take_status(self, st):
        """One status of this vehicle on /diagnostics: the sim's and the controller's pace.  The sensors' and the
        estimator's, which decide modes and failsafes, come on their own topics only."""
        if st.name in LOOP_STATUSES:
            self.vehicle.intake.take_loop_status(LOOP_STATUSES[st.name], {kv.key: kv.value for kv in st.values})

    def _from_its_source(self, key: str):
        """TelemetryRejected unless every publisher of the status topic ``key`` is the node that owns it
        (STATUS_SOURCES): /diagnostics is anyone's, and so, on an open graph, is any topic; a second publisher on
        an owned one is someone else's."""
        name = self.resolve_topic_name(self.contract.topics[key].name)
        others = [f"{i.node_namespace.rstrip('/')}/{i.node_name}" for i in self.get_publishers_info_by_topic(name)
                  if i.node_name != STATUS_SOURCES[key]]
        if others:
            raise TelemetryRejected(f"{name} has publishers other than {STATUS_SOURCES[key]}: "
                                    f"{bounded(', '.join(others))}; no status on it is taken while they are there")

    def _on_sensor_status(self, st):
        self._from_its_source("sensor_status")
        self.vehicle.intake.take_sensor("take_status", {kv.key: kv.value for kv in st.values})

    def _on_estimator_status(self, st):
        if self.vehicle.estimator.in_use:
            self._from_its_source("estimator_status")
            self.vehicle.intake.take_estimator_status({kv.key: kv.value for kv in st.values})

    def _on_sim_armed(self, msg):
        self.vehicle.arming.take_sim(msg.data)

    def _on_sim_fault(self, msg):
        self.vehicle.intake.take_sim_fault(msg.data)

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
        self.guidance.send(self.vehicle.guidance, self.vehicle.telemetry.position_ned_m)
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
        /diagnostics).  Messages for another system are counted, not warned of: on a link that several vehicles
        share, a ground station's commands to the others are normal traffic."""
        c = dict(vars(self.vehicle.counters), datagrams_dropped_by_kernel=self.links.kernel_drops)
        for key, what in (("malformed", "malformed MAVLink data"),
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
        v = self.vehicle
        level, message = v.health()
        now = time.monotonic()
        values = {"links": ", ".join(link.name for link in self.links.links),
                  "peers": str(self.links.peer_count(now)),
                  "peers_evicted": str(self.links.peers_evicted),
                  "signing": str(self.signing).lower(),
                  "datagrams": str(self.datagrams),
                  "datagrams_dropped_by_kernel": (str(self.links.kernel_drops) if self.links.counts_drops
                                                  else "not reported on this platform"),
                  "messages_sent": str(self.links.sent),
                  "mode": str(v.mode),
                  "failsafe": v.nav.failsafe or "none",
                  "state_source": v.config.state_source,
                  "odometry_without_state": str(self.without_state),
                  "estimate": v.estimator.why_not() or "good",
                  "mission_items": str(len(v.nav.mission)),
                  "mission_state": v.nav.progress.state.value,
                  "mission_current": str(v.nav.progress.current),
                  "guidance": type(v.guidance).__name__,
                  "guidance_sent": str(self.guidance.sent),
                  **{f"mission_{k}": str(n) for k, n in v.missions.counters.items()},
                  **{k: str(val) for k, val in vars(v.counters).items()},
                  **{f"rejected_{topic}": str(n) for topic, n in self.rejected.items()}}
        st = diagnostic_status("aerostat_mavlink_bridge", vehicle_name(self), level, message, values)
        msg.status = [st]
        self.pub_diag.publish(msg)

    def destroy_node(self):
        self.links.close()
        Taps.of(self).destroy()
        return super().destroy_node()


def main(args=None):
    return run_node("aerostat_mavlink_bridge", MavlinkBridgeNode, (ParameterError, EndpointError, OSError, ValueError),
                    args)


if __name__ == "__main__":
    sys.exit(main())
