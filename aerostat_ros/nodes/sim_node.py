"""aerostat_sim: the real-time ROS 2 node over the simulation engine, for one vehicle or a fleet.

An adapter: names, types, frames and QoS come from msg_schemas/aerostat_sim.yaml; the physics, the actuators,
the watchdog and the command checks live in aerostat_ros.sim.engine; the pace in aerostat_ros.sim.pacing; frame
conversions in aerostat_ros.frames.  Two classes, one job each: ``VehicleSim`` is one vehicle's engine with its
topics and services (under the node's namespace, or its own in a fleet), ``AerostatSimNode`` keeps the one clock:
it paces, steps every vehicle together and publishes /clock.  Every message is stamped with sim time.
"""

from __future__ import annotations

import math
import os
import re
import sys
from dataclasses import dataclass

import numpy as np
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy

from aerostat_ros import contract, frames
from aerostat_ros.model.errors import ModelFault
from aerostat_ros.model.params import ParameterError, load_params, preset
from aerostat_ros.nodes import cdr
from aerostat_ros.nodes.rclpy_internals import RCLError
from aerostat_ros.nodes.common import (ThrottledLog, declare_parameters, model_params_of, prefixed, qos_of,
                                       quiet_publisher, request_age_s, run_node, seconds_of, stamp_of, vehicle_name)
from aerostat_ros.parameters.sim import PARAMS, WIND as WIND_PARAMS
from aerostat_ros.model.state import (AUX_AERO_FORCE, AUX_AERO_MOMENT, AUX_LZ, AUX_TENSION, AUX_SLING_FORCE, AUX_SLING_MOMENT, LX,
                                      LX_DOT, LY, LY_DOT, PHI, POSITION, PSI, RATES, THETA, VELOCITY, WRENCH_FORCE,
                                      WRENCH_MOMENT, zero_state)
from aerostat_ros.model.wind import SEVERITIES, WindConfig, dryden_intensity_and_scale
from aerostat_ros.sim.engine import CommandRejected, SimEngine, WindRejected
from aerostat_ros.sim.pacing import MAX_TICK_S, Pacer

COVARIANCE = 1e-9     # small non-zero diagonal: this is ground truth
CONTROLLER_RESEND_S = 0.2    # controller lock-step: the awaited frame is sent again this often (wall time)
WRITER_HISTORY = 1000        # samples each output's writer keeps for reliable repair (resident memory: no change seen)
MIN_REAL_TIME_FACTOR = 1e-3
VEHICLE_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")   # below it (other than 0, as fast as possible) sim time would all but stop
TURBULENCE_BY_LEVEL = ("none",) + SEVERITIES


def writer_qos(topic):
    """The contract's QoS, with a history of at least WRITER_HISTORY for a volatile topic: a reliable reader that
    falls behind (the recorder while the sim runs as fast as it can) is repaired from it instead of left with a
    gap.  Readers keep the contract's depth; a latched topic keeps its own (a late joiner gets only that)."""
    q = qos_of(topic)
    if q.durability == DurabilityPolicy.VOLATILE:
        q.depth = max(q.depth, WRITER_HISTORY)
    return q


@dataclass(frozen=True)
class VehicleSpec:
    """One vehicle of the sim: its namespace (None: the node's own), frame prefix, model and start position."""
    namespace: str | None
    frame_prefix: str
    params: object
    initial_state: np.ndarray


def parse_vehicles(entries, default_params, frame_prefix="") -> list:
    """The vehicles parameter as VehicleSpecs; ParameterError naming the bad entry."""
    if not entries:
        return [VehicleSpec(None, frame_prefix, default_params, zero_state())]
    out, seen = [], set()
    for entry in entries:
        text = str(entry).strip()
        where = ""
        if "@" in text:
            text, where = text.split("@", 1)
        name, _, model = text.partition(":")
        if not VEHICLE_NAME.fullmatch(name) or name in seen:
            raise ParameterError("vehicles", f"{entry!r}: a vehicle needs a unique name of letters, digits and _ "
                                             "(starting with a letter)")
        seen.add(name)
        if not model:
            params = default_params
        elif model.endswith((".yaml", ".yml")):
            params = load_params(model)
        else:
            params = preset(model)
        x = zero_state()
        if where:
            try:
                enu = [float(v) for v in where.split(",")]
            except ValueError:
                raise ParameterError("vehicles", f"{entry!r}: the start position is EAST,NORTH[,UP] in m") from None
            if len(enu) not in (2, 3) or not all(math.isfinite(v) and abs(v) <= 1e6 for v in enu):
                raise ParameterError("vehicles", f"{entry!r}: the start position is EAST,NORTH[,UP] in m, finite")
            x[POSITION] = frames.enu_to_ned(enu + [0.0] * (3 - len(enu)))
        out.append(VehicleSpec(name, f"{name}/", params, x))
    return out


def wind_config_of(values: dict, params, altitude_m: float, seed_offset: int = 0) -> WindConfig:
    """The WindConfig the node's wind parameters describe (values: name -> value), for a vehicle whose model
    parameters are ``params``; ValueError naming what is wrong."""
    base = {}
    if values["wind_file"]:
        import yaml

        try:
            with open(values["wind_file"]) as f:
                doc = yaml.safe_load(f) or {}
        except (OSError, yaml.YAMLError) as exc:
            raise ValueError(f"wind_file {values['wind_file']!r} cannot be read: {exc}") from None
        if not isinstance(doc, dict) or not isinstance(doc.get("wind"), dict):
            raise ValueError(f"wind_file {values['wind_file']!r} needs a 'wind:' mapping")
        base = WindConfig.from_dict(doc["wind"])
        base = {f: getattr(base, f) for f in ("profile_rows", "gusts", "sigma_mps", "scale_m", "turbulence",
                                              "mean_ned_mps")}
    mean = (np.asarray(params.wind_ned_mps, dtype=float) + np.asarray(base.get("mean_ned_mps", (0.0, 0.0, 0.0)))
            + frames.wind_ned_from_meteorological(values["wind_speed_mps"], values["wind_from_deg"],
                                                  values["wind_up_mps"]))
    level = TURBULENCE_BY_LEVEL[values["wind_turbulence_level"]]
    turbulence, sigma, scale = base.get("turbulence", "none"), base.get("sigma_mps", (0.0,) * 3), \
        base.get("scale_m", (100.0,) * 3)
    if level != "none":
        turbulence = level
        if values["wind_turbulence_intensity_mps"] > 0:
            _, scale_by_level = dryden_intensity_and_scale(max(altitude_m, 0.0), level)
            turbulence, sigma, scale = "custom", (values["wind_turbulence_intensity_mps"],) * 3, \
                tuple(scale_by_level)
    return WindConfig(mean_ned_mps=tuple(mean), profile_rows=base.get("profile_rows", ()), turbulence=turbulence,
                      sigma_mps=tuple(sigma), scale_m=tuple(scale), seed=int(values["wind_seed"]) + seed_offset,
                      reference_speed_floor_mps=values["wind_reference_speed_floor_mps"],
                      gusts=base.get("gusts", ()))


class VehicleSim:
    """One vehicle: its engine, and its topics, services, messages and status on the node."""

    def __init__(self, node: "AerostatSimNode", spec: VehicleSpec, physics_rate_hz, command_timeout_s, start_armed,
                 fleet: bool, index: int = 0, wind_values: dict = None):
        self.node = node
        self.spec = spec
        self.fleet = fleet
        self.index = index
        self.contract = node.contract
        self.engine = SimEngine(spec.params, physics_rate_hz, command_timeout_s, initial_state=spec.initial_state,
                                start_armed=start_armed, wind_input_timeout_s=wind_values["wind_input_timeout_s"])
        self.set_wind(wind_values)
        self.name = spec.namespace or vehicle_name(node)
        self.frame_prefix = spec.frame_prefix
        t = self.contract.topics
        self.pubs = {key: quiet_publisher(node, topic.msg_class, self._name(topic.name), writer_qos(topic))
                     for key, topic in t.items()
                     if topic.direction == "publish" and key not in ("clock", "diagnostics")}
        self.allocator = None
        if node.allocator_in_process:
            self.allocator = node.make_allocator(spec, self._on_command)
        else:
            cmd = t["thruster_command"]
            node.create_subscription(cmd.msg_class, self._name(cmd.name), self._on_command, qos_of(cmd))
        wind_in = t["wind_input"]
        self.wind_frame = prefixed(spec.frame_prefix, wind_in.frame)
        node.create_subscription(wind_in.msg_class, self._name(wind_in.name), self._on_wind_input, qos_of(wind_in))
        s = self.contract.services
        node.create_service(s["trigger_gust"].srv_class, self._name(s["trigger_gust"].name), self._on_trigger_gust)
        self.reset_service = node.create_service(s["reset"].srv_class, self._name(s["reset"].name), self._on_reset)
        node.create_service(s["pause"].srv_class, self._name(s["pause"].name), self._on_pause)
        self.arm_service = node.create_service(s["arm"].srv_class, self._name(s["arm"].name), self._on_arm)
        node.create_service(s["step"].srv_class, self._name(s["step"].name), node.on_step)
        self._make_messages()
        self.throttled = ThrottledLog(node.get_logger())
        self.reported_fault = None
        self._status_sent = {}
        self.awaiting_s = None            # controller lock-step: the frame whose command is awaited

    def _name(self, name):
        return name if self.spec.namespace is None else contract.resolve(name, "/" + self.spec.namespace)

    @property
    def log(self):
        return self.node.get_logger()

    # --- commands and services ----------------------------------------------------------------------------
    def _on_command(self, msg):
        try:
            self.engine.command(msg.name, msg.position, msg.effort)
            self.node.command_arrived(self, seconds_of(msg.header.stamp))
        except CommandRejected as exc:
            self.throttled.warning("command", f"{self.name}: thruster command rejected "
                                              f"({self.engine.counters.commands_rejected} so far), keeping the last "
                                              f"good one: {exc}")
        except Exception as exc:  # noqa: BLE001 - the node never dies from input it receives
            self.throttled.warning("command", f"{self.name}: thruster command could not be read: {exc!r}")

    def set_wind(self, values: dict):
        """The wind of the node's parameters (values: name -> value) for this vehicle; ValueError if it can't be."""
        config = wind_config_of(values, self.spec.params, self.engine.altitude_m, self.index)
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
        direction = frames.wind_ned_from_meteorological(1.0, n.get_parameter("wind_gust_from_deg").value)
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
        response.message = "paused" if self.engine.paused else "running"
        return response

    def _on_arm(self, request, response):
        if self.node.too_old(self.arm_service, "arm" if request.data else "disarm", response):
            return response
        self.engine.armed = bool(request.data)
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

    def diagnostic_status(self, pacer, controller_timeouts, controller_lockstep) -> DiagnosticStatus:
        e = self.engine
        st = DiagnosticStatus(name="aerostat_sim", hardware_id=self.name)
        stale = e.command_stale
        if e.fault is not None:
            st.level, st.message = DiagnosticStatus.ERROR, f"model fault: {e.fault}"
        elif stale:
            st.level, st.message = DiagnosticStatus.WARN, "thruster command stale: thrust zero, tilt held"
        else:
            st.level, st.message = DiagnosticStatus.OK, "running"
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
        st.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        return st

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
        o.set("pose", *frames.ned_to_enu(x[POSITION]).tolist(), qx, qy, qz, w)
        o.set("twist", *frames.frd_to_flu(x[VELOCITY]).tolist(), *frames.frd_to_flu(x[RATES]).tolist())
        pubs["odom"].publish(o.data())

        lz = aux[AUX_LZ]
        self.w_offset.set("stamp", *stamp)
        self.w_offset.set("vector", *frames.frd_to_flu([x[LX], x[LY], e.params.derived.suspension_point_m[2] + lz])
                          .tolist())
        pubs["nacelle_offset"].publish(self.w_offset.data())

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

    @property
    def stopped(self) -> bool:
        return self.engine.paused or self.engine.fault is not None


class AerostatSimNode(Node):
    """The one clock: parameters, pacing, stepping every vehicle together, /clock and /diagnostics."""

    def __init__(self, **kwargs):
        self.contract = contract.load("aerostat_sim")
        super().__init__(self.contract.node, namespace=contract.DEFAULT_NAMESPACE, **kwargs)
        p = declare_parameters(self, PARAMS)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        model_params = model_params_of(p)
        self.dt = 1.0 / p["physics_rate_hz"]
        specs = parse_vehicles(p["vehicles"], model_params, p["frame_prefix"])
        self.fleet = bool(p["vehicles"])
        self.wind_values = {k: p[k] for k in WIND_PARAMS + ("wind_input_timeout_s",)}
        self.allocator_in_process, self.allocator_params_file = p["allocator_in_process"], p["allocator_params_file"]
        if self.allocator_params_file and not os.access(self.allocator_params_file, os.R_OK):
            raise ParameterError("allocator_params_file", f"{self.allocator_params_file!r} cannot be read")
        try:
            self.vehicles = [VehicleSim(self, spec, p["physics_rate_hz"], p["command_timeout_s"], p["start_armed"],
                                        self.fleet, k, self.wind_values) for k, spec in enumerate(specs)]
        except ParameterError:
            raise                                  # a vehicle's own (its allocator's) parameter, named as it is
        except ValueError as exc:
            raise ParameterError("wind", str(exc)) from None
        for name in ("publish_rate_hz", "real_time_factor"):
            reason = self._refusal(name, p[name])
            if reason:
                raise ParameterError(name, reason)
        self.steps = 0                   # the fleet's clock, in physics steps
        self.publish_rate_hz = p["publish_rate_hz"]
        self.pacer = Pacer(self.dt, p["real_time_factor"])
        self.lockstep = p["lockstep"]
        self.lockstep_steps = p["lockstep_steps"]
        self.clock_rate_hz = min(p["clock_rate_hz"], 1.0 / self.dt)
        self.controller_lockstep = p["controller_lockstep"]
        self.controller_timeout_s = p["controller_timeout_s"]
        self.controller_timeouts = 0
        self._awaiting_since = 0.0
        t = self.contract.topics
        self.pub_clock = (quiet_publisher(self, t["clock"].msg_class, t["clock"].name, qos_of(t["clock"]))
                          if p["publish_clock"] else None)
        self.w_clock = cdr.clock()
        self.pub_diag = self.create_publisher(t["diagnostics"].msg_class, t["diagnostics"].name,
                                              qos_of(t["diagnostics"]))
        self.throttled = ThrottledLog(self.get_logger())
        self._held_published_s = -math.inf
        # the sim keeps its own pace on the wall clock whatever use_sim_time says: it is the source of /clock
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.timer = self.create_timer(self._tick_period_s(), self._on_tick, clock=self.steady)
        self.create_timer(1.0, self._publish_diagnostics, clock=self.steady)
        self._publish_outputs()
        self.get_logger().info(
            f"aerostat_sim: {len(self.vehicles)} vehicle(s) ({', '.join(v.name for v in self.vehicles)}), "
            f"{1.0 / self.dt:g} Hz physics, {self.publish_rate_hz:g} Hz publishing, "
            f"real_time_factor {self.pacer.real_time_factor:g}{', lock-step' if self.lockstep else ''}")

    @property
    def t_s(self):
        return self.steps * self.dt

    # --- in-process allocators (allocator_in_process) ----------------------------------------------------
    def make_allocator(self, spec: VehicleSpec, deliver):
        """An aerostat_allocator node for one vehicle, in this process: the vehicle's namespace, frame prefix and
        model, on sim time, its own parameter file; its commands go to ``deliver``."""
        from rclpy.parameter import Parameter

        from aerostat_ros.nodes.allocator_node import AllocatorNode

        args = ["--ros-args", "--params-file", self.allocator_params_file] if self.allocator_params_file else None
        try:
            return AllocatorNode(model_params=spec.params, deliver=deliver, context=self.context,
                                 namespace=self.get_namespace() if spec.namespace is None else "/" + spec.namespace,
                                 cli_args=args, use_global_arguments=False,
                                 parameter_overrides=[Parameter("use_sim_time", value=True),
                                                      Parameter("frame_prefix", value=spec.frame_prefix)])
        except RCLError as exc:                   # the file is no parameter file
            raise ParameterError("allocator_params_file",
                                 f"{self.allocator_params_file!r}: {str(exc).splitlines()[0]}") from None

    @property
    def companions(self) -> list:
        """The nodes this one hosts in its process (run_node spins and destroys them with it)."""
        return [v.allocator for v in self.vehicles if v.allocator is not None]

    @property
    def stopped(self) -> bool:
        """Every vehicle paused or faulted: the clock stands still."""
        return all(v.stopped for v in self.vehicles)

    # --- parameters ---------------------------------------------------------------------------------------
    def _on_set_parameters(self, changes):
        for prm in changes:
            reason = self._refusal(prm.name, prm.value)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        wind = {prm.name: prm.value for prm in changes if prm.name in WIND_PARAMS}
        if wind:
            values = {**self.wind_values, **wind}
            try:                                  # every vehicle's new wind is made before any is changed
                for v in self.vehicles:
                    v.engine.make_wind_field(wind_config_of(values, v.spec.params, v.engine.altitude_m, v.index))
            except (ValueError, WindRejected) as exc:
                return SetParametersResult(successful=False, reason=f"wind refused: {exc}")
            self.wind_values = values
            for v in self.vehicles:
                v.set_wind(values)
            self.get_logger().info(f"wind set: {', '.join(f'{k} = {x}' for k, x in wind.items())}")
        for prm in changes:
            if prm.name == "publish_rate_hz":
                self.publish_rate_hz = prm.value
            elif prm.name == "real_time_factor":
                self.pacer.set_real_time_factor(prm.value, self.steps)
                self._reset_timer()
            elif prm.name == "lockstep":
                self.lockstep = prm.value
                self.anchor()
            elif prm.name == "lockstep_steps":
                self.lockstep_steps = prm.value
            elif prm.name == "controller_lockstep":
                self.controller_lockstep = prm.value
                for v in self.vehicles:
                    v.awaiting_s = None
                self.anchor()
                self._reset_timer()
            elif prm.name == "controller_timeout_s":
                self.controller_timeout_s = prm.value
                self._reset_timer()
            elif prm.name == "command_timeout_s":
                for v in self.vehicles:
                    v.engine.command_timeout_s = prm.value
            elif prm.name == "wind_input_timeout_s":
                self.wind_values["wind_input_timeout_s"] = prm.value
                for v in self.vehicles:
                    v.engine.wind_input_timeout_s = prm.value
        return SetParametersResult(successful=True)

    def _refusal(self, name, value):
        """Why a value the descriptor's range lets through is still refused ('' when it is fine)."""
        if name == "publish_rate_hz" and value > 1.0 / self.dt:
            return f"publish_rate_hz must not exceed physics_rate_hz ({1.0 / self.dt:g})"
        if name == "real_time_factor" and 0.0 < value < MIN_REAL_TIME_FACTOR:
            return f"real_time_factor: 0 (as fast as possible) or {MIN_REAL_TIME_FACTOR:g}..10000, got {value:g}"
        return ""

    def too_old(self, service, what, response):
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

    # --- time (the pace itself is aerostat_ros.sim.pacing) -----------------------------------------------------
    def _tick_period_s(self):
        period = self.pacer.tick_period_s()
        if self.controller_lockstep and not self.lockstep:
            # the round trip sets the pace (command_arrived): the timer only starts, re-sends and times out, so it
            # need not wake the node more often than half the time-out (nor less often than MAX_TICK_S)
            period = max(period, min(MAX_TICK_S, 0.5 * self.controller_timeout_s))
        return period

    def _reset_timer(self):
        self.timer.cancel()
        self.destroy_timer(self.timer)
        self.timer = self.create_timer(self._tick_period_s(), self._on_tick, clock=self.steady)

    def anchor(self):
        self.pacer.anchor(self.steps)

    def vehicle_reset(self):
        """One vehicle alone: its reset takes the clock back to 0 too (a fleet's clock runs on)."""
        if not self.fleet:
            self.steps = 0
        self.anchor()

    def _on_tick(self):
        if self.controller_lockstep and not self.lockstep and not self.stopped:
            self._controller_tick()
        elif self.lockstep or self.stopped:
            self.anchor()
            if not self.lockstep:
                self._publish_held()
        else:
            self.pacer.tick(self.steps, self._advance, self._steps_per_publish())
        self._check_faults()

    def _publish_held(self):
        """Paused or faulted, the state does not move, but it is still published at the publishing rate (of wall
        time, sim time standing still), so subscribers see a live simulator holding its state, not silence."""
        now = self.steady.now().nanoseconds * 1e-9
        if now - self._held_published_s >= 1.0 / self.publish_rate_hz:
            self._held_published_s = now
            self._publish_outputs()

    def _steps_per_publish(self):
        return max(1, int(round(1.0 / (self.publish_rate_hz * self.dt))))

    def _steps_per_clock(self):
        return max(1, int(round(1.0 / (self.clock_rate_hz * self.dt))))

    def _step_all(self, n) -> int:
        """n physics steps of every vehicle that can move (paused or faulted ones hold); the steps the clock
        advanced (0 when none could move)."""
        done = max(v.engine.step(n) for v in self.vehicles)
        self.steps += done
        return done

    def _advance(self, n):
        """Step up to n, never past the next publishing or /clock instant, and publish what is due there."""
        per, per_clock = self._steps_per_publish(), self._steps_per_clock()
        done = self._step_all(min(n, per - self.steps % per, per_clock - self.steps % per_clock))
        if done and self.steps % per == 0:
            self._publish_outputs()
        elif done and self.steps % per_clock == 0:
            self._publish_clock()
        return done

    # --- controller lock-step: the sim waits for the controller (as PX4 SITL's lock-step with Gazebo) --------------
    def _controller_frame(self):
        """Advance one publishing period and publish the frame; then wait for each vehicle's command stamped at or
        after it."""
        per, per_clock = self._steps_per_publish(), self._steps_per_clock()
        target = self.steps + (per - self.steps % per)
        passed = []                                 # the /clock instants (clock_rate_hz) the frame steps through
        while self.steps < target:
            if not self._step_all(min(target - self.steps, per_clock - self.steps % per_clock)):
                break
            if self.steps < target and self.steps % per_clock == 0:
                passed.append(self._clock_stamp())
        # the outputs first, then those instants' /clock and the frame's: the controller has its odometry at once
        # and takes its /clock while the sim waits (the clock still never goes back)
        self._publish_outputs(passed)
        for v in self.vehicles:
            v.awaiting_s = v.engine.t_s
        self._awaiting_since = self.steady.now().nanoseconds * 1e-9

    def _awaiting(self):
        return [v for v in self.vehicles if v.awaiting_s is not None and not v.stopped]

    def _controller_tick(self):
        """From the timer: start, re-send the awaited frame now and then (a controller that joins late sees it),
        or give up waiting after controller_timeout_s (counted)."""
        now = self.steady.now().nanoseconds * 1e-9
        if self.steps == 0 and all(v.awaiting_s is None for v in self.vehicles):
            for v in self.vehicles:
                v.awaiting_s = 0.0                  # the first frame
            self._awaiting_since = now
            self._publish_outputs()
            return
        if self._awaiting():
            if now - self._awaiting_since < self.controller_timeout_s:
                if now - self._held_published_s >= CONTROLLER_RESEND_S:
                    self._held_published_s = now
                    self._publish_outputs()         # the same frame again: same stamp, same state
                return
            self.controller_timeouts += 1
            self.throttled.warning("controller", f"no command for {[v.name for v in self._awaiting()]} within "
                                                 f"controller_timeout_s ({self.controller_timeouts} so far): going "
                                                 "on with the last ones")
        self._controller_frame()

    def command_arrived(self, vehicle, stamp_s):
        if vehicle.awaiting_s is not None and stamp_s >= vehicle.awaiting_s - 1e-9:
            vehicle.awaiting_s = None
            if self.controller_lockstep and not self.lockstep and not self.stopped and not self._awaiting():
                self._controller_frame()            # at once: the round trip sets the pace

    def _check_faults(self):
        if any([v.check_fault() for v in self.vehicles]):
            self._publish_diagnostics()

    # --- the step service (every vehicle's sim/step steps the whole sim: one clock) ---------------------------------
    def on_step(self, request, response):
        if not self.lockstep:
            response.success, response.message = False, "not in lock-step mode (set parameter lockstep:=true)"
            return response
        if self.stopped:
            self._publish_outputs()              # the held state, flagged, for a controller waiting on it
            faults = [f"{v.name}: {v.engine.fault}" for v in self.vehicles if v.engine.fault is not None]
            response.success = False
            response.message = (f"model fault, reset first: {'; '.join(faults)}" if faults else "paused")
            return response
        done = 0
        for _ in range(self.lockstep_steps):       # /clock every physics step, the outputs at the end
            if not self._step_all(1):
                break
            done += 1
            if done < self.lockstep_steps:
                self._publish_clock()
        self._publish_outputs()
        self._check_faults()
        ok = done == self.lockstep_steps and not any(v.engine.fault is not None for v in self.vehicles)
        response.success = ok
        faults = "; ".join(str(v.engine.fault) for v in self.vehicles if v.engine.fault is not None)
        response.message = (f"stepped {done} to t = {self.t_s:.6f} s" if ok
                            else f"stepped {done} of {self.lockstep_steps}: {faults or 'paused'}")
        return response

    # --- outputs ------------------------------------------------------------------------------------------
    def _publish_outputs(self, clocks_before=()):
        """Every vehicle's outputs, then /clock: at ``clocks_before`` (earlier instants not yet sent), and now."""
        stamp = self._clock_stamp()
        for v in self.vehicles:
            v.publish_outputs(stamp if not self.fleet else None)
        for earlier in clocks_before:
            self._publish_clock(earlier)
        self._publish_clock(stamp)

    def _clock_stamp(self):
        """The clock's time as (sec, nanosec)."""
        return cdr.stamp_parts(self.vehicles[0].engine.t_s if not self.fleet else self.t_s)

    def _publish_clock(self, stamp=None):
        if self.pub_clock is not None:
            self.w_clock.set("stamp", *(stamp if stamp is not None else self._clock_stamp()))
            self.pub_clock.publish(self.w_clock.data())

    def _publish_diagnostics(self):
        msg = self.contract.topic("diagnostics").msg_class()
        msg.header.stamp = stamp_of(self.vehicles[0].engine.t_s if not self.fleet else self.t_s)
        msg.status = [v.diagnostic_status(self.pacer, self.controller_timeouts, self.controller_lockstep)
                      for v in self.vehicles]
        self.pub_diag.publish(msg)


def main(args=None):
    return run_node("aerostat_sim", AerostatSimNode, (ParameterError, OSError, ModelFault), args)


if __name__ == "__main__":
    sys.exit(main())
