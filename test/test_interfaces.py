"""The ROS interface packages built here from their definitions (interfaces/, by `make`): each imports with no
sourcing, is the definition in the repository (a stale build fails), and has upstream Jazzy's type hash, so a real
ROS 2 install on another machine talks to it."""

import json
import sys
from pathlib import Path

import pytest

from ros_helpers import ROOT

# upstream ROS 2 Jazzy's type hashes (the generated share/<pkg>/msg/<Type>.json's hash_string)
UPSTREAM = {
    "tf2_msgs/msg/TFMessage": "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087",
}


def installed(type_name: str, suffix: str) -> Path:
    pkg, kind, name = type_name.split("/")
    return Path(sys.prefix) / "share" / pkg / kind / f"{name}{suffix}"


def type_hash(type_name: str) -> str:
    """The hash_string the build generated for a type (its own entry among the referenced types)."""
    doc = json.loads(installed(type_name, ".json").read_text())
    return doc["type_hashes"][0]["hash_string"] if doc["type_hashes"][0]["type_name"] == type_name else ""


@pytest.mark.parametrize("type_name", sorted(UPSTREAM))
def test_each_built_type_imports_is_the_repositorys_definition_and_has_upstreams_hash(type_name):
    pkg, kind, name = type_name.split("/")
    module = __import__(f"{pkg}.{kind}", fromlist=[name])
    assert getattr(module, name)().get_fields_and_field_types()          # the generated class works
    ours = (ROOT / "interfaces" / pkg / kind / f"{name}.{kind}").read_text()
    assert installed(type_name, f".{kind}").read_text() == ours, "stale build: run make"
    assert type_hash(type_name) == UPSTREAM[type_name]


def test_every_interface_package_in_the_repository_has_its_hashes_pinned():
    defined = {f"{p.parts[-3]}/{p.parts[-2]}/{p.stem}" for p in (ROOT / "interfaces").glob("*/msg/*.msg")}
    defined |= {f"{p.parts[-3]}/{p.parts[-2]}/{p.stem}" for p in (ROOT / "interfaces").glob("*/srv/*.srv")}
    assert defined == set(UPSTREAM)
