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


def plan(vehicles: int = 1, namespace: str = DEFAULT_NAMESPACE, use_sim_time: bool = True,
         preset: str | None = None, view: bool = True, allocator_in_sim: bool = False) -> list:
    """The processes of the stack.  One vehicle: sim, allocator, estimator, bridge and controller in ``namespace``.
    A fleet of n: one sim (namespace /) hosting aerostat1..n (each under /aerostatK, frames aerostatK/...), and per
    vehicle an allocator, an estimator, a MAVLink bridge and a controller in /aerostatK, the bridge as MAVLink system K sending to
    127.0.0.1:14550+10(K-1) and 14540+10(K-1), the viewer serving Foxglove on 127.0.0.1:8765+(K-1).  Every node but
    the sim runs on the sim's /clock when ``use_sim_time``.  ``view`` False leaves the viewers out.
    ``allocator_in_sim``: no allocator processes; the sim hosts each vehicle's allocator (allocator_in_process,
    with the allocator's parameter file)."""
    sim, allocator, estimator, bridge, controller, viewer = STACK

    def params(node, **extra):
        out = {"use_sim_time": bool(use_sim_time and not node.owns_clock)}
        if preset:
            out["model_preset"] = preset
        return {**out, **extra}

    def planned_sim(ns, **extra):
        if not allocator_in_sim:
            return PlannedNode(sim.name, sim, ns, params(sim, **extra))
        return PlannedNode(sim.name, sim, ns, params(sim, allocator_in_process=True, **extra),
                           {"allocator_params_file": allocator.params_file})

    if vehicles == 1:
        return [planned_sim(namespace) if n is sim else PlannedNode(n.name, n, namespace, params(n)) for n in STACK
                if (view or n is not viewer) and not (allocator_in_sim and n is allocator)]
    names = [f"aerostat{k}" for k in range(1, vehicles + 1)]
    out = [planned_sim("/", vehicles=names)]
    for k, name in enumerate(names, start=1):
        if not allocator_in_sim:
            out.append(PlannedNode(f"{allocator.name}[{name}]", allocator, f"/{name}",
                                   params(allocator, frame_prefix=f"{name}/")))
        out.append(PlannedNode(f"{estimator.name}[{name}]", estimator, f"/{name}",
                               params(estimator, frame_prefix=f"{name}/")))
        endpoints = [f"udpout:127.0.0.1:{fleet_port(14550, k)}", f"udpout:127.0.0.1:{fleet_port(14540, k)}"]
        out.append(PlannedNode(f"{bridge.name}[{name}]", bridge, f"/{name}",
                               params(bridge, frame_prefix=f"{name}/", system_id=k, endpoints=endpoints,
                                      sim_node="/aerostat_sim")))
        out.append(PlannedNode(f"{controller.name}[{name}]", controller, f"/{name}",
                               params(controller, frame_prefix=f"{name}/")))
        if view:
            out.append(PlannedNode(f"{viewer.name}[{name}]", viewer, f"/{name}",
                                   params(viewer, frame_prefix=f"{name}/", foxglove_port=FOXGLOVE_PORT + k - 1)))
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


def fleet_port(base: int, k: int) -> int:
    """Vehicle k's (1-based) port for a base port: 14550 + 10 (k - 1), as several SITL instances do."""
    return base + 10 * (k - 1)
