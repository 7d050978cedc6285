"""The layers a reader can see, kept by a test: every import of the package, read with ast, against the rules of
docs/architecture.md.  The scanner has failing cases of its own, on small trees made here."""

import ast
from pathlib import Path

import pytest

from ros_helpers import ROOT

PACKAGE = "aerostat_ros"
ROS = ("rclpy", "rcl_interfaces", "builtin_interfaces", "std_msgs", "std_srvs", "geometry_msgs", "nav_msgs",
       "sensor_msgs", "diagnostic_msgs", "rosgraph_msgs", "visualization_msgs", "ament_index_python", "rosidl",
       "tf2_msgs", "simulation_interfaces")
MAVLINK = ("pymavlink",)
CORE = ("model", "control", "sim", "sensors", "energy", "gas", "estimation", "gym")    # ROS-free and MAVLink-free
# rclpy below its public API: only in this module
RCLPY_INTERNALS = ("_take_service", "_time_source", "take_message")     # and any import of rclpy.impl
INTERNALS_MODULE = "aerostat_ros/nodes/rclpy_internals.py"


def imports_of(path: Path, root: Path):
    """(line, module) of every import in a file, relative imports resolved against its package."""
    tree = ast.parse(path.read_text(), str(path))
    package = path.relative_to(root).with_suffix("").parts[:-1]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - node.level + 1]
                module = ".".join(base + ((node.module,) if node.module else ()))
            else:
                module = node.module or ""
            if node.module is not None:
                yield node.lineno, module
            for alias in node.names:             # `from aerostat_ros import contract` imports a module
                yield node.lineno, f"{module}.{alias.name}"


SHARED_FACTS = "aerostat_ros.parameters.common"     # the facts every node shares: on the shared floor, with param.py


def layer_of(module: str) -> str:
    """The package's part a module belongs to: 'model', 'nodes', 'frames', ... ('' outside the package); the
    shared facts (parameters/common.py) are 'param', with the parameter type."""
    if module == SHARED_FACTS or module.startswith(SHARED_FACTS + "."):
        return "param"
    parts = module.split(".")
    return parts[1] if parts[0] == PACKAGE and len(parts) > 1 else ""


def _top(module):
    return module.split(".")[0]


def violations(root: Path) -> list:
    """Every import that breaks a rule, as 'path:line: what', each (line, rule) once."""
    seen, out = set(), []
    for v in _violations(root):
        key = (v.split(": ", 1)[0], v.rsplit(" (", 1)[-1])
        if key not in seen:
            seen.add(key)
            out.append(v)
    return out


def _violations(root: Path) -> list:
    out = []
    for path in sorted((root / PACKAGE).rglob("*.py")):
        rel = path.relative_to(root).as_posix()
        here = layer_of(".".join(path.relative_to(root).with_suffix("").parts))
        node_module = here == "nodes" and path.stem.endswith("_node")
        for line, module in imports_of(path, root):
            there = layer_of(module)
            where = f"{rel}:{line}: imports {module}"
            if here == "model" and (there not in ("", "model") or _top(module) in ROS + MAVLINK):
                out.append(f"{where} (model/ imports nothing of the package above it, nor ROS or MAVLink)")
            if here in CORE and _top(module) in ROS + MAVLINK:
                out.append(f"{where} ({here}/ knows nothing of ROS or MAVLink)")
            if here == "control" and there in ("sim", "mavlink", "nodes", "contract"):
                out.append(f"{where} (control/ does not import sim/, mavlink/, nodes/ or the contract)")
            if here == "sensors" and there in ("control", "sim", "mavlink", "nodes", "contract", "parameters"):
                out.append(f"{where} (sensors/ reads the model alone: no control/, sim/, mavlink/, nodes/, contract "
                           "or parameters)")
            if here == "energy" and there in ("control", "sim", "mavlink", "nodes", "contract", "parameters"):
                out.append(f"{where} (energy/ reads the model alone: no control/, sim/, mavlink/, nodes/, contract "
                           "or parameters)")
            if here == "gas" and there in ("control", "sim", "mavlink", "nodes", "contract", "parameters"):
                out.append(f"{where} (gas/ reads the model and the sun alone: no control/, sim/, mavlink/, "
                           "nodes/, contract or parameters)")
            if here == "estimation" and there in ("control", "sim", "mavlink", "nodes", "contract", "parameters"):
                out.append(f"{where} (estimation/ is a library: no control/, sim/, mavlink/, nodes/, contract or "
                           "parameters)")
            if here == "gym" and there in ("contract", "nodes", "mavlink", "parameters", "recording"):
                out.append(f"{where} (gym/ is ROS-free: no contract, nodes/, mavlink/, parameters or recording/)")
            if here == "sim" and there in ("contract", "nodes", "mavlink"):
                out.append(f"{where} (sim/ does not import the contract, nodes/ or mavlink/)")
            if here == "mavlink" and (_top(module) in ROS or there in ("nodes", "contract")):
                out.append(f"{where} (mavlink/ knows nothing of ROS)")
            if here == "mavlink" and there == "parameters":
                out.append(f"{where} (mavlink/ holds its own table; the nodes' tables above it compose it)")
            if here == "param" and there not in ("", "param"):
                out.append(f"{where} (param.py and parameters/common.py stand on nothing of the package)")
            other = [p for p in module.split(".")[2:3] if p.endswith("_node")]
            if node_module and there == "nodes" and other and other[0] != path.stem:
                out.append(f"{where} (a node module does not import another)")
            if here not in ("nodes", "") and there == "nodes":
                out.append(f"{where} (only nodes/ imports nodes/)")
        if rel != INTERNALS_MODULE:
            out += [f"{rel}:{line}: uses {name} (rclpy internals live in {INTERNALS_MODULE})"
                    for line, name in internals_used(path)]
    return out


def internals_used(path: Path):
    """(line, name) of each use of rclpy below its public API: an attribute or method of those names, an import
    of rclpy.impl."""
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        name = (node.attr if isinstance(node, ast.Attribute) else node.name if isinstance(node, ast.FunctionDef)
                else None)
        if name in RCLPY_INTERNALS:
            yield node.lineno, name
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            modules = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
            yield from ((node.lineno, m) for m in modules if m.startswith("rclpy.impl"))


def test_the_package_keeps_its_layers():
    assert violations(ROOT) == []


def write(root, files: dict):
    for rel, text in files.items():
        p = root / PACKAGE / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)


@pytest.mark.parametrize("files, expected", [
    ({"model/a.py": "from aerostat_ros.frames import x\n"}, "model/ imports nothing"),
    ({"model/a.py": "from ..sim import engine\n"}, "model/ imports nothing"),
    ({"model/a.py": "import rclpy\n"}, "model/ imports nothing"),
    ({"control/a.py": "from aerostat_ros.sim.engine import SimEngine\n"}, "control/ does not import"),
    ({"control/a.py": "from pymavlink import mavutil\n"}, "knows nothing of ROS or MAVLink"),
    ({"sim/a.py": "from aerostat_ros import contract\n"}, "sim/ does not import"),
    ({"gym/a.py": "from aerostat_ros.parameters import sim\n"}, "gym/ is ROS-free"),
    ({"gym/a.py": "import rclpy\n"}, "knows nothing of ROS"),
    ({"sim/a.py": "from geometry_msgs.msg import Twist\n"}, "knows nothing of ROS"),
    ({"mavlink/a.py": "from rclpy.node import Node\n"}, "mavlink/ knows nothing of ROS"),
    ({"mavlink/a.py": "from aerostat_ros.parameters.bridge import PARAMS\n"}, "mavlink/ holds its own table"),
    ({"sensors/a.py": "from aerostat_ros.parameters.sensors import PARAMS\n"}, "sensors/ reads the model alone"),
    ({"energy/a.py": "from aerostat_ros.sim.engine import SimEngine\n"}, "energy/ reads the model alone"),
    ({"energy/b.py": "import rclpy\n"}, "energy/ knows nothing of ROS"),
    ({"gas/a.py": "from aerostat_ros.sim.engine import SimEngine\n"}, "gas/ reads the model"),
    ({"gas/b.py": "from rclpy.node import Node\n"}, "gas/ knows nothing of ROS"),
    ({"parameters/common.py": "from aerostat_ros.model.params import preset\n"}, "stand on nothing"),
    ({"nodes/a_node.py": "from aerostat_ros.nodes.b_node import B\n"}, "a node module does not import another"),
    ({"nodes/a_node.py": "from .b_node import B\n"}, "a node module does not import another"),
    ({"studies/a.py": "from aerostat_ros.nodes.topics import qos_of\n"}, "only nodes/ imports nodes/"),
    ({"nodes/topics.py": "x = node._time_source\n"}, "rclpy internals live in"),
    ({"nodes/topics.py": "from rclpy.impl.implementation_singleton import rclpy_implementation\n"},
     "rclpy internals live in"),
    ({"nodes/topics.py": "class E:\n    def _take_service(self, srv):\n        pass\n"}, "rclpy internals live in"),
])
def test_the_scanner_finds_each_kind_of_violation(tmp_path, files, expected):
    write(tmp_path, files)
    found = violations(tmp_path)
    assert any(expected in v for v in found), found


def test_the_scanner_lets_the_allowed_arrows_through(tmp_path):
    write(tmp_path, {
        "model/a.py": "import numpy as np\nfrom .b import c\nfrom aerostat_ros.model.state import X\n",
        "control/a.py": "from aerostat_ros.model.state import X\nfrom aerostat_ros.validation import v\n",
        "sim/a.py": "from aerostat_ros.control.controller import C\nfrom aerostat_ros.model import wind\n",
        "mavlink/a.py": "from pymavlink import mavutil\nfrom aerostat_ros.control.navigator import N\n",
        "nodes/a_node.py": "import rclpy\nfrom aerostat_ros.nodes.topics import q\nfrom .a_node import X\n",
        "nodes/rclpy_internals.py": "x = node._time_source\n",
        "sensors/b.py": "from aerostat_ros.parameters.common import HOME_LAT\n",
        "mavlink/b.py": "from aerostat_ros.parameters.common import HOME_LAT\nfrom aerostat_ros.param import Param\n",
        "parameters/common.py": "from aerostat_ros.param import Param\n",
    })
    assert violations(tmp_path) == []


def test_the_rclpy_internals_module_refuses_another_rclpy_with_both_versions_named():
    from aerostat_ros.nodes.rclpy_internals import RCLPY_SERIES, check_rclpy_version

    assert check_rclpy_version().startswith(RCLPY_SERIES)
    with pytest.raises(RuntimeError, match=r"rclpy 7\.1\.x .*found rclpy 8\.0\.1"):
        check_rclpy_version("8.0.1")


def undocumented(root: Path) -> list:
    """Modules and public classes of the package without a docstring saying what they are for."""
    out = []
    for path in sorted((root / PACKAGE).rglob("*.py")):
        tree = ast.parse(path.read_text(), str(path))
        rel = path.relative_to(root).as_posix()
        if path.name != "__init__.py" and not ast.get_docstring(tree):
            out.append(rel)
        out += [f"{rel}: {n.name}" for n in tree.body
                if isinstance(n, ast.ClassDef) and not n.name.startswith("_") and not ast.get_docstring(n)]
    return out


def test_every_module_and_public_class_says_what_it_is_for(tmp_path):
    assert undocumented(ROOT) == []
    write(tmp_path, {"model/a.py": '"""A room."""\n\nclass Told:\n    """Yes."""\n\nclass Untold:\n    pass\n',
                     "model/b.py": "x = 1\n"})
    assert undocumented(tmp_path) == ["aerostat_ros/model/a.py: Untold", "aerostat_ros/model/b.py"]


# state with one owner: (the attribute chain's tail, the one module that may assign it)
OWNED = ((("telemetry", "armed"), "aerostat_ros/mavlink/arming.py"),
         (("nav", None), "aerostat_ros/control/navigator.py"))


def _chain(node) -> list:
    out = []
    while isinstance(node, ast.Attribute):
        out.append(node.attr)
        node = node.value
    if isinstance(node, ast.Name):
        out.append(node.id)
    return list(reversed(out))


def ownership_violations(root: Path) -> list:
    """'file:line: sets x.y' for each assignment to owned state outside its owner: the vehicle's armed state
    (``telemetry.armed``, mavlink/arming.py's Arming) and the navigator's inputs (any
    ``nav.<attr>``: its methods set them)."""
    out = []
    for path in sorted((root / PACKAGE).rglob("*.py")):
        rel = path.relative_to(root).as_posix()
        for node in ast.walk(ast.parse(path.read_text(), rel)):
            targets = node.targets if isinstance(node, ast.Assign) else \
                [node.target] if isinstance(node, (ast.AugAssign, ast.AnnAssign)) else []
            for target in targets:
                chain = _chain(target)
                for (owner_attr, attr), owner in OWNED:
                    hit = (len(chain) >= 2 and chain[-2] == owner_attr and (attr is None or chain[-1] == attr)
                           and "config" not in chain)          # a config (config.nav) is data, not the state
                    if hit and rel != owner:
                        out.append(f"{rel}:{node.lineno}: sets {'.'.join(chain)} (its owner is {owner})")
    return out


def test_armed_and_the_navigators_inputs_each_have_one_owner():
    assert ownership_violations(ROOT) == []


def test_setting_owned_state_from_outside_is_caught(tmp_path):
    write(tmp_path, {"mavlink/commands.py": "def f(v):\n    v.telemetry.armed = True\n    v.nav.rally = ()\n",
                     "mavlink/arming.py": "def g(self):\n    self.telemetry.armed = False\n"})
    assert ownership_violations(tmp_path) == [
        "aerostat_ros/mavlink/commands.py:2: sets v.telemetry.armed (its owner is aerostat_ros/mavlink/arming.py)",
        "aerostat_ros/mavlink/commands.py:3: sets v.nav.rally (its owner is aerostat_ros/control/navigator.py)"]
