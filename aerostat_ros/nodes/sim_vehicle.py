"""One vehicle of aerostat_sim (nodes/sim_node.py): its engine (aerostat_ros.sim.engine), its topics and services
under its namespace, and its outputs as prepared wire bytes (nodes/cdr.py), stamped with sim time.  An adapter:
names, types, frames and QoS come from msg_schemas/aerostat_sim.yaml, frame conversions from aerostat_ros.frames."""

from __future__ import annotations

from typing import Protocol

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.qos import DurabilityPolicy

from aerostat_ros import contract, frames
from aerostat_ros.model.state import (AUX_AERO_FORCE, AUX_AERO_MOMENT, AUX_LZ, AUX_SLING_FORCE, AUX_SLING_MOMENT,
                                      AUX_TENSION, LX, LX_DOT, LY, LY_DOT, PHI, POSITION, PSI, RATES, THETA,
                                      VELOCITY, WRENCH_FORCE, WRENCH_MOMENT)
from aerostat_ros.model.thrusters import THRUSTER_NAMES, thruster_positions_m
from aerostat_ros.model.wind import WindConfig, wind_ned_from_meteorological
from aerostat_ros.nodes import cdr
from aerostat_ros.nodes.diagnostics import diagnostic_status
from aerostat_ros.nodes.guard import ThrottledLog
from aerostat_ros.nodes.topics import checked_subscription, prefixed, qos_of, quiet_publisher, seconds_of, vehicle_name
from aerostat_ros.nodes.sim_power import PowerOutputs
from aerostat_ros.nodes.sim_sensors import SensorOutputs
from aerostat_ros.energy.config import EnergyConfig
from aerostat_ros.energy.system import PowerSystem
from aerostat_ros.sensors.config import config_from_parameters
from aerostat_ros.sensors.suite import SensorSuite
from aerostat_ros.sim.engine import CommandRejected, SimEngine, WindRejected
from aerostat_ros.sim.fleet import VehicleSpec

COVARIANCE = 1e-9            # small non-zero diagonal: this is ground truth
WRITER_HISTORY = 1000        # samples each output's writer keeps for reliable repair (resident memory: no change seen)


def writer_qos(topic):
    """The contract's QoS, with a history of at least WRITER_HISTORY for a volatile topic: a reliable reader that
    falls behind (the recorder while the sim runs as fast as it can) is repaired from it instead of left with a
    gap.  Readers keep the contract's depth; a latched topic keeps its own (a late joiner gets only that)."""
    q = qos_of(topic)
    if q.durability == DurabilityPolicy.VOLATILE:
        q.depth = max(q.depth, WRITER_HISTORY)
    return q


class VehicleHost(Protocol):
    """What a VehicleSim asks of the sim node that made it (nodes/sim_node.py): the ROS calls it makes on that
    node (its topics and services live there), and the sim's shared pieces, each named here."""

    contract: contract.Contract               # the sim's topics and services (msg_schemas/aerostat_sim.yaml)
    stepper: object                           # the one clock (sim/stepping.py): a command's arrival is told to it
    allocator_in_process: bool

    def make_allocator(self, spec: VehicleSpec, deliver):
        """The vehicle's hosted allocator node, delivering its commands to ``deliver``."""

    def on_step(self, request, response):
        """The step service: the whole fleet steps together."""

    def vehicle_reset(self):
        """A vehicle was reset: the clock's pacing starts again."""

    def anchor(self):
        """The pace starts again from now (a pause or an arm)."""

    def too_old(self, service, what, response) -> bool:
        """True (and the response filled) for a request that waited longer than max_request_age_s."""

    # rclpy's, on the sim node
    def get_logger(self): ...
    def get_namespace(self) -> str: ...
    def get_parameter(self, name: str): ...
    def create_service(self, srv_type, name: str, callback): ...
    def create_subscription(self, msg_type, topic: str, callback, qos, raw: bool = False): ...
    def destroy_publisher(self, publisher): ...
    def destroy_service(self, service): ...
    def destroy_subscription(self, subscription): ...


class VehicleSim:
    """One vehicle of the sim node: its engine, and its topics, services, messages and status on the node (under
    the node's namespace, or its own in a fleet)."""

    def __init__(self, node: VehicleHost, spec: VehicleSpec, physics_rate_hz, command_timeout_s, start_armed,
                 fleet: bool, index: int = 0, wind_values: dict = None, sensor_values: dict = None,
                 energy: EnergyConfig | None = None):
        self.node = node
        self.spec = spec
        self.fleet = fleet
        self.index = index
        self.contract = node.contract
        self.engine = SimEngine(spec.params, physics_rate_hz, command_timeout_s, initial_state=spec.initial_state,
                                start_armed=start_armed, wind_input_timeout_s=wind_values["wind_input_timeout_s"])
        self.set_wind(wind_values)
        self.sensors = SensorSuite(config_from_parameters(sensor_values, index), spec.params.altitude_m,
                                   spec.params.gravity_mps2)
        self.engine.attach_sensors(self.sensors)
        p = spec.params
        self.power = PowerSystem(energy if energy is not None else EnergyConfig(), p.hull_semi_axis_a_m,
                                 p.hull_semi_axis_c_m, p.derived.density_kgpm3,
                                 (sensor_values["home_lat_deg"], sensor_values["home_lon_deg"], p.altitude_m),
                                 p.thrust_max_n)
        self.engine.attach_power(self.power)
        self.name = spec.namespace or vehicle_name(node)
        self.namespace = spec.namespace if spec.namespace is not None else node.get_namespace().strip("/")
        self.frame_prefix = spec.frame_prefix
        self.spawned = False                     # spawned at run time (spawn_entity): a reset of SPAWNED removes it
        t = self.contract.topics
        self.pubs = {key: quiet_publisher(node, topic.msg_class, self._name(topic.name), writer_qos(topic))
                     for key, topic in t.items()
                     if topic.direction == "publish" and key not in ("clock", "diagnostics")}
        self.allocator = None
        self._subs, self._services = [], []
        if node.allocator_in_process:
            self.allocator = node.make_allocator(spec, self._on_command)
        else:
            cmd = t["thruster_command"]
            self._subs.append(checked_subscription(node, cmd, self._on_command, self._input_refused, "command",
                                                   name=self._name(cmd.name)))
        wind_in = t["wind_input"]
        self.wind_frame = prefixed(spec.frame_prefix, wind_in.frame)
        self._subs.append(checked_subscription(node, wind_in, self._on_wind_input, self._input_refused, "wind",
                                               name=self._name(wind_in.name)))
        s = self.contract.services
        self.reset_service = self._serve(s["reset"], self._on_reset)
        self.arm_service = self._serve(s["arm"], self._on_arm)
        for key, callback in (("trigger_gust", self._on_trigger_gust), ("pause", self._on_pause),
                              ("step", node.on_step)):
            self._serve(s[key], callback)
        self._make_messages()
        self.publish_static_transforms()
        self.throttled = ThrottledLog(node.get_logger())
        self.reported_fault = None
        self._status_sent = {}

    def _serve(self, service, callback):
        srv = self.node.create_service(service.srv_class, self._name(service.name), callback)
        self._services.append(srv)
        return srv

    def destroy(self):
        """Take the vehicle off the node: its publishers (its latched transforms with them), subscriptions, services
        and hosted allocator (a vehicle deleted from a running sim)."""
        n = self.node
        for pub in self.pubs.values():
            n.destroy_publisher(pub)
        for sub in self._subs:
            n.destroy_subscription(sub)
        for srv in self._services:
            n.destroy_service(srv)
        if self.allocator is not None:
            if self.allocator.executor is not None:
                self.allocator.executor.remove_node(self.allocator)
            self.allocator.destroy_node()
            self.allocator = None

    @property
    def world_frame(self) -> str:
        """The vehicle's odom frame: the world's origin and axes under the vehicle's prefix."""
        return prefixed(self.frame_prefix, self.contract.topics["odom"].frame)

    def _name(self, name):
        return name if self.spec.namespace is None else contract.resolve(name, "/" + self.spec.namespace)

    @property
    def log(self):
        return self.node.get_logger()

    # --- commands and services ----------------------------------------------------------------------------
    def _on_command(self, msg):
        try:
            self.engine.command(msg.name, msg.position, msg.effort)
            self.node.stepper.command_arrived(self.name, seconds_of(msg.header.stamp))
        except CommandRejected as exc:
            self.throttled.warning("command", f"{self.name}: thruster command rejected "
                                              f"({self.engine.counters.commands_rejected} so far), keeping the last "
                                              f"good one: {exc}")
        except Exception as exc:  # noqa: BLE001 - the node never dies from input it receives
            self.throttled.warning("command", f"{self.name}: thruster command could not be read: {exc!r}")

    def _input_refused(self, key: str, exc: Exception):
        """A thruster command or a wind input refused before it was read (nodes/guard.py ``sized``): counted where
        the others are and logged."""
        counters = self.engine.counters
        if key == "command":
            counters.commands_rejected += 1
        else:
            counters.wind_inputs_rejected += 1
        self.throttled.warning(f"{key}_unread", f"{self.name}: {key} input refused: {exc}")

    def set_wind(self, values: dict):
        """The wind of the node's parameters (values: name -> value) for this vehicle; ValueError if it can't be."""
        config = WindConfig.from_parameters(values, self.spec.params.wind_ned_mps, self.engine.altitude_m, self.index)
        try:
            self.engine.set_wind_config(config)
        except WindRejected as exc:
            raise ValueError(str(exc)) from None

    def _on_wind_input(self, msg):
        try:
            if msg.header.frame_id not in ("", self.wind_frame):
                self.engine.counters.wind_inputs_rejected += 1
                raise WindRejected(f"frame_id {msg.header.frame_id!r}: a wind input is in {self.wind_frame!r} (ENU)")
            self.engine.wind_input(frames.enu_to_ned([msg.vector.x, msg.vector.y, msg.vector.z]))
        except WindRejected as exc:
            self.throttled.warning("wind", f"{self.name}: wind input rejected "
                                           f"({self.engine.counters.wind_inputs_rejected} so far), keeping the "
                                           f"wind as it was: {exc}")
        except Exception as exc:  # noqa: BLE001 - the node never dies from input it receives
            self.engine.counters.wind_inputs_rejected += 1
            self.throttled.warning("wind", f"{self.name}: wind input could not be read: {exc!r}")

    def _on_trigger_gust(self, request, response):
        n = self.node
        amplitude = n.get_parameter("wind_gust_amplitude_mps").value
        direction = wind_ned_from_meteorological(1.0, n.get_parameter("wind_gust_from_deg").value)
        try:
            gust = self.engine.trigger_gust(amplitude, n.get_parameter("wind_gust_length_m").value, direction)
        except WindRejected as exc:
            response.success, response.message = False, f"gust refused: {exc}"
            return response
        response.success = True
        response.message = (f"gust of {gust.amplitude_mps:g} m/s from {n.get_parameter('wind_gust_from_deg').value:g}"
                            f" deg, rising over {gust.rise_time_s:.3g} s from t = {gust.start_time_s:.3f} s")
        self.log.info(f"{self.name}: {response.message}")
        return response

    def _on_reset(self, request, response):
        if self.node.too_old(self.reset_service, "reset", response):
            return response
        self.engine.reset(keep_time=self.fleet)
        self.reported_fault = None
        self.publish_status()
        self.node.vehicle_reset()
        self.publish_outputs()
        response.success, response.message = True, "reset to the initial state"
        self.log.info(f"{self.name}: reset to the initial state")
        return response

    def _on_pause(self, request, response):
        self.engine.paused = bool(request.data)
        self.node.anchor()
        response.success = True
        response.message = f"{'paused' if self.engine.paused else 'running'} at t = {self.engine.t_s:.6f} s"
        return response

    def _on_arm(self, request, response):
        if self.node.too_old(self.arm_service, "arm" if request.data else "disarm", response):
            return response
        refusal = self.engine.arm(bool(request.data))
        if refusal:
            response.success, response.message = False, f"arm refused: {refusal}"
            self.log.warning(f"{self.name}: {response.message}")
            return response
        self.publish_status()
        response.success = True
        response.message = "armed" if self.engine.armed else "disarmed: thrust held at zero"
        self.log.info(f"{self.name}: {response.message}")
        return response

    # --- status -------------------------------------------------------------------------------------------
    def publish_status(self):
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

    def check_fault(self) -> bool:
        """Publish the status; True when a new fault appeared (logged)."""
        self.publish_status()
        fault = self.engine.fault
        if fault is not None and fault is not self.reported_fault:
            self.reported_fault = fault
            self.log.error(f"{self.name}: model fault, holding the last good state until reset: {fault}")
            return True
        return False

    def diagnostic_status(self, pacer, controller_timeouts: int, controller_lockstep: bool) -> DiagnosticStatus:
        e = self.engine
        stale = e.command_stale
        if e.fault is not None:
            level, message = "error", f"model fault: {e.fault}"
        elif stale:
            level, message = "warn", "thruster command stale: thrust zero, tilt held"
        else:
            level, message = "ok", "running"
        values = {
            "sim_time_s": f"{e.t_s:.6f}",
            "physics_rate_hz": f"{pacer.meter.rate_hz:.1f}",
            "physics_rate_setting_hz": f"{1.0 / e.dt:g}",
            "step_overruns": str(pacer.overruns),
            "controller_lockstep": str(controller_lockstep).lower(),
            "controller_timeouts": str(controller_timeouts),
            "command_stale": str(stale).lower(),
            "commands_accepted": str(e.counters.commands_accepted),
            "commands_rejected": str(e.counters.commands_rejected),
            "wind_n_e_d_mps": ", ".join(f"{v:.3f}" for v in e.wind_ned_mps),
            "wind_input_fresh": str(e.wind_input_fresh).lower(),
            "wind_inputs_accepted": str(e.counters.wind_inputs_accepted),
            "wind_inputs_rejected": str(e.counters.wind_inputs_rejected),
            "wind_turbulence": e.wind_config.turbulence,
            "gusts": str(e.counters.gusts),
            "tension_n": f"{e.aux[AUX_TENSION]:.3f}",
            "tension_margin_n": f"{e.tension_margin_n:.3f}",
            "armed": str(e.armed).lower(),
            "paused": str(e.paused).lower(),
            "fault": str(e.fault) if e.fault is not None else "",
            "faults": str(e.counters.faults),
        }
        return diagnostic_status("aerostat_sim", self.name, level, message, values)

    # --- outputs ------------------------------------------------------------------------------------------
    def _make_messages(self):
        """The high-rate outputs as prepared wire bytes (nodes/cdr.py: their numbers written in place each frame);
        the latched status topics as messages."""
        t = self.contract.topics
        fp = self.frame_prefix
        self.w_odom = cdr.odometry(prefixed(fp, t["odom"].frame), prefixed(fp, t["odom"].child_frame))
        self._covariance_flag = None
        self._set_covariance(COVARIANCE)
        self.w_offset = cdr.vector3_stamped(prefixed(fp, t["nacelle_offset"].frame))
        swing = t["nacelle_joint_states"]
        self.w_swing = cdr.joint_state(prefixed(fp, swing.frame), swing.joints, effort=False)
        self.w_wrench = {k: cdr.wrench_stamped(prefixed(fp, t[k].frame))
                         for k in ("thrust_wrench", "aero_wrench", "sling_wrench")}
        self.w_thrusters = cdr.joint_state(prefixed(fp, t["thruster_state"].frame or ""), t["thruster_state"].joints)
        self.w_wind = cdr.vector3_stamped(prefixed(fp, t["wind"].frame))
        self.m_armed = t["armed"].msg_class()
        self.m_fault = t["fault"].msg_class()
        odom_frame, body = prefixed(fp, t["odom"].frame), prefixed(fp, t["odom"].child_frame)
        self.w_tf = cdr.tf_message([(odom_frame, body), (body, prefixed(fp, self.contract.frames["nacelle"]))])
        self.sensor_outputs = SensorOutputs(self.sensors, self.contract, fp, self.pubs)
        self.power_outputs = PowerOutputs(self.power, self.contract, fp, self.pubs, self.log, self.name)
        self.w_tf_static = cdr.tf_message([(body, prefixed(fp, name)) for name in THRUSTER_NAMES]
                                          + [(body, frame) for frame, _ in self.sensor_outputs.static_transforms()])

    def publish_static_transforms(self):
        """/tf_static: base_link -> each thruster's and each sensor's mount (FLU, axes as base_link), latched."""
        w = self.w_tf_static
        mounts = [frames.frd_to_flu(r_frd).tolist()
                  for r_frd in thruster_positions_m(self.engine.params.derived.thruster_arm_m)]
        mounts += [translation for _, translation in self.sensor_outputs.static_transforms()]
        for i, translation in enumerate(mounts):
            w.set(f"stamp{i}", 0, 0)
            w.set(f"transform{i}", *translation, 0.0, 0.0, 0.0, 1.0)
        self.pubs["tf_static"].publish(w.data())

    def configure_sensors(self, values: dict):
        """The sensor parameters' values by name, from now; the mounts move on /tf_static."""
        self.sensors.configure(config_from_parameters(values, self.index), self.engine.t_s)
        self.sensor_outputs.covariances()
        self.publish_static_transforms()

    def configure_power(self, config: EnergyConfig):
        """The energy parameters' figures from now (the state of charge kept)."""
        self.power.configure(config)

    def _set_covariance(self, flag):
        """Odometry covariance: a small diagonal (ground truth); a held state after a model fault is flagged as the
        sensor messages flag invalid data, element 0 = -1."""
        if flag != self._covariance_flag:
            self._covariance_flag = flag
            cov = np.zeros(36)
            cov[::7] = COVARIANCE
            cov[0] = flag
            self.w_odom.set("pose_covariance", *cov)
            self.w_odom.set("twist_covariance", *cov)

    def publish_outputs(self, stamp=None):
        """Every output topic of the vehicle, stamped with its sim time (``stamp``: that time as (sec, nanosec),
        made once for all vehicles)."""
        e = self.engine
        x = e.x
        aux = e.outputs()
        stamp = stamp if stamp is not None else cdr.stamp_parts(e.t_s)
        pubs = self.pubs

        o = self.w_odom
        o.set("stamp", *stamp)
        self._set_covariance(-1.0 if e.fault is not None else COVARIANCE)
        w, qx, qy, qz = frames.attitude_enu_flu(x[PHI], x[THETA], x[PSI]).tolist()
        position_enu = frames.ned_to_enu(x[POSITION]).tolist()
        o.set("pose", *position_enu, qx, qy, qz, w)
        o.set("twist", *frames.frd_to_flu(x[VELOCITY]).tolist(), *frames.frd_to_flu(x[RATES]).tolist())
        pubs["odom"].publish(o.data())

        offset_flu = frames.frd_to_flu([x[LX], x[LY], e.params.derived.suspension_point_m[2] + aux[AUX_LZ]]).tolist()
        self.w_offset.set("stamp", *stamp)
        self.w_offset.set("vector", *offset_flu)
        pubs["nacelle_offset"].publish(self.w_offset.data())

        tf = self.w_tf                       # the same pose and offset as the odometry and nacelle/offset
        tf.set("stamp0", *stamp)
        tf.set("transform0", *position_enu, qx, qy, qz, w)
        tf.set("stamp1", *stamp)
        tf.set("transform1", *offset_flu, 0.0, 0.0, 0.0, 1.0)
        pubs["tf"].publish(tf.data())

        angles, rates = frames.nacelle_swing_angles(x[LX], x[LY], x[LX_DOT], x[LY_DOT], e.params.sling_length_m)
        self.w_swing.set("stamp", *stamp)
        self.w_swing.set("position", *angles)
        self.w_swing.set("velocity", *rates)
        pubs["nacelle_joint_states"].publish(self.w_swing.data())

        for key, force_frd, torque_frd in (("thrust_wrench", e.wrench[WRENCH_FORCE], e.wrench[WRENCH_MOMENT]),
                                           ("aero_wrench", aux[AUX_AERO_FORCE], aux[AUX_AERO_MOMENT]),
                                           ("sling_wrench", aux[AUX_SLING_FORCE], aux[AUX_SLING_MOMENT])):
            m = self.w_wrench[key]
            m.set("stamp", *stamp)
            m.set("wrench", *frames.frd_to_flu(force_frd).tolist(), *frames.frd_to_flu(torque_frd).tolist())
            pubs[key].publish(m.data())

        self.w_wind.set("stamp", *stamp)
        self.w_wind.set("vector", *frames.ned_to_enu(e.wind_ned_mps).tolist())
        pubs["wind"].publish(self.w_wind.data())

        th, a = self.w_thrusters, e.actuators
        th.set("stamp", *stamp)
        th.set("position", *a.tilt_rad.tolist())
        th.set("velocity", *a.tilt_rate_radps.tolist())
        th.set("effort", *a.thrust_n.tolist())
        pubs["thruster_state"].publish(th.data())
        self.power_outputs.publish()
        # the sensors last: the estimator answers their IMU sample, so the frame's swing and the rest are out first
        # and a controller on the estimate has them when its estimate comes (the lock-step stays repeatable)
        self.sensor_outputs.publish(e.t_s)

    @property
    def stopped(self) -> bool:
        return self.engine.paused or self.engine.fault is not None
