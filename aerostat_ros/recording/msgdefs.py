"""ROS 2 message definitions as MCAP wants them (schema encoding "ros2msg"): the type's .msg text, then each type it
uses, each after a line of 80 '=' and "MSG: pkg/Name" (the MCAP ROS 2 profile; rosbag2 writes the same).  The
.msg files come from the ROS installation: the venv's share/ (PyPI wheels) or AMENT_PREFIX_PATH."""

from __future__ import annotations

import os
import re
import sys
from functools import lru_cache
from pathlib import Path

PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32",
              "int64", "uint64", "string", "wstring"}
SEPARATOR = "=" * 80
CONSTANT = re.compile(r"^\S+\s+[A-Za-z_]\w*\s*=")     # TYPE NAME=VALUE


def _prefixes():
    out = [Path(sys.prefix)]
    for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if p:
            out.append(Path(p))
    return out


@lru_cache(maxsize=None)
def msg_text(type_name: str) -> str:
    """The .msg text of 'pkg/msg/Name' (or 'pkg/Name'); FileNotFoundError naming where it looked."""
    pkg, name = _split(type_name)
    tried = []
    for prefix in _prefixes():
        path = prefix / "share" / pkg / "msg" / f"{name}.msg"
        tried.append(str(path))
        if path.is_file():
            return path.read_text()
    raise FileNotFoundError(f"no definition of {type_name}: looked in {', '.join(tried)}")


def _split(type_name: str):
    parts = type_name.split("/")
    if len(parts) == 3 and parts[1] == "msg":
        return parts[0], parts[2]
    if len(parts) == 2:
        return parts[0], parts[1]
    raise ValueError(f"a message type is pkg/msg/Name, got {type_name!r}")


def field_types(text: str, package: str):
    """The complex types a .msg text uses, as 'pkg/Name', in order of first use."""
    out = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        if CONSTANT.match(line):
            continue
        kind = line.split()[0]
        base = re.sub(r"\[.*\]$", "", kind)
        base = re.sub(r"<=\d+$", "", base)
        if base in PRIMITIVES or base.startswith("string<") or base.startswith("wstring<"):
            continue
        full = base if "/" in base else f"{package}/{base}"
        if full not in out:
            out.append(full)
    return out


@lru_cache(maxsize=None)
def full_definition(type_name: str) -> str:
    """The ros2msg schema text of a type with every type it depends on (depth-first, each once)."""
    pkg, name = _split(type_name)
    root = msg_text(type_name)
    seen, parts = set(), []

    def visit(tp):
        p, n = _split(tp)
        for dep in field_types(msg_text(f"{p}/msg/{n}"), p):
            if dep in seen:
                continue
            seen.add(dep)
            dp, dn = _split(dep)
            parts.append(f"{SEPARATOR}\nMSG: {dp}/{dn}\n{msg_text(f'{dp}/msg/{dn}')}")
            visit(dep)

    visit(f"{pkg}/{name}")
    return root + "".join("\n" + part for part in parts)
