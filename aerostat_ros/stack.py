"""The stack, defined once: which nodes, with which parameter file, and which run on sim time.  Used by
aerostat-bringup (processes from the venv) and by launch/aerostat.launch.py (ros2 launch on a ROS install)."""

from __future__ import annotations

from dataclasses import dataclass, field

from aerostat_ros.contract import DEFAULT_NAMESPACE


@dataclass(frozen=True)
class StackNode:
    """One node of the stack: its name, module, parameter file and whether it owns the clock."""
    name: str            # the node's name (and its executable's)
    module: str          # python -m MODULE runs it
    params_file: str     # under config/
    owns_clock: bool     # the sim publishes /clock and paces itself on the wall clock; the others follow it


STACK = (
    StackNode("aerostat_sim", "aerostat_ros.nodes.sim_node", "aerostat_sim.yaml", owns_clock=True),
    StackNode("aerostat_allocator", "aerostat_ros.nodes.allocator_node", "aerostat_allocator.yaml", owns_clock=False),
    StackNode("aerostat_estimator", "aerostat_ros.nodes.estimator_node", "aerostat_estimator.yaml", owns_clock=False),
    StackNode("aerostat_mavlink_bridge", "aerostat_ros.nodes.mavlink_bridge_node", "aerostat_mavlink_bridge.yaml",
              owns_clock=False),
    StackNode("aerostat_controller", "aerostat_ros.nodes.controller_node", "aerostat_controller.yaml",
              owns_clock=False),
    StackNode("aerostat_viewer", "aerostat_ros.nodes.viewer_node", "aerostat_viewer.yaml", owns_clock=False),
)
FOXGLOVE_PORT = 8765           # vehicle k of a fleet: 8765 + (k - 1)


@dataclass(frozen=True)
class PlannedNode:
    """One process of a stack: which node, its label in logs, its namespace and its parameters beyond its file;
    ``file_parameters`` name a parameter file of the config folder (the folder is the runner's to add)."""
    label: str
    node: StackNode
    namespace: str
    parameters: dict
    file_parameters: dict = field(default_factory=dict)


def _parameters(node: StackNode, use_sim_time: bool, preset: str | None, **extra) -> dict:
    out = {"use_sim_time": bool(use_sim_time and not node.owns_clock)}
    if preset:
        out["model_preset"] = preset
    return {**out, **extra}


FLEET_SPACING_M = 50.0         # a fleet's vehicles start this far apart, in a row to the east (hulls are 15-36 m)


def plan(vehicles: int = 1, namespace: str = DEFAULT_NAMESPACE, use_sim_time: bool = True,
         preset: str | None = None, view: bool = True, allocator_in_sim: bool = False,
         spacing_m: float = FLEET_SPACING_M) -> list:
    """The processes of the stack.  One vehicle: sim, allocator, estimator, bridge and controller in ``namespace``.
    A fleet of n: one sim (namespace /) hosting aerostat1..n (each under /aerostatK, frames aerostatK/...), and per
    vehicle the processes of ``vehicle_plan``; vehicle K starts (K - 1) ``spacing_m`` east of the origin.  Every
    node but the sim runs on the sim's /clock when
    ``use_sim_time``.  ``view`` False leaves the viewers out.  ``allocator_in_sim``: no allocator processes; the sim
    hosts each vehicle's allocator (allocator_in_process, with the allocator's parameter file)."""
    sim, allocator, viewer = STACK[0], STACK[1], STACK[5]

    def planned_sim(ns, **extra):
        if not allocator_in_sim:
            return PlannedNode(sim.name, sim, ns, _parameters(sim, use_sim_time, preset, **extra))
        return PlannedNode(sim.name, sim, ns, _parameters(sim, use_sim_time, preset, allocator_in_process=True,
                                                          **extra),
                           {"allocator_params_file": allocator.params_file})

    if vehicles == 1:
        return [planned_sim(namespace) if n is sim else PlannedNode(n.name, n, namespace,
                                                                   _parameters(n, use_sim_time, preset))
                for n in STACK if (view or n is not viewer) and not (allocator_in_sim and n is allocator)]
    names = [f"aerostat{k}" for k in range(1, vehicles + 1)]
    out = [planned_sim("/", vehicles=[f"{n}@{k * spacing_m:g},0" for k, n in enumerate(names)])]
    for k, name in enumerate(names, start=1):
        out += vehicle_plan(name, f"/{name}", k, use_sim_time, {"model_preset": preset} if preset else {}, view,
                            allocator_in_sim)
    return out


def vehicle_plan(name: str, namespace: str, k: int, use_sim_time: bool = True, model: dict | None = None,
                 view: bool = True, allocator_in_sim: bool = False, sim_node: str = "/aerostat_sim") -> list:
    """The processes of vehicle K of a fleet (a vehicle the sim hosts as ``name``, in ``namespace``, frames
    ``name/...``): an allocator (unless the sim hosts it), an estimator, a MAVLink bridge as system K sending to
    the ground stations' 127.0.0.1:14550 (all vehicles: one ground station sees the fleet) and to its own offboard
    port (``offboard_port``), a controller, and a viewer serving Foxglove on 127.0.0.1:8765+(K-1).
    ``model``: the model parameters (model_preset or model_params_file) the vehicle's nodes take; ``sim_node``:
    the sim's full name (whose parameters the bridge shows)."""
    _, allocator, estimator, bridge, controller, viewer = STACK
    model = dict(model or {})

    def planned(node, **extra):
        params = {**_parameters(node, use_sim_time, None), **model, "frame_prefix": f"{name}/", **extra}
        return PlannedNode(f"{node.name}[{name}]", node, namespace, params)

    out = [] if allocator_in_sim else [planned(allocator)]
    endpoints = [f"udpout:127.0.0.1:{GCS_PORT}", f"udpout:127.0.0.1:{offboard_port(k)}"]
    out += [planned(estimator),
            planned(bridge, system_id=k, endpoints=endpoints, sim_node=sim_node),
            planned(controller)]
    if view:
        out.append(planned(viewer, foxglove_port=FOXGLOVE_PORT + k - 1))
    return out


def _ros_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(f"'{v}'" for v in value) + "]"
    return str(value)


def ros_arguments(planned: PlannedNode, params_dir) -> list:
    """The --ros-args of a planned process: its parameter file, namespace and parameters."""
    args = ["--ros-args", "--params-file", str(params_dir / planned.node.params_file), "-r",
            f"__ns:={planned.namespace}"]
    for key, value in planned.parameters.items():
        args += ["-p", f"{key}:={_ros_value(value)}"]
    for key, name in planned.file_parameters.items():
        args += ["-p", f"{key}:={params_dir / name}"]
    return args


GCS_PORT = 14550               # every vehicle sends here: a ground station tells them apart by system id (PX4's rule)
OFFBOARD_PORT = 14540          # vehicle k's offboard port (MAVSDK and other APIs): 14540 + k - 1, skipping 14550


def offboard_port(k: int) -> int:
    """Vehicle k's (1-based) offboard port: 14540 + k - 1 as PX4's multi-vehicle SITL, past 14550 from k = 11 on,
    so that no two vehicles share one and none is the ground stations' port."""
    port = OFFBOARD_PORT + k - 1
    return port + 1 if port >= GCS_PORT else port


def _file_parameter(params_dir, planned: PlannedNode, name: str):
    """A parameter of a planned process as it will start: its own, else its parameter file's, else its table's
    default (None for a name the node's table lacks)."""
    if name in planned.parameters:
        return planned.parameters[name]
    import yaml

    from aerostat_ros.param import by_name
    from aerostat_ros.parameters import table_of

    try:
        data = yaml.safe_load((params_dir / planned.node.params_file).read_text()) or {}
    except (OSError, yaml.YAMLError):
        data = {}
    for key, section in data.items():
        if key.endswith(planned.node.name) and isinstance(section, dict):
            value = (section.get("ros__parameters") or {}).get(name)
            if value is not None:
                return value
    p = by_name(table_of(planned.node.name)).get(name)
    return p.default if p is not None else None


def _link_hint(link: str) -> str:
    """How a ground station connects to one of a bridge's links (udpout:HOST:PORT or udpin:HOST:PORT)."""
    kind, _, where = link.partition(":")
    if kind == "udpin":
        return f"a ground station sending to udp {where}"
    if where.endswith(f":{GCS_PORT}"):
        return f"QGroundControl, or mavproxy.py --master=udpin:{where}"
    return f"MAVSDK on udpin://{where}, or pymavlink on udpin:{where}"


def ready_banner(planned_nodes, params_dir, layout_path) -> str:
    """What an operator needs once the stack is up: where the ground stations connect (each bridge's system id
    and links), where Foxglove connects and the layout to import, that the vehicles start disarmed, how to stop."""
    bridges = [p for p in planned_nodes if p.node.name == "aerostat_mavlink_bridge"]
    viewers = [p for p in planned_nodes if p.node.name == "aerostat_viewer"]
    lines = ["ready"]
    for b in bridges:
        links = [_link_hint(link) for link in _file_parameter(params_dir, b, "endpoints") or []]
        sysid = _file_parameter(params_dir, b, "system_id") or 1
        lines.append(f"  MAVLink system {sysid} ({b.namespace}): {'; '.join(links)}")
    for v in viewers:
        if _file_parameter(params_dir, v, "foxglove") is False:
            continue
        host = _file_parameter(params_dir, v, "foxglove_host") or "127.0.0.1"
        port = _file_parameter(params_dir, v, "foxglove_port")
        lines.append(f"  Foxglove {v.namespace}: ws://{host}:{port} (Open connection -> Foxglove WebSocket), "
                     f"layout {layout_path}")
    lines.append("  disarmed: arm from your ground station (or the sim's sim/arm service)")
    lines.append("  stop: Ctrl-C (every node stops with it)")
    return "\n".join(lines)
