"""The topic contract: reads msg_schemas/*.yaml (names, types, frames, units, ranges, QoS) for the nodes.

Nothing in the nodes hard-codes a topic name, a message type or a command limit: they come from here.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import yaml

from aerostat_ros.share import share_path

DEFAULT_NAMESPACE = "/aerostat"     # the nodes' namespace unless remapped (-r __ns:=/other)
MAX_MESSAGE_BYTES = 65_536          # a subscribed message's serialized size, unless its topic says max_bytes


def resolve(name: str, namespace: str = DEFAULT_NAMESPACE) -> str:
    """A contract name as ROS resolves it for a node in ``namespace``: relative names go under it, absolute
    ones (/diagnostics, /clock) stay."""
    return name if name.startswith("/") else f"{namespace.rstrip('/')}/{name}"


def schema_dir() -> Path:
    """msg_schemas/ of the package (aerostat_ros.share)."""
    return share_path("msg_schemas")


@dataclass(frozen=True)
class Topic:
    """One topic of a node's contract: name, type, direction, frames, rate, QoS, joints and fields."""
    key: str
    name: str
    type: str
    direction: str
    frame: str | None = None
    child_frame: str | None = None
    rate: object = None
    when: str | None = None
    qos: dict = field(default_factory=dict)
    joints: tuple = ()
    fields: dict = field(default_factory=dict)
    max_bytes: int = MAX_MESSAGE_BYTES      # a subscriber refuses a larger message before it is built

    @property
    def msg_class(self):
        return message_class(self.type)

    @property
    def resolved(self) -> str:
        """The name in the default namespace (what a tool outside the namespace subscribes to)."""
        return resolve(self.name)

    def field_range(self, field_name: str, params=None):
        """(low, high) of a field; a bound written 'param:NAME' is read from ``params``."""
        low, high = self.fields[field_name]["range"]
        return _bound(low, params), _bound(high, params)


@dataclass(frozen=True)
class Service:
    """One service (or action) of a node's contract: name, type and what it does."""
    key: str
    name: str
    type: str
    meaning: str = ""

    @property
    def srv_class(self):
        return message_class(self.type)

    @property
    def resolved(self) -> str:
        return resolve(self.name)


@dataclass(frozen=True)
class Contract:
    """One node's contract (msg_schemas/<node>.yaml): its frames, topics, services and actions."""
    node: str
    frames: dict
    topics: dict
    services: dict
    actions: dict = field(default_factory=dict)

    def topic(self, key: str) -> Topic:
        return self.topics[key]

    def service(self, key: str) -> Service:
        return self.services[key]


def _bound(value, params):
    if isinstance(value, str) and value.startswith("param:"):
        if params is None:
            raise ValueError(f"range bound {value!r} needs the model parameters")
        return float(getattr(params, value.split(":", 1)[1]))
    return float(value) if value is not None else math.inf


def message_class(type_name: str):
    """The Python class of a ROS interface type 'pkg/msg/Name', 'pkg/srv/Name' or 'pkg/action/Name'."""
    pkg, kind, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


@lru_cache(maxsize=None)
def raw(node: str) -> dict:
    """msg_schemas/<node>.yaml as plain data (for sections beyond topics and services)."""
    return yaml.safe_load((schema_dir() / f"{node}.yaml").read_text())


@lru_cache(maxsize=None)
def load(node: str) -> Contract:
    """The contract of one node, from msg_schemas/<node>.yaml."""
    data = raw(node)
    topics = {}
    for k, v in data.get("topics", {}).items():
        if "ref" in v:        # the same topic as in another node's contract, seen from this node
            other, key = v["ref"].split("/")
            base = load(other).topic(key)
            v = {**{f: getattr(base, f) for f in ("name", "type", "frame", "child_frame", "rate", "when", "qos",
                                                   "joints", "fields", "max_bytes")},
                 **{f: x for f, x in v.items() if f != "ref"}}
        topics[k] = Topic(key=k, name=v["name"], type=v["type"], direction=v["direction"], frame=v.get("frame"),
                          child_frame=v.get("child_frame"), rate=v.get("rate"), when=v.get("when"),
                          qos=v.get("qos", {}), joints=tuple(v.get("joints", ())), fields=v.get("fields", {}),
                          max_bytes=int(v.get("max_bytes", MAX_MESSAGE_BYTES)))
    services, actions = ({k: Service(key=k, name=v["name"], type=v["type"], meaning=v.get("meaning", ""))
                          for k, v in data.get(section, {}).items()} for section in ("services", "actions"))
    return Contract(node=data["node"], frames=data.get("frames", {}), topics=topics, services=services,
                    actions=actions)


def all_contracts():
    return [load(p.stem) for p in sorted(schema_dir().glob("*.yaml"))]
