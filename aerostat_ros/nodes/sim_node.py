"""aerostat_sim: the real-time ROS 2 node over the simulation engine, for one vehicle or a fleet.

An adapter: names, types, frames and QoS come from msg_schemas/aerostat_sim.yaml; the physics, the actuators,
the watchdog and the command checks live in aerostat_ros.sim.engine; how the clock advances (free run, the step
service, the controller lock-step) in aerostat_ros.sim.stepping; the vehicles of a fleet in aerostat_ros.sim.fleet.
Each vehicle's topics and services are a ``VehicleSim`` (nodes/sim_vehicle.py); this node keeps the one clock: its
parameters, the wall-clock timer that drives the stepper, /clock and /diagnostics.  Every message is stamped with
sim time.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import rclpy
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter

from aerostat_ros import contract
from aerostat_ros.energy.config import energy_config_from, value_refusal as energy_refusal
from aerostat_ros.energy.params import NAMES as ENERGY_NAMES
from aerostat_ros.model.errors import ModelFault
from aerostat_ros.model.params import ParameterError, bounded
from aerostat_ros.model.wind import WindConfig
from aerostat_ros.nodes import cdr
from aerostat_ros.nodes.diagnostics import add_values, raise_level
from aerostat_ros.nodes.guard import ThrottledLog
from aerostat_ros.nodes.node_parameters import CheckedParameters, declare_parameters, model_params_of
from aerostat_ros.nodes.runner import run_node
from aerostat_ros.nodes.timing import SimTime, request_age_s
from aerostat_ros.nodes.topics import qos_of, quiet_publisher, stamp_of
from aerostat_ros.nodes.components import component_class
from aerostat_ros.nodes.rclpy_internals import RCLError
from aerostat_ros.nodes.sim_interfaces import SimulationInterfaces
from aerostat_ros.nodes.sim_vehicle import VehicleSim
from aerostat_ros.nodes.sim_sensors import fault_over
from aerostat_ros.param import by_name, config_from
from aerostat_ros.parameters import sensors as sensor_params
from aerostat_ros.parameters.sim import PARAMS, WIND as WIND_PARAMS
from aerostat_ros.sensors.config import offset_frd
from aerostat_ros.share import share_path
from aerostat_ros.sensors.faults import FaultRejected, SensorFault
from aerostat_ros.sim.engine import WindRejected
from aerostat_ros.sim.fleet import VehicleSpec, model_label, parse_vehicles
from aerostat_ros.sim.params import STEPPING_PARAMS
from aerostat_ros.sim.stepping import SteppingConfig, Stepper

SENSOR_TABLE = by_name(sensor_params.PARAMS)
MIN_REAL_TIME_FACTOR = 1e-3   # below it (other than 0, as fast as possible) sim time would all but stop
STEPPING = by_name(STEPPING_PARAMS)      # the stepper's parameters: it takes those set while it runs as they are


class AerostatSimNode(CheckedParameters, Node):
    """The one clock: parameters, the stepper's timer, every vehicle stepped together, /clock and /diagnostics.
    It is the stepper's Fleet (aerostat_ros.sim.stepping)."""

    def __init__(self, **kwargs):
        self.contract = contract.load("aerostat_sim")
        super().__init__(self.contract.node, namespace=contract.DEFAULT_NAMESPACE, **kwargs)
        p = declare_parameters(self, PARAMS)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        model_params = model_params_of(p)
        self.dt = 1.0 / p["physics_rate_hz"]
        specs = parse_vehicles(p["vehicles"], model_params, p["frame_prefix"],
                               model_label(p["model_params_file"], p["model_preset"]))
        self.fleet = bool(p["vehicles"])
        self.wind_values = {k: p[k] for k in WIND_PARAMS + ("wind_input_timeout_s",)}
        self.sensor_values = {k: p[k] for k in sensor_params.NAMES}
        self.energy_values = {k: p[k] for k in ENERGY_NAMES}
        try:
            self.energy = energy_config_from(self.energy_values)
        except ValueError as exc:
            raise ParameterError("energy", str(exc)) from None
        for name in sensor_params.NAMES:
            reason = self._refusal(name, p[name])
            if reason:
                raise ParameterError(name, reason)
        self.allocator_in_process, self.allocator_params_file = p["allocator_in_process"], p["allocator_params_file"]
        if self.allocator_params_file and not os.access(self.allocator_params_file, os.R_OK):
            raise ParameterError("allocator_params_file", f"{self.allocator_params_file!r} cannot be read")
        self._model_folders = [share_path("config")] + [Path(f) for f in p["model_folders"]]
        not_folders = [f for f in p["model_folders"] if not Path(f).is_dir()]
        if not_folders:
            raise ParameterError("model_folders", f"not folders: {bounded(', '.join(not_folders))}")
        for name in ("publish_rate_hz", "real_time_factor"):
            reason = self._refusal(name, p[name])
            if reason:
                raise ParameterError(name, reason)
        self.stepper = Stepper(self.dt, config_from(SteppingConfig, STEPPING_PARAMS, p), self, time.monotonic)
        try:
            self.vehicles = [self._make_vehicle(spec, k) for k, spec in enumerate(specs)]
        except ParameterError:
            raise                                  # a vehicle's own (its allocator's) parameter, named as it is
        except ValueError as exc:
            raise ParameterError("wind", str(exc)) from None
        t = self.contract.topics
        self.pub_clock = (quiet_publisher(self, t["clock"].msg_class, t["clock"].name, qos_of(t["clock"]))
                          if p["publish_clock"] else None)
        self.w_clock = cdr.clock()
        self.pub_diag = self.create_publisher(t["diagnostics"].msg_class, t["diagnostics"].name,
                                              qos_of(t["diagnostics"]))
        self.throttled = ThrottledLog(self.get_logger())
        # the sim keeps its own pace on the wall clock whatever use_sim_time says: it is the source of /clock
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.timer = self.create_timer(self.stepper.tick_period_s(), self._on_tick, clock=self.steady)
        self.create_timer(1.0, self._publish_diagnostics, clock=self.steady)
        for name in sensor_params.FAULTS:
            if p[name]:
                self._inject_fault(name, p[name], self.sensor_values)
        self.interfaces = SimulationInterfaces(self)
        self._short_logged = False
        self.publish_outputs()
        c = self.stepper.config
        self.get_logger().info(
            f"aerostat_sim: {len(self.vehicles)} vehicle(s) ({', '.join(v.name for v in self.vehicles)}), "
            f"{1.0 / self.dt:g} Hz physics, {c.publish_rate_hz:g} Hz publishing, "
            f"real_time_factor {c.real_time_factor:g}{', lock-step' if c.lockstep else ''}")

    def _make_vehicle(self, spec: VehicleSpec, index: int) -> VehicleSim:
        p = {name: self.get_parameter(name).value for name in ("physics_rate_hz", "command_timeout_s", "start_armed")}
        return VehicleSim(self, spec, p["physics_rate_hz"], p["command_timeout_s"], p["start_armed"], self.fleet,
                          index, self.wind_values, self.sensor_values, self.energy)

    # --- the vehicles, as the standard simulator interface sees them (nodes/sim_interfaces.py) ---------------------
    def vehicle(self, name: str):
        return next((v for v in self.vehicles if v.name == name), None)

    def vehicle_names(self) -> list:
        return [v.name for v in self.vehicles]

    def world_frames(self) -> list:
        """Every vehicle's odom frame: each is the world (one origin, ENU)."""
        return [v.world_frame for v in self.vehicles]

    def model_folders(self) -> list:
        """The package's config/ and the model_folders parameter's (checked at start): where spawned models come
        from."""
        return self._model_folders

    def spawn_vehicle(self, name, namespace, params, label, initial_state) -> str:
        """A vehicle added to the running sim on its clock, its topics, services, frames and hosted allocator with
        it; '' when done, else why not (nothing is left of it)."""
        spec = VehicleSpec(namespace, f"{name}/", params, initial_state, label)
        was_fleet = self.fleet
        self._set_fleet(True)                    # the new vehicle is made on the fleet's clock
        try:
            v = self._make_vehicle(spec, max(u.index for u in self.vehicles) + 1)
        except (ParameterError, ValueError, WindRejected, FaultRejected) as exc:
            self._set_fleet(was_fleet)           # a refused spawn changes nothing
            return f"the vehicle cannot be made: {exc}"
        v.name = name
        v.spawned = True
        v.engine.start_at(self.stepper.steps)
        if v.engine.fault is not None:
            v.destroy()
            self._set_fleet(was_fleet)
            return f"the model faults in its start state: {v.engine.fault}"
        self._host(v.allocator)
        self.vehicles.append(v)
        self.publish_outputs()
        self.get_logger().info(f"spawned {name} ({label}) under /{namespace} at t = {v.engine.t_s:.3f} s")
        return ""

    def _set_fleet(self, fleet: bool):
        """From a first spawn on, the clock is the fleet's: a vehicle's reset keeps it."""
        self.fleet = fleet
        for v in self.vehicles:
            v.fleet = fleet

    def _host(self, companion):
        """A node made while the sim runs (a spawned vehicle's allocator) spins with it, on sim time."""
        if companion is None or self.executor is None:
            return
        companion.sim_time = SimTime(companion)
        self.executor.add_node(companion)

    def delete_vehicle(self, v: VehicleSim):
        self.vehicles.remove(v)
        v.destroy()
        self.stepper.awaiting.pop(v.name, None)
        self.get_logger().info(f"deleted {v.name}")

    def reset_world(self, time: bool, state: bool, spawned: bool):
        """The standard reset's scopes: the vehicles spawned at run time go, every vehicle back to its start, the
        clock back to 0."""
        if spawned:
            for v in [v for v in self.vehicles if v.spawned]:
                self.delete_vehicle(v)
        for v in self.vehicles:
            if state:
                v.engine.reset(keep_time=True)
                v.reported_fault = None
                v.publish_status()
            if time:
                v.engine.restart_clock()
        if time:
            self.stepper.steps = 0
            self.stepper.awaiting.clear()
        self.stepper.anchor()
        self.publish_outputs()
        self.get_logger().info("reset: " + ", ".join(k for k, on in (("time", time), ("state", state),
                                                                     ("spawned", spawned)) if on))

    def quit_soon(self):
        """QUITTING: the answer goes out, then the node shuts down as on Ctrl-C."""
        def shut_down():
            rclpy.try_shutdown(context=self.context)
        self.create_timer(0.2, shut_down, clock=self.steady)

    # --- in-process allocators (allocator_in_process) ----------------------------------------------------
    def make_allocator(self, spec: VehicleSpec, deliver):
        """An aerostat_allocator node for one vehicle, in this process: the vehicle's namespace, frame prefix and
        model, on sim time, its own parameter file; its commands go to ``deliver``."""
        args = ["--ros-args", "--params-file", self.allocator_params_file] if self.allocator_params_file else None
        try:
            return component_class("aerostat_allocator")(
                model_params=spec.params, deliver=deliver, context=self.context,
                namespace=self.get_namespace() if spec.namespace is None else "/" + spec.namespace, cli_args=args,
                use_global_arguments=False, parameter_overrides=[Parameter("use_sim_time", value=True),
                                                                 Parameter("frame_prefix", value=spec.frame_prefix)])
        except RCLError as exc:                   # the file is no parameter file
            raise ParameterError("allocator_params_file",
                                 f"{self.allocator_params_file!r}: {str(exc).splitlines()[0]}") from None

    @property
    def companions(self) -> list:
        """The nodes this one hosts in its process (run_node spins and destroys them with it)."""
        return [v.allocator for v in self.vehicles if v.allocator is not None]

    # --- parameters ---------------------------------------------------------------------------------------
    def _on_set_parameters(self, changes):
        for prm in changes:
            reason = self._refusal(prm.name, prm.value)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        # everything a set asks is made before anything is changed: a refused set (atomic or not) changes nothing
        wind = {prm.name: prm.value for prm in changes if prm.name in WIND_PARAMS}
        wind_values = {**self.wind_values, **wind}
        if wind:
            try:                                  # every vehicle's new wind is made before any is changed
                for v in self.vehicles:
                    v.engine.make_wind_field(WindConfig.from_parameters(wind_values, v.spec.params.wind_ned_mps,
                                                                        v.engine.altitude_m, v.index))
            except (ValueError, WindRejected) as exc:
                return SetParametersResult(successful=False, reason=f"wind refused: {exc}")
        sensors = {prm.name: prm.value for prm in changes if prm.name in SENSOR_TABLE}
        sensor_values = {**self.sensor_values, **sensors}
        try:
            made = [(n, self._fault(n, v, sensor_values)) for n, v in sensors.items() if n in sensor_params.FAULTS]
        except FaultRejected as exc:
            return SetParametersResult(successful=False, reason=f"fault refused: {exc}")
        energy = {prm.name: prm.value for prm in changes if prm.name in ENERGY_NAMES}
        energy_values = {**self.energy_values, **energy}
        config = None
        if energy:
            try:
                config = energy_config_from(energy_values, changed=energy)
            except ValueError as exc:
                return SetParametersResult(successful=False, reason=f"energy refused: {exc}")
        if wind:
            self.wind_values = wind_values
            for v in self.vehicles:
                v.set_wind(wind_values)
            self.get_logger().info(f"wind set: {', '.join(f'{k} = {x}' for k, x in wind.items())}")
        if sensors:
            self.sensor_values = sensor_values
            if set(sensors) - set(sensor_params.FAULTS):
                for v in self.vehicles:
                    v.configure_sensors(sensor_values)
            for name, fault in made:
                self._apply_fault(name, fault)
        if energy:
            self.energy_values, self.energy = energy_values, config
            for v in self.vehicles:
                v.configure_power(config)
        stepping = {prm.name: prm.value for prm in changes if prm.name in STEPPING and not STEPPING[prm.name].read_only}
        if stepping:
            period = self.stepper.tick_period_s()
            self.stepper.set(**stepping)
            if self.stepper.tick_period_s() != period:
                self._reset_timer()
        for prm in changes:
            if prm.name == "command_timeout_s":
                for v in self.vehicles:
                    v.engine.command_timeout_s = prm.value
            elif prm.name == "wind_input_timeout_s":
                self.wind_values["wind_input_timeout_s"] = prm.value
                for v in self.vehicles:
                    v.engine.wind_input_timeout_s = prm.value
        return SetParametersResult(successful=True)

    def _refusal(self, name, value):
        """Why a value the descriptor's range lets through is still refused ('' when it is fine)."""
        if name in SENSOR_TABLE:
            if name.endswith("_rate_hz") and value > 1.0 / self.dt:
                return f"{name} must not exceed physics_rate_hz ({1.0 / self.dt:g})"
            return ""
        if name in ENERGY_NAMES:
            return energy_refusal(name, value)        # a curve with its other half: energy_config_from, merged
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

    # --- sensor faults -------------------------------------------------------------------------------------
    def _fault(self, name, kind, values):
        """The fault a *_fault parameter asks for, from now (None: clear), or FaultRejected."""
        if not kind:
            return None
        sensor = name[:-len("_fault")]
        return SensorFault.make(sensor, kind, self.stepper.t_s if self.fleet else self.vehicles[0].engine.t_s,
                                values[f"{sensor}_fault_duration_s"],
                                offset_frd(sensor, values[f"{sensor}_fault_offset"]))

    def _apply_fault(self, name, fault):
        sensor = name[:-len("_fault")]
        for v in self.vehicles:
            if fault is None:
                v.sensors.clear(sensor)
            else:
                v.sensors.inject(fault)
        self.get_logger().info(f"{sensor}: fault cleared" if fault is None else f"{sensor}: {fault.describe()}")

    def _inject_fault(self, name, kind, values):
        try:
            self._apply_fault(name, self._fault(name, kind, values))
        except FaultRejected as exc:
            raise ParameterError(name, str(exc)) from None

    def _end_faults(self):
        """A timed fault that has ended sets its parameter back to ''."""
        for name in sensor_params.FAULTS:
            sensor = name[:-len("_fault")]
            if self.sensor_values[name] and all(fault_over(v.sensors.channels[sensor].fault, v.engine.t_s)
                                                for v in self.vehicles):
                self.set_parameters([Parameter(name, value="")])

    # --- time: the stepper moves the clock ----------------------------------------------------------------------
    def _reset_timer(self):
        self.timer.cancel()
        self.destroy_timer(self.timer)
        self.timer = self.create_timer(self.stepper.tick_period_s(), self._on_tick, clock=self.steady)

    def _on_tick(self):
        self.stepper.tick()
        self.check_faults()

    def anchor(self):
        self.stepper.anchor()

    def vehicle_reset(self):
        """One vehicle alone: its reset takes the clock back to 0 too (a fleet's clock runs on)."""
        self.stepper.reset(clock_to_zero=not self.fleet)

    def on_step(self, request, response):
        """The step service (every vehicle's sim/step steps the whole sim: one clock)."""
        response.success, response.message = self.stepper.step_service()
        self.check_faults()
        return response

    def check_faults(self):
        if any([v.check_fault() for v in self.vehicles]):
            self._publish_diagnostics()

    # --- the stepper's Fleet ----------------------------------------------------------------------------------
    def step(self, n) -> int:
        """n physics steps of every vehicle that can move (paused or faulted ones hold)."""
        return max(v.engine.step(n) for v in self.vehicles)

    def stopped(self) -> bool:
        """Every vehicle paused or faulted: the clock stands still."""
        return all(v.stopped for v in self.vehicles)

    def moving(self) -> dict:
        return {v.name: v.engine.t_s for v in self.vehicles if not v.stopped}

    def faults(self) -> list:
        return [f"{v.name}: {v.engine.fault}" for v in self.vehicles if v.engine.fault is not None]

    def warn(self, key, text):
        self.throttled.warning(key, text)

    def clock_stamp(self):
        """The clock's time as (sec, nanosec): one vehicle's own time, or the fleet's."""
        return cdr.stamp_parts(self.vehicles[0].engine.t_s if not self.fleet else self.stepper.t_s)

    def publish_outputs(self, clocks_before=()):
        """Every vehicle's outputs, then /clock: at ``clocks_before`` (earlier instants not yet sent), and now."""
        stamp = self.clock_stamp()
        for v in self.vehicles:
            v.publish_outputs(stamp if not self.fleet else None)
        for earlier in clocks_before:
            self.publish_clock(earlier)
        self.publish_clock(stamp)

    def publish_clock(self, stamp=None):
        if self.pub_clock is not None:
            self.w_clock.set("stamp", *(stamp if stamp is not None else self.clock_stamp()))
            self.pub_clock.publish(self.w_clock.data())

    def _publish_diagnostics(self):
        self._end_faults()
        msg = self.contract.topic("diagnostics").msg_class()
        msg.header.stamp = stamp_of(self.vehicles[0].engine.t_s if not self.fleet else self.stepper.t_s)
        s = self.stepper
        msg.status = [v.diagnostic_status(s.pacer, s.controller_timeouts, s.config.controller_lockstep)
                      for v in self.vehicles]
        standard = self.interfaces.diagnostic_values()
        achieved, wanted, short = s.pace()
        standard["real_time_factor_achieved"] = f"{achieved:.3f}"
        standard["falling_behind"] = str(short).lower()
        if short and not self._short_logged:
            self.get_logger().warning(f"falling behind: real-time factor {achieved:.2f} of {wanted:g} (this machine "
                                      "cannot keep up: lower real_time_factor)")
        self._short_logged = short
        for st in msg.status:
            add_values(st, standard)
            if short:
                raise_level(st, "warn", f"falling behind: real-time factor {achieved:.2f} of {wanted:g}")
        sensors = [v.sensor_outputs.diagnostic_status(v.name, v.engine.t_s) for v in self.vehicles]
        for v, st in zip(self.vehicles, sensors):
            v.pubs["sensor_status"].publish(st)      # each vehicle's on its own topic: what its bridge trusts
        msg.status += sensors
        msg.status += [v.power_outputs.diagnostic_status(v.name) for v in self.vehicles]
        self.pub_diag.publish(msg)


def main(args=None):
    return run_node("aerostat_sim", AerostatSimNode, (ParameterError, OSError, ModelFault), args)


if __name__ == "__main__":
    sys.exit(main())
