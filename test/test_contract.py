"""The contract in msg_schemas/: well formed, its types exist, its limits are the model's."""

from aerostat_ros import contract


def test_every_type_in_the_contract_imports():
    for c in contract.all_contracts():
        for t in c.topics.values():
            assert t.msg_class.__name__ == t.type.split("/")[-1]
            assert t.direction in ("publish", "subscribe")
            # relative to the node's namespace, but for the global topics
            assert t.name.startswith("/") == (t.name in ("/diagnostics", "/clock", "/tf", "/tf_static")), t.name
            assert t.resolved.startswith("/")
        for s in c.services.values():
            assert hasattr(s.srv_class, "Request")


def test_command_ranges_resolve_against_the_model_parameters():
    from aerostat_ros.model.params import preset

    t = contract.load("aerostat_sim").topic("thruster_command")
    assert t.field_range("effort", preset("demo_15m")) == (0.0, 100.0)
    low, high = t.field_range("position")
    assert low < 0 < high


def test_the_contract_states_the_engines_own_thruster_names_and_limits(tmp_path):
    """The engine checks commands against the model (no contract below the nodes); the contract must say the same,
    for every model file (a bound written param:NAME follows it)."""
    from aerostat_ros.model.params import load_params, preset
    from aerostat_ros.sim.engine import SimEngine

    strong = tmp_path / "strong.yaml"
    strong.write_text("preset: demo_15m\nthrust_max_n: 250.0\n")
    t = contract.load("aerostat_sim").topic("thruster_command")
    for params in (preset("demo_15m"), preset("stratospheric"), load_params(strong)):
        engine = SimEngine(params)
        assert tuple(t.joints) == tuple(engine.joint_names)
        assert t.field_range("position", params) == tuple(engine.tilt_range)
        assert t.field_range("effort", params) == tuple(engine.thrust_range)
    assert SimEngine(load_params(strong)).thrust_range != SimEngine(preset("demo_15m")).thrust_range


def test_names_resolve_in_the_default_namespace_and_move_with_it():
    odom = contract.load("aerostat_sim").topic("odom")
    assert odom.resolved == "/aerostat/odom"
    assert contract.resolve(odom.name, "/aerostat2") == "/aerostat2/odom"
    assert contract.resolve("/clock", "/aerostat2") == "/clock"


def test_a_path_of_the_most_poses_the_controller_takes_fits_its_topics_size():
    """max_bytes (the size a subscriber refuses unread) leaves room for what the topic's check allows: 1000 poses,
    each with a 64-character frame id; 4000 do not fit (the failing case)."""
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path
    from rclpy.serialization import serialize_message

    from aerostat_ros.control.controller import MAX_PATH_WAYPOINTS

    topic = contract.load("aerostat_controller").topic("path")

    def size(n):
        pose = PoseStamped()
        pose.header.frame_id = "x" * 64
        return len(serialize_message(Path(poses=[pose] * n)))
    assert size(MAX_PATH_WAYPOINTS) <= topic.max_bytes < size(4 * MAX_PATH_WAYPOINTS)
