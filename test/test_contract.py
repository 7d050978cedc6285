"""The contract in msg_schemas/: well formed, its types exist, and README's interface table is made from it."""

from aerostat_ros import contract
from ros_helpers import ROOT


def test_every_type_in_the_contract_imports():
    for c in contract.all_contracts():
        for t in c.topics.values():
            assert t.msg_class.__name__ == t.type.split("/")[-1]
            assert t.direction in ("publish", "subscribe")
            # relative to the node's namespace, but for the two global topics
            assert t.name.startswith("/") == (t.name in ("/diagnostics", "/clock")), t.name
            assert t.resolved.startswith("/")
        for s in c.services.values():
            assert hasattr(s.srv_class, "Request")


def test_command_ranges_resolve_against_the_model_parameters():
    from aerostat_ros.model.params import preset

    t = contract.load("aerostat_sim").topic("thruster_command")
    assert t.field_range("effort", preset("demo_15m")) == (0.0, 100.0)
    low, high = t.field_range("position")
    assert low < 0 < high


def test_readme_interface_table_is_the_contract():
    assert contract.markdown_table() in (ROOT / "README.md").read_text()


def test_names_resolve_in_the_default_namespace_and_move_with_it():
    odom = contract.load("aerostat_sim").topic("odom")
    assert odom.resolved == "/aerostat/odom"
    assert contract.resolve(odom.name, "/aerostat2") == "/aerostat2/odom"
    assert contract.resolve("/clock", "/aerostat2") == "/clock"
