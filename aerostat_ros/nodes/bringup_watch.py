"""aerostat-bringup's watch on the sim's vehicles: which entities the sim has now (the standard get_entities and
get_entity_info, simulation_interfaces), so that bringup starts the processes of a vehicle spawned at run time and
stops those of one deleted.  ROS-free callers get plain data: {name: (namespace, model)}."""

from __future__ import annotations

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from aerostat_ros import contract

NAMESPACE_TAG = "namespace:"          # the tag of an entity that says its namespace (nodes/sim_interfaces.py)


class EntityWatch:
    """A client of the sim's get_entities and get_entity_info, in a context of its own."""

    def __init__(self, sim_namespace: str):
        from simulation_interfaces.srv import GetEntities, GetEntityInfo

        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = Node("aerostat_bringup_watch", context=self.context, start_parameter_services=False,
                         enable_rosout=False)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        sim = contract.load("aerostat_sim")
        self.entities = self.node.create_client(GetEntities,
                                                contract.resolve(sim.services["get_entities"].name, sim_namespace))
        self.info = self.node.create_client(GetEntityInfo,
                                            contract.resolve(sim.services["get_entity_info"].name, sim_namespace))
        self.classes = GetEntities, GetEntityInfo
        self.known = {}                   # name -> (namespace, model), as last read

    def _call(self, client, request, timeout_s):
        if not client.service_is_ready():
            return None
        future = client.call_async(request)
        self.executor.spin_until_future_complete(future, timeout_sec=timeout_s)
        return future.result() if future.done() else None

    def poll(self, timeout_s: float = 2.0):
        """{name: (namespace, model)} of the sim's vehicles now, or None when the sim did not answer."""
        get_entities, get_info = self.classes
        res = self._call(self.entities, get_entities.Request(), timeout_s)
        if res is None or res.result.result != res.result.RESULT_OK:
            return None
        out = {}
        for name in res.entities:
            if name in self.known:
                out[name] = self.known[name]
                continue
            info = self._call(self.info, get_info.Request(entity=name), timeout_s)
            if info is None or info.result.result != info.result.RESULT_OK:
                return None
            tags = list(info.info.tags)
            namespace = next((t[len(NAMESPACE_TAG):] for t in tags if t.startswith(NAMESPACE_TAG)), f"/{name}")
            model = next((t for t in tags if t.startswith(("preset://", "file://", "resource_string"))), "")
            out[name] = (namespace, model)
        self.known = out
        return out

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def model_parameters(model: str) -> dict:
    """The model parameters a vehicle's nodes take for a spawned model's label ({} when none can say it: a model
    given as text, whose nodes then take the stack's)."""
    if model.startswith("preset://"):
        return {"model_preset": model[len("preset://"):]}
    if model.startswith("file://"):
        return {"model_params_file": model[len("file://"):]}
    return {}
