"""ROS 2's standard simulator interface on aerostat_sim, through a client that uses the generated
simulation_interfaces types: a scenario (spawn two vehicles, pause, step, read their states, set one, step, reset
the states, delete one), the SimulateSteps action with its feedback and a cancel, every refusal (the sim's state
unchanged after each), and the simulation states down to QUITTING."""

import math
import time
from contextlib import contextmanager

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3
from nav_msgs.msg import Odometry
from rcl_interfaces.srv import GetParameters
from rclpy.action import ActionClient
from simulation_interfaces import msg as si_msg
from simulation_interfaces import srv as si

from aerostat_ros import contract
from aerostat_ros.nodes.sim_interfaces import FEATURES, UNSUPPORTED
from aerostat_ros.sim import world
from ros_helpers import ROOT, NodeProcess, Probe, diagnostic_values, goal_result, wait_diagnostic

pytestmark = [pytest.mark.integration, pytest.mark.usefixtures("ros")]

SIM = contract.load("aerostat_sim")
NS = "/aerostat"
R = si_msg.Result
S = si_msg.SimulationState
DT = 1.0 / 200.0


def srv_name(key, ns=NS):
    return contract.resolve(SIM.services[key].name, ns)


def class_of(key):
    return SIM.services[key].srv_class


@pytest.fixture(scope="module")
def sim(ros, tmp_path_factory, request):
    logs = tmp_path_factory.mktemp("sim_interfaces")
    models, elsewhere = tmp_path_factory.mktemp("models"), tmp_path_factory.mktemp("elsewhere")
    for folder in (models, elsewhere):                 # a model in the sim's model folder, and one outside it
        (folder / "long_sling.yaml").write_text("sling_length_m: 2.0\n")
    (models / "notes.yaml").write_text("title: " + "x" * 5000 + "\n")          # a YAML file that is no model
    proc = NodeProcess("aerostat_ros.nodes.sim_node",
                       ["-p", "allocator_in_process:=true",
                        "-p", f"allocator_params_file:={ROOT / 'config' / 'aerostat_allocator.yaml'}",
                        "-p", f"model_folders:=['{models}']",
                        "-p", "command_timeout_s:=1000.0"], logs / "sim.log")
    request.addfinalizer(proc.stop)
    probe = Probe("sim_interfaces_probe")
    request.addfinalizer(probe.destroy)
    probe.client(class_of("get_simulator_features"), srv_name("get_simulator_features"), timeout=60)
    return {"proc": proc, "probe": probe, "models": models, "elsewhere": elsewhere}


def call(sim, key, ns=NS, **fields):
    """The answer of the service ``key`` (a query is sent again until it is answered: ros_helpers.Probe)."""
    cls = class_of(key)
    req = cls.Request()
    for k, v in fields.items():
        setattr(req, k, v)
    return sim["probe"].call(cls, srv_name(key, ns), req, timeout=30)


def ok(response):
    assert response.result.result == R.RESULT_OK, response.result.error_message
    return response


def set_state(sim, state):
    return call(sim, "set_simulation_state", state=S(state=state))


def pause(sim):
    if ok(call(sim, "get_simulation_state")).state.state != S.STATE_PAUSED:
        ok(set_state(sim, S.STATE_PAUSED))


def play(sim):
    if ok(call(sim, "get_simulation_state")).state.state != S.STATE_PLAYING:
        ok(set_state(sim, S.STATE_PLAYING))


def pose(x=0.0, y=0.0, z=0.0, frame=""):
    from geometry_msgs.msg import PoseStamped

    p = PoseStamped()
    p.header.frame_id = frame
    p.pose.position.x, p.pose.position.y, p.pose.position.z = x, y, z
    return p


def entity_state(sim, name):
    return ok(call(sim, "get_entity_state", entity=name)).state


def seconds(stamp):
    return stamp.sec + stamp.nanosec * 1e-9


def snapshot(sim):
    r = ok(call(sim, "get_entities_states"))
    return list(r.entities), [(seconds(s.header.stamp), s.pose.position.x, s.pose.position.y, s.pose.position.z,
                               s.twist.linear.x) for s in r.states]


def test_features_are_exactly_what_is_served_and_the_rest_answers_unsupported(sim):
    features = call(sim, "get_simulator_features").features
    assert sorted(features.features) == sorted(FEATURES)
    assert list(features.spawn_formats) == list(world.SPAWN_FORMATS)
    F = si_msg.SimulatorFeatures
    assert F.ENTITY_BOUNDS_CONVEX not in features.features and F.WORLD_LOADING not in features.features
    for key in UNSUPPORTED:
        r = call(sim, key)
        assert r.result.result == R.RESULT_FEATURE_UNSUPPORTED and r.result.error_message, key
    # the ROS-free world's codes are the message's
    assert (world.OK, world.NOT_FOUND, world.INCORRECT_STATE, world.OPERATION_FAILED, world.FEATURE_UNSUPPORTED) == (
        R.RESULT_OK, R.RESULT_NOT_FOUND, R.RESULT_INCORRECT_STATE, R.RESULT_OPERATION_FAILED,
        R.RESULT_FEATURE_UNSUPPORTED)
    assert (world.NAME_NOT_UNIQUE, world.NAME_INVALID, world.UNSUPPORTED_FORMAT, world.NO_RESOURCE,
            world.NAMESPACE_INVALID, world.RESOURCE_PARSE_ERROR, world.INVALID_POSE) == (
        si.SpawnEntity.Response.NAME_NOT_UNIQUE, si.SpawnEntity.Response.NAME_INVALID,
        si.SpawnEntity.Response.UNSUPPORTED_FORMAT, si.SpawnEntity.Response.NO_RESOURCE,
        si.SpawnEntity.Response.NAMESPACE_INVALID, si.SpawnEntity.Response.RESOURCE_PARSE_ERROR,
        si.SpawnEntity.Response.INVALID_POSE)
    assert world.SET_STATE_INVALID_POSE == si.SetEntityState.Response.INVALID_POSE
    assert world.CATEGORY_ROBOT == si_msg.EntityCategory.CATEGORY_ROBOT


def test_a_scenario_spawn_two_pause_step_read_set_step_reset_delete(sim):
    probe = sim["probe"]
    ok(call(sim, "spawn_entity", name="b1", uri="preset://demo_15m", initial_pose=pose(100.0, 0.0, 0.0)))
    ok(call(sim, "spawn_entity", name="b2", resource_string="sling_length_m: 2.0\n",
            initial_pose=pose(0.0, 100.0, 0.0, frame="world")))
    assert list(ok(call(sim, "get_entities")).entities) == ["aerostat", "b1", "b2"]
    probe.listen(Odometry, "/b1/odom")
    pause(sim)
    t0 = seconds(entity_state(sim, "b1").header.stamp)
    ok(call(sim, "step_simulation", steps=200))
    b1, b2 = entity_state(sim, "b1"), entity_state(sim, "b2")
    assert seconds(b1.header.stamp) == pytest.approx(t0 + 200 * DT, abs=1e-9)
    assert seconds(b2.header.stamp) == pytest.approx(t0 + 200 * DT, abs=1e-9)
    assert b1.header.frame_id == "world"
    assert b1.pose.position.x == pytest.approx(100.0, abs=0.5) and b2.pose.position.y == pytest.approx(100.0, abs=0.5)
    # the spawned vehicle is a vehicle: its odometry on its topic, its allocator hosted by the sim, its info and box
    assert probe.wait_for(lambda: probe.last("/b1/odom") is not None
                          and seconds(probe.last("/b1/odom").header.stamp) >= t0 + 200 * DT - 1e-9, 10)
    assert ("aerostat_allocator", "/b1") in probe.node.get_node_names_and_namespaces()
    assert probe.wait_for(lambda: {"/b1/sim/arm", "/b1/sim/reset"} <= set(dict(
        probe.node.get_service_names_and_types())), 10)
    info = ok(call(sim, "get_entity_info", entity="b2")).info
    assert info.category.category == si_msg.EntityCategory.CATEGORY_ROBOT
    assert "spawned" in info.tags and "resource_string" in info.tags and "2 m sling" in info.description
    bounds = ok(call(sim, "get_entity_bounds", entity="b2")).bounds
    assert bounds.type == si_msg.Bounds.TYPE_BOX
    assert [bounds.points[0].z, bounds.points[1].z] == pytest.approx([3.0, -6.0])
    # filters: a name expression, tags, an overlap
    assert list(ok(call(sim, "get_entities", filters=si_msg.EntityFilters(filter="^b"))).entities) == ["b1", "b2"]
    tags = si_msg.TagsFilter(tags=["configured"], filter_mode=si_msg.TagsFilter.FILTER_MODE_ALL)
    assert list(ok(call(sim, "get_entities", filters=si_msg.EntityFilters(tags=tags))).entities) == ["aerostat"]
    sphere = si_msg.Bounds(type=si_msg.Bounds.TYPE_SPHERE, points=[Vector3(x=100.0), Vector3(x=10.0)])
    assert list(ok(call(sim, "get_entities", filters=si_msg.EntityFilters(bounds=sphere))).entities) == ["b1"]
    poses = {p.name: p for p in ok(call(sim, "get_named_poses")).poses}
    assert set(poses) == {"home", "aerostat/start", "b1/start", "b2/start"}
    assert poses["b2/start"].pose.position.y == pytest.approx(100.0)

    # set b1's state, step, and it has moved from there at that speed
    target = si_msg.EntityState()
    target.header.frame_id = "world"
    target.pose.position.x, target.pose.position.y, target.pose.position.z = 150.0, 10.0, 5.0
    target.pose.orientation.w = 1.0
    target.twist.linear.x = 1.0
    ok(call(sim, "set_entity_state", entity="b1", state=target))
    got = entity_state(sim, "b1")
    assert (got.pose.position.x, got.pose.position.y, got.pose.position.z) == pytest.approx((150.0, 10.0, 5.0))
    assert got.twist.linear.x == pytest.approx(1.0)
    ok(call(sim, "step_simulation", steps=20))
    moved = entity_state(sim, "b1").pose.position.x - 150.0
    assert 0.05 < moved < 0.11                            # 1 m/s for 0.1 s, less the drag's slowing
    assert entity_state(sim, "b2").pose.position.y == pytest.approx(100.0, abs=0.5)    # the others did not move

    # reset the states: b1 back at its start, the clock running on
    t1 = seconds(entity_state(sim, "b1").header.stamp)
    ok(call(sim, "reset_simulation", scope=si.ResetSimulation.Request.SCOPE_STATE))
    back = entity_state(sim, "b1")
    assert back.pose.position.x == pytest.approx(100.0) and seconds(back.header.stamp) == pytest.approx(t1)

    # delete one: gone from the entities and from the graph
    ok(call(sim, "delete_entity", entity="b2"))
    assert list(ok(call(sim, "get_entities")).entities) == ["aerostat", "b1"]
    assert probe.wait_for(lambda: "/b2/odom" not in dict(probe.node.get_topic_names_and_types()), 10)
    # the spawned ones go with SPAWNED, the clock back to 0 with TIME
    ok(call(sim, "reset_simulation", scope=si.ResetSimulation.Request.SCOPE_SPAWNED))
    assert list(ok(call(sim, "get_entities")).entities) == ["aerostat"]
    ok(call(sim, "reset_simulation", scope=si.ResetSimulation.Request.SCOPE_TIME))
    assert seconds(entity_state(sim, "aerostat").header.stamp) == 0.0
    assert sim["proc"].alive()


def test_the_simulate_steps_action_gives_feedback_and_can_be_canceled(sim):
    probe = sim["probe"]
    pause(sim)
    action = SIM.actions["simulate_steps"]
    client = ActionClient(probe.node, action.srv_class, contract.resolve(action.name, NS))
    # the feedback as the sim publishes it: the client drops a goal's feedback that comes after its result (another
    # topic, no order between them), so the last one is read on the topic itself
    topic = f"{contract.resolve(action.name, NS)}/_action/feedback"
    heard = []
    tap = probe.node.create_subscription(action.srv_class.Impl.FeedbackMessage, topic, heard.append, 1000)
    try:
        assert client.wait_for_server(timeout_sec=10)
        t0 = seconds(entity_state(sim, "aerostat").header.stamp)
        feedback = []
        goal = action.srv_class.Goal(steps=400)
        sent = client.send_goal_async(goal, feedback_callback=lambda f: feedback.append(f.feedback))
        assert probe.wait_for(sent.done, 10) and sent.result().accepted
        goal_id = bytes(sent.result().goal_id.uuid)
        assert goal_result(probe, sent.result()).result.result.result == R.RESULT_OK
        published = lambda: [m.feedback for m in heard if bytes(m.goal_id.uuid) == goal_id]  # noqa: E731
        assert probe.wait_for(lambda: published() and published()[-1].completed_steps == 400, 10), published()[-1:]
        assert len(published()) > 1 and published()[-1].remaining_steps == 0
        assert all(f.completed_steps + f.remaining_steps == 400 for f in published())
        assert feedback and all(f.completed_steps + f.remaining_steps == 400 for f in feedback)   # the client's
        probe.node.destroy_subscription(tap)      # a listener there is a client, to the sim: the orphan case below
        tap = None
        assert seconds(entity_state(sim, "aerostat").header.stamp) == pytest.approx(t0 + 400 * DT, abs=1e-9)

        # a long goal, canceled after its first feedback
        feedback.clear()
        sent = client.send_goal_async(action.srv_class.Goal(steps=10_000_000),
                                      feedback_callback=lambda f: feedback.append(f.feedback))
        assert probe.wait_for(sent.done, 10) and sent.result().accepted
        handle = sent.result()
        assert probe.wait_for(lambda: feedback, 10)
        # meanwhile the step service says the action has the sim
        busy = call(sim, "step_simulation", steps=1)
        assert busy.result.result == R.RESULT_INCORRECT_STATE
        cancel = handle.cancel_goal_async()
        assert probe.wait_for(cancel.done, 10)
        from action_msgs.msg import GoalStatus

        assert goal_result(probe, handle).status == GoalStatus.STATUS_CANCELED
        assert feedback[-1].completed_steps < 10_000_000
        ok(call(sim, "step_simulation", steps=1))           # the sim is the step service's again

        # a goal while playing is aborted with the reason
        ok(set_state(sim, S.STATE_PLAYING))
        sent = client.send_goal_async(action.srv_class.Goal(steps=10))
        assert probe.wait_for(sent.done, 10)
        aborted = goal_result(probe, sent.result(), 10).result.result
        assert aborted.result == R.RESULT_OPERATION_FAILED and "pause" in aborted.error_message
        pause(sim)
        sent = client.send_goal_async(action.srv_class.Goal(steps=2 ** 62))        # bounded, as the service is
        assert probe.wait_for(sent.done, 10)
        aborted = goal_result(probe, sent.result(), 10).result.result
        assert aborted.result == R.RESULT_OPERATION_FAILED and "1..100000000" in aborted.error_message
    finally:
        client.destroy()
        if tap is not None:
            probe.node.destroy_subscription(tap)
    # a goal whose client goes away stops: the step service has the sim again
    orphan = ActionClient(probe.node, action.srv_class, contract.resolve(action.name, NS))
    assert orphan.wait_for_server(timeout_sec=10)
    sent = orphan.send_goal_async(action.srv_class.Goal(steps=10_000_000))
    assert probe.wait_for(sent.done, 10) and sent.result().accepted
    assert call(sim, "step_simulation", steps=1).result.result == R.RESULT_INCORRECT_STATE      # it runs
    orphan.destroy()
    assert probe.wait_for(lambda: call(sim, "step_simulation", steps=1).result.result == R.RESULT_OK, 20)


def test_get_spawnables_lists_the_model_folders_models_and_names_what_it_left_out(sim):
    models, elsewhere = sim["models"], sim["elsewhere"]
    listed = ok(call(sim, "get_spawnables", sources=[str(elsewhere), f"{models}/../{elsewhere.name}", "/etc"]))
    uris = [s.uri for s in listed.spawnables]
    assert f"file://{(models / 'long_sling.yaml').resolve()}" in uris and "preset://demo_15m" in uris
    assert any(u.endswith("/config/stratospheric.yaml") for u in uris)
    assert not any("notes" in u for u in uris)
    # the failing case: a folder outside the model folders (named directly, through .., or the host's) is not read
    assert not any(str(elsewhere.resolve()) in u for u in uris)
    message = listed.result.error_message
    assert "notes.yaml" in message and "xxxx" not in message and len(message) < 600
    assert "outside the model folders" in message and "/etc" in message


def test_every_refusal_has_its_code_and_leaves_the_sim_as_it_was(sim):
    play(sim)
    playing = call(sim, "step_simulation", steps=1)
    assert playing.result.result == R.RESULT_INCORRECT_STATE and "pause" in playing.result.error_message
    pause(sim)
    ok(call(sim, "spawn_entity", name="c1", uri="preset://demo_15m", initial_pose=pose(50.0, 0.0, 0.0)))
    before = snapshot(sim)
    nan_state = si_msg.EntityState()
    nan_state.pose.position.x = math.nan
    nan_state.pose.orientation.w = 1.0
    map_state = si_msg.EntityState()
    map_state.header.frame_id = "map"
    map_state.pose.orientation.w = 1.0
    hull = si_msg.Bounds(type=si_msg.Bounds.TYPE_CONVEX_HULL, points=[Vector3(), Vector3(x=1.0), Vector3(y=1.0)])
    nan_pose = pose(math.nan, 0.0, 0.0)
    Spawn = si.SpawnEntity.Response
    cases = [
        ("get_entity_state", dict(entity="nobody"), R.RESULT_NOT_FOUND),
        ("get_entity_info", dict(entity="nobody"), R.RESULT_NOT_FOUND),
        ("get_entity_bounds", dict(entity=""), R.RESULT_NOT_FOUND),
        ("delete_entity", dict(entity="nobody"), R.RESULT_NOT_FOUND),
        ("set_entity_state", dict(entity="nobody", state=map_state), R.RESULT_NOT_FOUND),
        ("spawn_entity", dict(name="d1", uri="preset://demo_16m"), R.RESULT_NOT_FOUND),
        ("spawn_entity", dict(name="d1", uri="preset://demo_15m", initial_pose=nan_pose), Spawn.INVALID_POSE),
        ("spawn_entity", dict(name="c1", uri="preset://demo_15m"), Spawn.NAME_NOT_UNIQUE),
        ("spawn_entity", dict(name="not valid!", uri="preset://demo_15m"), Spawn.NAME_INVALID),
        ("spawn_entity", dict(name="d1", uri="robot.urdf"), Spawn.UNSUPPORTED_FORMAT),
        # a model file outside the model folders, named directly or through .., is refused before it is read
        ("spawn_entity", dict(name="d1", uri=f"file://{sim['elsewhere'] / 'long_sling.yaml'}"), R.RESULT_NOT_FOUND),
        ("spawn_entity", dict(name="d1", uri=f"file://{sim['models']}/../{sim['elsewhere'].name}/long_sling.yaml"),
         R.RESULT_NOT_FOUND),
        ("spawn_entity", dict(name="d1", uri="file:///etc/passwd.yaml"), R.RESULT_NOT_FOUND),
        ("spawn_entity", dict(name="d1"), Spawn.NO_RESOURCE),
        ("spawn_entity", dict(name="d1", resource_string="sling_length_m: -1"), Spawn.RESOURCE_PARSE_ERROR),
        ("spawn_entity", dict(name="d1", uri="preset://demo_15m", entity_namespace="/aerostat"),
         Spawn.NAMESPACE_INVALID),
        ("spawn_entity", dict(name="d1", uri="preset://demo_15m", initial_pose=pose(frame="map")), R.RESULT_NOT_FOUND),
        ("set_entity_state", dict(entity="c1", state=nan_state), si.SetEntityState.Response.INVALID_POSE),
        ("set_entity_state", dict(entity="c1", state=map_state), R.RESULT_NOT_FOUND),
        ("get_entities", dict(filters=si_msg.EntityFilters(bounds=hull)), R.RESULT_FEATURE_UNSUPPORTED),
        ("get_entities", dict(filters=si_msg.EntityFilters(filter="([")), R.RESULT_OPERATION_FAILED),
        ("load_world", dict(uri="world.sdf"), R.RESULT_FEATURE_UNSUPPORTED),
        ("step_simulation", dict(steps=0), R.RESULT_OPERATION_FAILED),
        ("step_simulation", dict(steps=10**9), R.RESULT_OPERATION_FAILED),
        ("set_simulation_state", dict(state=S(state=S.STATE_PAUSED)),
         si.SetSimulationState.Response.ALREADY_IN_TARGET_STATE),
        ("set_simulation_state", dict(state=S(state=9)), R.RESULT_OPERATION_FAILED),
        ("set_simulation_state", dict(state=S(state=S.STATE_NO_WORLD)), R.RESULT_FEATURE_UNSUPPORTED),
        ("reset_simulation", dict(scope=8), R.RESULT_FEATURE_UNSUPPORTED),
    ]
    for key, fields, code in cases:
        r = call(sim, key, **fields)
        assert r.result.result == code, (key, fields, r.result.error_message)
        assert r.result.error_message, (key, fields)
    many = call(sim, "spawn_entities", spawn_requests=[
        si_msg.SpawnEntity(name="c1", entity_resource=si_msg.Resource(uri="preset://demo_15m")),
        si_msg.SpawnEntity(name="d1", entity_resource=si_msg.Resource(uri="preset://nope"))])
    assert many.result.result == si.SpawnEntities.Response.ENTITIES_SPAWN_FAILED
    assert [r.result.result for r in many.results] == [Spawn.NAME_NOT_UNIQUE, R.RESULT_NOT_FOUND]
    assert snapshot(sim) == before                        # nothing moved, nothing was added, time stood still
    assert sim["proc"].alive()
    probe = sim["probe"]
    probe.listen(DiagnosticArray, "/diagnostics")         # each refusal counted where an operator looks
    wait_diagnostic(probe, "aerostat_sim", "standard_requests_refused", lambda v: int(v) >= len(cases) + 1, 10)
    values = diagnostic_values(probe, "aerostat_sim")
    assert values["simulation_state"] == "paused" and "spawn_entity 12" in values["standard_refusals"]
    ok(call(sim, "delete_entity", entity="c1"))
    last = call(sim, "delete_entity", entity="aerostat")
    assert last.result.result == R.RESULT_OPERATION_FAILED and "only vehicle" in last.result.error_message


@contextmanager
def own_sim(tmp_path, ns, *params):
    """A lock-stepped sim of its own under namespace ``ns`` (the module's sim is shared), with ``-p`` params, and
    a probe; both stopped after."""
    args = ["-r", f"__ns:=/{ns}", "-p", "lockstep:=true"]
    for param in params:
        args += ["-p", param]
    proc = NodeProcess("aerostat_ros.nodes.sim_node", args, tmp_path / "sim.log")
    probe = Probe(f"{ns}_probe")
    try:
        probe.client(class_of("get_simulation_state"), srv_name("get_simulation_state", f"/{ns}"), timeout=60)
        yield {"proc": proc, "probe": probe}
    finally:
        probe.destroy()
        proc.stop()


def test_stopped_resets_and_holds_and_quitting_shuts_the_sim_down(ros, tmp_path):
    with own_sim(tmp_path, "quitting") as s:
        proc, probe = s["proc"], s["probe"]
        state = lambda: ok(call(s, "get_simulation_state", ns="/quitting")).state.state  # noqa: E731
        assert state() == S.STATE_PAUSED                  # lockstep: time moves only when stepped
        ok(call(s, "set_simulation_state", ns="/quitting", state=S(state=S.STATE_PLAYING)))
        assert state() == S.STATE_PLAYING
        params = probe.call(GetParameters, "/quitting/aerostat_sim/get_parameters",
                            GetParameters.Request(names=["lockstep"]))
        assert params.values[0].bool_value is False       # playing ends the lock-step, as the parameter says
        time.sleep(0.5)
        ok(call(s, "set_simulation_state", ns="/quitting", state=S(state=S.STATE_STOPPED)))
        assert state() == S.STATE_STOPPED
        st = ok(call(s, "get_entity_state", ns="/quitting", entity="quitting")).state
        assert seconds(st.header.stamp) == 0.0
        wrong = call(s, "set_simulation_state", ns="/quitting", state=S(state=S.STATE_PAUSED))
        assert wrong.result.result == si.SetSimulationState.Response.INCORRECT_TRANSITION
        ok(call(s, "step_simulation", ns="/quitting", steps=10))
        assert state() == S.STATE_PAUSED                  # stepped: no longer stopped, still held
        ok(call(s, "set_simulation_state", ns="/quitting", state=S(state=S.STATE_QUITTING)))
        proc.proc.wait(timeout=15)
        assert proc.proc.returncode == 0, proc.output()
        assert "Traceback" not in proc.output()


def test_a_refused_spawn_leaves_a_lone_vehicles_reset_as_it_was(ros, tmp_path):
    from geometry_msgs.msg import PoseStamped
    from std_srvs.srv import Trigger

    with own_sim(tmp_path, "lone") as s:
        probe = s["probe"]

        def clock_after_reset():
            ok(call(s, "step_simulation", ns="/lone", steps=200))
            assert probe.call(Trigger, "/lone/sim/reset", Trigger.Request()).success
            return seconds(ok(call(s, "get_entity_state", ns="/lone", entity="lone")).state.header.stamp)

        assert clock_after_reset() == 0.0                  # alone, a reset takes the clock back to 0
        upside_down = PoseStamped()
        upside_down.pose.orientation.x, upside_down.pose.orientation.w = 1.0, 0.0   # rolled 180 deg: the sling slack
        refused = call(s, "spawn_entity", ns="/lone", name="b1", uri="preset://demo_15m", initial_pose=upside_down)
        assert refused.result.result == R.RESULT_OPERATION_FAILED and "faults" in refused.result.error_message
        assert clock_after_reset() == 0.0                  # and still, after a spawn that was refused
        # the failing case: a spawn that is made makes the clock the fleet's, which a vehicle's reset keeps
        ok(call(s, "spawn_entity", ns="/lone", name="b1", uri="preset://demo_15m", initial_pose=pose(60.0)))
        assert clock_after_reset() > 0.9


def test_with_allow_quitting_false_quitting_is_refused_and_the_setting_cannot_be_changed(ros, tmp_path):
    from rcl_interfaces.srv import SetParameters

    from ros_helpers import parameter_value

    with own_sim(tmp_path, "locked", "allow_quitting:=false") as s:
        probe = s["probe"]
        refused = call(s, "set_simulation_state", ns="/locked", state=S(state=S.STATE_QUITTING))
        assert refused.result.result == R.RESULT_OPERATION_FAILED and "allow_quitting" in refused.result.error_message
        from rcl_interfaces.msg import Parameter as P

        unlock = probe.call(SetParameters, "/locked/aerostat_sim/set_parameters", SetParameters.Request(
            parameters=[P(name="allow_quitting", value=parameter_value(True))])).results[0]
        assert not unlock.successful                          # read-only: a stranger cannot turn it back on
        ok(call(s, "step_simulation", ns="/locked", steps=10))
        assert s["proc"].alive()                              # the failing case is the default: the test above


def test_a_model_folder_that_is_no_folder_stops_the_sim_with_its_name(tmp_path):
    sim = NodeProcess("aerostat_ros.nodes.sim_node", ["-p", f"model_folders:=['{tmp_path}', '{tmp_path / 'none'}']"],
                      tmp_path / "sim_bad.log")
    try:
        assert sim.proc.wait(timeout=30) == 2, sim.output()
    finally:
        sim.stop()
    assert "cannot start: parameter 'model_folders': not folders: " + str(tmp_path / "none") in sim.output()


def test_the_docs_scenario_runs_and_leaves_the_sim_playing_as_it_found_it(tmp_path):
    """docs/simulation_interfaces.md's snippet, run as a user runs it (its own process), against a playing sim of
    its own namespace: it spawns, steps and reads b2, and the sim plays again after (issue 39: it was left paused,
    every vehicle held)."""
    import subprocess
    import sys

    text = (ROOT / "docs" / "simulation_interfaces.md").read_text()
    code = text.split("```python\n", 1)[1].split("```", 1)[0].replace("/aerostat/", "/docs_scenario/")
    proc = NodeProcess("aerostat_ros.nodes.sim_node", ["-r", "__ns:=/docs_scenario"], tmp_path / "sim.log")
    probe = Probe("docs_scenario_probe")
    try:
        probe.client(class_of("get_simulation_state"), srv_name("get_simulation_state", "/docs_scenario"), timeout=60)
        run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
        assert run.returncode == 0, run.stderr[-2000:]
        assert "position=geometry_msgs.msg.Point(x=100.0" in run.stdout
        s = {"probe": probe}
        state = call(s, "get_simulation_state", ns="/docs_scenario").state.state
        assert state == S.STATE_PLAYING, state
    finally:
        probe.destroy()
        proc.stop()
