"""Nodes one process can host beside its own, by name (as ROS 2's composition loads components by class name):
the sim hosts each vehicle's allocator this way (``allocator_in_process``), without importing the allocator's
module itself, so that no node module imports another (test_layers)."""

from __future__ import annotations

import importlib

# component name -> "module:class"
COMPONENTS = {
    "aerostat_allocator": "aerostat_ros.nodes.allocator_node:AllocatorNode",
}


def component_class(name: str):
    """The node class registered as ``name``; KeyError naming the known ones."""
    try:
        module, cls = COMPONENTS[name].split(":")
    except KeyError:
        raise KeyError(f"no component {name!r}; known: {sorted(COMPONENTS)}") from None
    return getattr(importlib.import_module(module), cls)
