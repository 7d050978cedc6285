"""ROS 2's standard simulator interface (simulation_interfaces, Jazzy 1.5.1) on aerostat_sim: the services and the
SimulateSteps action under their standard names, relative to the sim node.  An adapter: the answers come from
aerostat_ros.sim.world (entities, states, filters, spawn requests) and from the node (its vehicles, its stepper);
every refusal is the standard Result with a reason, logged and counted, and leaves the sim as it was.
docs/simulation_interfaces.md says what each service does here."""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import Protocol

from geometry_msgs.msg import Vector3
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.parameter import Parameter
from simulation_interfaces.msg import (Bounds, EntityCategory, EntityState, NamedPose, Result, SimulationState,
                                       SimulatorFeatures, Spawnable, SpawnResult)

from aerostat_ros.model.params import bounded
from aerostat_ros.nodes.guard import ThrottledLog
from aerostat_ros.nodes.topics import stamp_of
from aerostat_ros.sim import world
from aerostat_ros.sim.world import Refusal

F = SimulatorFeatures
FEATURES = (F.SPAWNING, F.DELETING, F.NAMED_POSES, F.ENTITY_TAGS, F.ENTITY_BOUNDS, F.ENTITY_BOUNDS_BOX,
            F.ENTITY_CATEGORIES, F.SPAWNING_RESOURCE_STRING, F.ENTITY_STATE_GETTING, F.ENTITY_STATE_SETTING,
            F.ENTITY_INFO_GETTING, F.SPAWNABLES, F.SIMULATION_RESET, F.SIMULATION_RESET_TIME,
            F.SIMULATION_RESET_STATE, F.SIMULATION_RESET_SPAWNED, F.SIMULATION_STATE_GETTING,
            F.SIMULATION_STATE_SETTING, F.SIMULATION_STATE_PAUSE, F.STEP_SIMULATION_SINGLE,
            F.STEP_SIMULATION_MULTIPLE, F.STEP_SIMULATION_ACTION, F.SPAWNING_ENTITIES)
UNSUPPORTED = {
    "get_named_pose_bounds": "named poses have no bounds here",
    "set_entity_info": "a vehicle's category and tags follow from its model",
    "get_available_worlds": "there are no worlds here: the atmosphere is the model's (its preset or file)",
    "get_current_world": "there are no worlds here",
    "load_world": "there are no worlds here: spawn vehicles instead (spawn_entity)",
    "unload_world": "there are no worlds here",
}
MAX_STEPS_PER_CALL = 20_000         # StepSimulation's limit (a call holds the node, ~3 s here)
MAX_STEPS_PER_GOAL = 100_000_000    # SimulateSteps': 5.8 days of sim time at 200 Hz (a goal yields as it steps)
MAX_VEHICLES = 64                   # a spawn beyond this many is refused
FEEDBACKS_PER_GOAL = 100            # SimulateSteps: about this many feedbacks (and turns for the executor) a goal,
MAX_STEPS_PER_FEEDBACK = 1000       # and one at least every this many steps (a long goal stays responsive)
S = SimulationState


class _Turn:
    """An awaitable that hands the executor one turn (it runs a cancel request, a timer) and comes back."""

    def __await__(self):
        yield


class SimHost(Protocol):
    """What the standard interfaces ask of the sim node (nodes/sim_node.py): its fleet, its clock and world, and the
    ROS calls they make on it, each named here (it is an rclpy Node: the SimulateSteps action server is made on
    it)."""

    contract: object                          # the sim's contract: the services' names and types
    stepper: object                           # the one clock (sim/stepping.py): step, pause, play
    vehicles: list                            # its VehicleSims, the first the default entity

    def vehicle(self, name: str):
        """The vehicle of that entity name, or None."""

    def vehicle_names(self) -> list: ...

    def world_frames(self) -> list:
        """The frames a pose may be given in (world, odom, each vehicle's odom)."""

    def spawn_vehicle(self, name, namespace, params, label, initial_state) -> str:
        """A vehicle added on the running clock: '' or why not."""

    def delete_vehicle(self, vehicle): ...

    def reset_world(self, time: bool, state: bool, spawned: bool): ...

    def check_faults(self):
        """The fleet's faults told (a step that faulted a vehicle)."""

    def publish_outputs(self, clocks_before=()): ...

    def quit_soon(self):
        """Shut down after the answer to QUITTING has gone out."""

    def model_folders(self) -> list:
        """The folders (Paths) whose model files a spawn may name, the package's config/ first."""

    # rclpy's, on the sim node
    def get_logger(self): ...
    def set_parameters(self, parameters: list): ...
    def get_parameter(self, name: str): ...
    def create_service(self, srv_type, name: str, callback): ...
    def create_guard_condition(self, callback): ...
    def count_subscribers(self, topic: str) -> int: ...


class SimulationInterfaces:
    """The standard services and the SimulateSteps action of one sim node (nodes/sim_node.py)."""

    def __init__(self, node: SimHost):
        self.node = node
        self.stepper = node.stepper
        self.stopped = False                # STOPPED: reset and held, until it is played or stepped
        self.goal_running = False
        self.refused = Counter()            # by service
        self.throttled = ThrottledLog(node.get_logger())
        c = node.contract
        handlers = {
            "get_simulation_state": self._get_state, "set_simulation_state": self._set_state,
            "step_simulation": self._step, "reset_simulation": self._reset,
            "get_entities": self._get_entities, "get_entities_states": self._get_entities_states,
            "get_entity_info": self._get_info, "get_entity_bounds": self._get_bounds,
            "get_entity_state": self._get_entity_state, "set_entity_state": self._set_entity_state,
            "get_spawnables": self._get_spawnables, "spawn_entity": self._spawn, "spawn_entities": self._spawn_many,
            "delete_entity": self._delete, "get_named_poses": self._get_named_poses,
        }
        handlers.update({key: self._unsupported(reason) for key, reason in UNSUPPORTED.items()})
        self.services = [node.create_service(c.services[key].srv_class, c.services[key].name,
                                             self._answer(key, c.services[key].srv_class, handler))
                         for key, handler in handlers.items()]
        features = c.services["get_simulator_features"]
        self.services.append(node.create_service(features.srv_class, features.name, self._features))
        action = c.actions["simulate_steps"]
        self.action_class = action.srv_class
        self.wake = node.create_guard_condition(lambda: None)
        # an action client listens on its feedback topic: with none there, a goal's client has gone
        self.feedback_topic = f"{action.name}/_action/feedback"
        self.action = ActionServer(node, action.srv_class, action.name, execute_callback=self._execute,
                                   goal_callback=lambda goal: GoalResponse.ACCEPT,
                                   cancel_callback=lambda goal: CancelResponse.ACCEPT)

    # --- every answer ----------------------------------------------------------------------------------------
    def _answer(self, key, srv_class, handler):
        """The service callback: the handler fills the response; a Refusal (or anything unforeseen) becomes a fresh
        response with the result code and the reason, logged and counted, the sim as it was."""
        def callback(request, response):
            try:
                handler(request, response)
                response.result.result = Result.RESULT_OK
                return response
            except _Answered as answered:
                return answered.response
            except Refusal as refusal:
                code, message = refusal.code, refusal.message
            except Exception as exc:  # noqa: BLE001 - the node never dies from a request
                code, message = Result.RESULT_OPERATION_FAILED, f"could not be served: {exc!r}"
            self.refused[key] += 1
            self.throttled.warning(key, f"{key} refused ({self.refused[key]} so far): {message}")
            response = srv_class.Response()
            response.result.result, response.result.error_message = code, message
            return response
        return callback

    @staticmethod
    def _unsupported(reason):
        def handler(request, response):
            raise Refusal(Result.RESULT_FEATURE_UNSUPPORTED, reason)
        return handler

    def _features(self, request, response):
        response.features.features = list(FEATURES)
        response.features.spawn_formats = list(world.SPAWN_FORMATS)
        response.features.custom_info = ("aerostat_ros: a saucer aerostat in wind; the entities are its vehicles. "
                                         "Spawn preset://NAME, file://PATH.yaml or the model's parameters as YAML "
                                         "text (docs/simulation_interfaces.md)")
        return response

    def diagnostic_values(self) -> dict:
        """For the sim's /diagnostics: the simulation's state, the vehicles spawned, the refusals by service."""
        names = {S.STATE_STOPPED: "stopped", S.STATE_PLAYING: "playing", S.STATE_PAUSED: "paused"}
        return {"simulation_state": names[self.state],
                "entities_spawned": str(sum(v.spawned for v in self.node.vehicles)),
                "standard_requests_refused": str(sum(self.refused.values())),
                "standard_refusals": ", ".join(f"{k} {n}" for k, n in sorted(self.refused.items()))}

    # --- the simulation's state --------------------------------------------------------------------------------
    @property
    def state(self) -> int:
        if self.stopped:
            return S.STATE_STOPPED
        return S.STATE_PAUSED if self.stepper.held else S.STATE_PLAYING

    def _get_state(self, request, response):
        response.state.state = self.state

    def _set_state(self, request, response):
        target, now = request.state.state, self.state
        names = {S.STATE_STOPPED: "STOPPED", S.STATE_PLAYING: "PLAYING", S.STATE_PAUSED: "PAUSED",
                 S.STATE_QUITTING: "QUITTING"}
        if target in (S.STATE_NO_WORLD, S.STATE_LOADING_WORLD):
            raise Refusal(Result.RESULT_FEATURE_UNSUPPORTED, "there are no worlds here to unload or load")
        if target not in names:
            raise Refusal(Result.RESULT_OPERATION_FAILED, f"state {target} is none of STOPPED 0, PLAYING 1, PAUSED 2, "
                                                          "QUITTING 3")
        if target == now:
            raise Refusal(response.ALREADY_IN_TARGET_STATE, f"already {names[target]}")
        if target == S.STATE_QUITTING and not self.node.get_parameter("allow_quitting").value:
            raise Refusal(Result.RESULT_OPERATION_FAILED, "QUITTING is refused here (allow_quitting is false): stop "
                                                          "the sim's process to end it")
        if target == S.STATE_PAUSED and now == S.STATE_STOPPED:
            raise Refusal(response.INCORRECT_TRANSITION, "stopped: play it (PLAYING) or step it (step_simulation); a "
                                                         "stopped sim is paused already")
        node = self.node
        if target == S.STATE_PLAYING:
            self.stopped = False
            self.stepper.paused = False
            if self.stepper.config.lockstep:
                node.set_parameters([Parameter("lockstep", value=False)])
            self.stepper.anchor()
        elif target == S.STATE_PAUSED:
            self.stepper.paused = True
        elif target == S.STATE_STOPPED:
            node.reset_world(time=True, state=True, spawned=True)
            self.stepper.paused = True
            self.stopped = True
        else:
            node.get_logger().info("set_simulation_state QUITTING: shutting down")
            node.quit_soon()
        node.get_logger().info(f"simulation state: {names[target]}")

    def _step(self, request, response):
        n = int(request.steps)
        if self.goal_running:
            raise Refusal(Result.RESULT_INCORRECT_STATE, "a SimulateSteps goal is stepping the sim: wait for it or "
                                                         "cancel it")
        self._check_held()
        if not 1 <= n <= MAX_STEPS_PER_CALL:
            raise Refusal(Result.RESULT_OPERATION_FAILED, f"steps {n}: 1..{MAX_STEPS_PER_CALL} a call (the "
                                                          "simulate_steps action takes more, with feedback)")
        self.stopped = False
        done, short = self.stepper.step_simulation(n)
        self.node.check_faults()
        if short:
            raise Refusal(Result.RESULT_OPERATION_FAILED, f"stepped {done} of {n}: {short}")

    def _check_held(self):
        if not self.stepper.held:
            raise Refusal(Result.RESULT_INCORRECT_STATE, "the simulation is playing: pause it first "
                                                         "(set_simulation_state PAUSED)")

    def _reset(self, request, response):
        scope = int(request.scope)
        if scope in (request.SCOPE_DEFAULT, request.SCOPE_ALL):
            scope = request.SCOPE_TIME | request.SCOPE_STATE | request.SCOPE_SPAWNED
        elif scope & ~(request.SCOPE_TIME | request.SCOPE_STATE | request.SCOPE_SPAWNED):
            raise Refusal(Result.RESULT_FEATURE_UNSUPPORTED, f"scope {scope}: the bits are TIME 1, STATE 2, "
                                                             "SPAWNED 4 (or ALL 255)")
        self.node.reset_world(time=bool(scope & request.SCOPE_TIME), state=bool(scope & request.SCOPE_STATE),
                              spawned=bool(scope & request.SCOPE_SPAWNED))

    # --- entities ---------------------------------------------------------------------------------------------
    def _vehicle(self, name):
        v = self.node.vehicle(name)
        if v is None:
            raise Refusal(Result.RESULT_NOT_FOUND, f"no entity named {name!r}; the entities: "
                                                   f"{', '.join(self.node.vehicle_names())} (get_entities)")
        return v

    def _matching(self, filters) -> list:
        pattern = world.name_pattern(filters.filter)
        categories = [c.category for c in filters.categories]
        bounds = world.checked_bounds(filters.bounds.type, [(p.x, p.y, p.z) for p in filters.bounds.points])
        out = []
        for v in self.node.vehicles:
            if not pattern.search(v.name):
                continue
            if categories and world.CATEGORY_ROBOT not in categories:
                continue
            if not world.tags_match(self._tags(v), list(filters.tags.tags), filters.tags.filter_mode):
                continue
            if bounds[0] != world.BOUNDS_EMPTY and not world.overlaps(
                    bounds, world.world_box(v.engine.params, self._world_state(v))):
                continue
            out.append(v)
        return out

    @staticmethod
    def _tags(v) -> list:
        return ["aerostat", v.spec.model, "spawned" if v.spawned else "configured", f"namespace:/{v.namespace}"]

    @staticmethod
    def _world_state(v) -> world.WorldState:
        return world.world_state(v.engine.x, v.engine.state_derivative())

    def _get_entities(self, request, response):
        response.entities = [v.name for v in self._matching(request.filters)]

    def _get_entities_states(self, request, response):
        vehicles = self._matching(request.filters)
        response.entities = [v.name for v in vehicles]
        response.states = [self._entity_state(v) for v in vehicles]

    def _get_info(self, request, response):
        v = self._vehicle(request.entity)
        p = v.engine.params
        response.info.category.category = EntityCategory.CATEGORY_ROBOT
        response.info.description = (f"saucer aerostat ({v.spec.model}): {2 * p.hull_semi_axis_a_m:g} m hull, "
                                     f"{p.nacelle_mass_kg:g} kg nacelle on a {p.sling_length_m:g} m sling, at "
                                     f"{p.altitude_m:g} m; topics under /{v.namespace}")
        response.info.tags = self._tags(v)

    def _get_bounds(self, request, response):
        v = self._vehicle(request.entity)
        response.bounds = box_bounds(v.engine.params)

    def _entity_state(self, v):
        s = self._world_state(v)
        msg = EntityState()
        msg.header.frame_id = world.WORLD_FRAME
        msg.header.stamp = stamp_of(v.engine.t_s)
        p, q = msg.pose.position, msg.pose.orientation
        p.x, p.y, p.z = s.position_m.tolist()
        q.w, q.x, q.y, q.z = s.orientation_wxyz.tolist()
        for vec, values in ((msg.twist.linear, s.linear_mps), (msg.twist.angular, s.angular_radps),
                            (msg.acceleration.linear, s.linear_accel_mps2),
                            (msg.acceleration.angular, s.angular_accel_radps2)):
            vec.x, vec.y, vec.z = values.tolist()
        return msg

    def _get_entity_state(self, request, response):
        response.state = self._entity_state(self._vehicle(request.entity))

    def _set_entity_state(self, request, response):
        v = self._vehicle(request.entity)
        st = request.state
        world.check_frame(st.header.frame_id, self.node.world_frames())
        o, t = st.pose.orientation, st.twist
        x = world.placed_state(v.engine.x, [st.pose.position.x, st.pose.position.y, st.pose.position.z],
                               [o.x, o.y, o.z, o.w], [t.linear.x, t.linear.y, t.linear.z],
                               [t.angular.x, t.angular.y, t.angular.z])
        refusal = v.engine.place(x)
        if refusal:
            raise Refusal(Result.RESULT_OPERATION_FAILED, f"{v.name}: {refusal}")
        self.node.get_logger().info(f"{v.name}: state set at ({st.pose.position.x:g}, {st.pose.position.y:g}, "
                                    f"{st.pose.position.z:g}) m in the world")
        self.node.publish_outputs()

    # --- spawning ------------------------------------------------------------------------------------------------
    def _get_spawnables(self, request, response):
        folders = self.node.model_folders()
        sources, unknown, outside = list(folders), [], []
        for source in request.sources:
            if not world.within_folders(Path(source), folders):
                outside.append(source)
            else:
                (sources if Path(source).is_dir() else unknown).append(Path(source))
        seen, not_models = set(), []
        for src in sources:
            for uri, description in world.spawnables(src):
                if uri in seen:
                    continue
                seen.add(uri)
                try:
                    params, _ = world.spawn_model(uri, "", folders)
                except Refusal:                   # a YAML file of that folder that is no model: left out, named
                    not_models.append(Path(uri.removeprefix(world.FILE_SCHEME)).name)
                    continue
                response.spawnables.append(Spawnable(uri=uri, description=description,
                                                     spawn_bounds=box_bounds(params)))
        notes = []
        if outside:
            notes.append(f"outside the model folders (config/ and model_folders), not searched: {', '.join(outside)}")
        if unknown:
            notes.append(f"not folders, not searched: {', '.join(map(str, unknown))}")
        if not_models:
            notes.append(f"{len(not_models)} YAML files that are no model, left out: {', '.join(not_models)}")
        if notes:
            response.result.error_message = bounded("; ".join(notes))

    def _spawn_one(self, name, allow_renaming, uri, resource_string, namespace, pose) -> str:
        node = self.node
        if len(node.vehicles) >= MAX_VEHICLES:
            raise Refusal(Result.RESULT_OPERATION_FAILED, f"the sim has {MAX_VEHICLES} vehicles, the most it takes")
        name = world.spawn_name(name, allow_renaming, node.vehicle_names())
        namespace = world.spawn_namespace(namespace, name, [v.namespace for v in node.vehicles])
        world.check_frame(pose.header.frame_id, node.world_frames())
        p, o = pose.pose.position, pose.pose.orientation
        x0 = world.start_state([p.x, p.y, p.z], [o.x, o.y, o.z, o.w])
        params, label = world.spawn_model(uri, resource_string, node.model_folders())
        refusal = node.spawn_vehicle(name, namespace, params, label, x0)
        if refusal:
            raise Refusal(Result.RESULT_OPERATION_FAILED, refusal)
        return name

    def _spawn(self, request, response):
        r = request
        response.entity_name = self._spawn_one(r.name, r.allow_renaming, r.uri, r.resource_string,
                                               r.entity_namespace, r.initial_pose)

    def _spawn_many(self, request, response):
        failed = 0
        for r in request.spawn_requests:
            result = SpawnResult()
            try:
                result.entity_name = self._spawn_one(r.name, r.allow_renaming, r.entity_resource.uri,
                                                     r.entity_resource.resource_string, r.entity_namespace,
                                                     r.initial_pose)
                result.result.result = Result.RESULT_OK
            except Refusal as refusal:
                failed += 1
                result.result.result, result.result.error_message = refusal.code, refusal.message
            response.results.append(result)
        if failed:
            self.refused["spawn_entities"] += 1
            response.result.error_message = f"{failed} of {len(request.spawn_requests)} spawns failed: see results"
            response.result.result = response.ENTITIES_SPAWN_FAILED
            raise _Answered(response)

    def _delete(self, request, response):
        v = self._vehicle(request.entity)
        if len(self.node.vehicles) == 1:
            raise Refusal(Result.RESULT_OPERATION_FAILED, f"{v.name} is the sim's only vehicle: spawn another first")
        self.node.delete_vehicle(v)

    def _get_named_poses(self, request, response):
        wanted = list(request.tags.tags)
        for pose in world.named_poses({v.name: v.engine.initial_state for v in self.node.vehicles}):
            if world.tags_match(pose.tags, wanted, request.tags.filter_mode):
                msg = NamedPose(name=pose.name, description=pose.description, tags=list(pose.tags))
                msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = pose.position_m.tolist()
                o = msg.pose.orientation
                o.w, o.x, o.y, o.z = pose.orientation_wxyz.tolist()
                response.poses.append(msg)

    # --- the SimulateSteps action -------------------------------------------------------------------------------
    async def _execute(self, goal_handle):
        n = int(goal_handle.request.steps)
        result = self.action_class.Result()

        def end(code, message, how):
            result.result.result, result.result.error_message = code, message
            if code != Result.RESULT_OK and how != "canceled":
                self.refused["simulate_steps"] += 1
                self.throttled.warning("simulate_steps", f"simulate_steps: {message}")
            getattr(goal_handle, how)()
            return result

        if self.goal_running:
            return end(Result.RESULT_INCORRECT_STATE, "another SimulateSteps goal is stepping the sim", "abort")
        if not self.stepper.held:
            return end(Result.RESULT_OPERATION_FAILED, "the simulation is playing: pause it first "
                                                       "(set_simulation_state PAUSED)", "abort")
        if not 1 <= n <= MAX_STEPS_PER_GOAL:
            return end(Result.RESULT_OPERATION_FAILED, f"steps {n}: 1..{MAX_STEPS_PER_GOAL} a goal", "abort")
        self.goal_running = True
        self.stopped = False
        try:
            done = 0
            per = self.stepper.steps_per_publish()
            chunk = per * max(1, min(-(-n // (per * FEEDBACKS_PER_GOAL)), MAX_STEPS_PER_FEEDBACK // per))
            feedback = self.action_class.Feedback()
            while done < n:
                if goal_handle.is_cancel_requested:
                    return end(Result.RESULT_OK, f"canceled after {done} of {n} steps", "canceled")
                if self.node.count_subscribers(self.feedback_topic) == 0:
                    return end(Result.RESULT_OPERATION_FAILED, f"no client is listening any more: stopped after "
                                                               f"{done} of {n} steps", "abort")
                if not self.stepper.held:
                    return end(Result.RESULT_OPERATION_FAILED, f"the simulation was set playing after {done} of {n} "
                                                               "steps", "abort")
                d, short = self.stepper.step_simulation(min(chunk, n - done))
                done += d
                self.node.check_faults()
                if short:
                    return end(Result.RESULT_OPERATION_FAILED, f"stepped {done} of {n}: {short}", "abort")
                feedback.completed_steps, feedback.remaining_steps = done, n - done
                goal_handle.publish_feedback(feedback)
                self.wake.trigger()                 # the executor comes back at once, after its other work
                await _Turn()
            return end(Result.RESULT_OK, "", "succeed")
        finally:
            self.goal_running = False


class _Answered(Exception):
    """A response complete with its own non-OK result (SpawnEntities' ENTITIES_SPAWN_FAILED)."""

    def __init__(self, response):
        super().__init__("answered")
        self.response = response


def box_bounds(params) -> Bounds:
    """A vehicle's box as the standard's TYPE_BOX bounds: the upper corner, then the lower one (base_link, m)."""
    low, high = world.vehicle_box(params)
    return Bounds(type=Bounds.TYPE_BOX, points=[Vector3(x=float(a), y=float(b), z=float(c))
                                                for a, b, c in (high, low)])
