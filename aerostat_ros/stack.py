"""The stack, defined once: which nodes, with which parameter file, and which run on sim time.  Used by
aerostat-bringup (processes from the venv) and by launch/aerostat.launch.py (ros2 launch on a ROS install)."""

from __future__ import annotations

from dataclasses import dataclass

from aerostat_ros.contract import DEFAULT_NAMESPACE


@dataclass(frozen=True)
class StackNode:
    name: str            # the node's name (and its executable's)
    module: str          # python -m MODULE runs it
    params_file: str     # under config/
    owns_clock: bool     # the sim publishes /clock and paces itself on the wall clock; the others follow it


STACK = (
    StackNode("aerostat_sim", "aerostat_ros.nodes.sim_node", "aerostat_sim.yaml", owns_clock=True),
    StackNode("aerostat_allocator", "aerostat_ros.nodes.allocator_node", "aerostat_allocator.yaml", owns_clock=False),
    StackNode("aerostat_mavlink_bridge", "aerostat_ros.nodes.mavlink_bridge_node", "aerostat_mavlink_bridge.yaml",
              owns_clock=False),
)
MODEL_NODES = ("aerostat_sim", "aerostat_allocator", "aerostat_mavlink_bridge")   # declare model_preset


def ros_arguments(node: StackNode, params_path, namespace: str = DEFAULT_NAMESPACE, use_sim_time: bool = True,
                  preset: str | None = None) -> list:
    """The --ros-args of one node of the stack: its parameter file, its namespace, use_sim_time (true for every
    node but the one that owns the clock) and the model preset."""
    args = ["--ros-args", "--params-file", str(params_path), "-r", f"__ns:={namespace}"]
    args += ["-p", f"use_sim_time:={'true' if use_sim_time and not node.owns_clock else 'false'}"]
    if preset:
        args += ["-p", f"model_preset:={preset}"]
    return args


def fleet_port(base: int, k: int) -> int:
    """Vehicle k's (1-based) port for a base port: 14550 + 10 (k - 1), as several SITL instances do."""
    return base + 10 * (k - 1)


def fleet_commands(n: int, params_dir, use_sim_time: bool = True, preset: str | None = None) -> list:
    """[(label, module, ros args)] for a fleet of n vehicles: one sim hosting aerostat1..n (namespace /, each
    vehicle under /aerostatK with frames aerostatK/...), and per vehicle an allocator and a MAVLink bridge in
    /aerostatK, the bridge as MAVLink system K sending to 127.0.0.1:14550+10(K-1) and 14540+10(K-1)."""
    sim, allocator, bridge = STACK
    names = [f"aerostat{k}" for k in range(1, n + 1)]
    vehicles = "[" + ",".join(f"'{v}'" for v in names) + "]"
    out = [(sim.name, sim.module, ros_arguments(sim, params_dir / sim.params_file, "/", use_sim_time, preset)
            + ["-p", f"vehicles:={vehicles}"])]
    for k, name in enumerate(names, start=1):
        extra = ["-p", f"frame_prefix:={name}/"]
        out.append((f"{allocator.name}[{name}]", allocator.module,
                    ros_arguments(allocator, params_dir / allocator.params_file, f"/{name}", use_sim_time, preset)
                    + extra))
        endpoints = f"['udpout:127.0.0.1:{fleet_port(14550, k)}','udpout:127.0.0.1:{fleet_port(14540, k)}']"
        out.append((f"{bridge.name}[{name}]", bridge.module,
                    ros_arguments(bridge, params_dir / bridge.params_file, f"/{name}", use_sim_time, preset)
                    + extra + ["-p", f"system_id:={k}", "-p", f"endpoints:={endpoints}", "-p",
                               "sim_node:=/aerostat_sim"]))
    return out
