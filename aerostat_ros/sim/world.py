"""The sim's vehicles as the entities of ROS 2's standard simulator interface (simulation_interfaces), without
ROS: each answer the standard asks for, from the engines, and each refusal a ``Refusal`` with its standard result
code and a reason a person can act on.  nodes/sim_interfaces.py turns these into the messages.

- states in the world frame: pose, twist and acceleration observed in the ENU world (REP-103), read from and
  written into the model's NED/FRD state (aerostat_ros.frames does the conversions);
- entity filters: a name regular expression, categories, tags (any or all), an overlap with a box or a sphere;
- bounds: a vehicle's axis-aligned box in its base_link frame, the hull and the nacelle hanging at rest;
- spawn requests: the name, the namespace, the model (a preset, a model file or a model as YAML text) and the pose;
- named poses: home (the world's origin) and each vehicle's start.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aerostat_ros import frames
from aerostat_ros.model.params import (PRESETS, ParameterError, bounded, from_mapping, load_params, load_yaml,
                                      preset)
from aerostat_ros.model.state import EULER, POSITION, RATES, VELOCITY, zero_state
from aerostat_ros.validation import MAX_POSITION_M

# simulation_interfaces/msg/Result's codes (test_sim_interfaces checks them against the generated message)
FEATURE_UNSUPPORTED, OK, NOT_FOUND, INCORRECT_STATE, OPERATION_FAILED = 0, 1, 2, 3, 4
# SpawnEntity's own codes
NAME_NOT_UNIQUE, NAME_INVALID, UNSUPPORTED_FORMAT, NO_RESOURCE, NAMESPACE_INVALID, RESOURCE_PARSE_ERROR = (
    101, 102, 103, 104, 105, 106)
INVALID_POSE = 109                       # SpawnEntity's; SetEntityState's is 101
SET_STATE_INVALID_POSE = 101
# EntityCategory, TagsFilter, Bounds
CATEGORY_ROBOT = 1
FILTER_MODE_ANY, FILTER_MODE_ALL = 0, 1
BOUNDS_EMPTY, BOUNDS_BOX, BOUNDS_CONVEX_HULL, BOUNDS_SPHERE = 0, 1, 2, 3

WORLD_FRAME = "world"                    # every vehicle's odom frame is the world: one origin, ENU
PRESET_SCHEME = "preset://"
FILE_SCHEME = "file://"
SPAWN_FORMATS = ("aerostat_preset", "aerostat_model_yaml")
ENTITY_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")        # a ROS name token: a vehicle's name is its namespace
MAX_SPEED_MPS = 100.0                    # a state set from outside: speeds and rates beyond these are refused
MAX_RATE_RADPS = 10.0
QUATERNION_TOLERANCE = 1e-3              # |q| may differ from 1 by this much (it is normalised)
MAX_MODEL_TEXT = 100_000                 # characters of a model given as YAML text


class Refusal(Exception):
    """A request the standard's result code refuses: ``code`` (the constants above) and a reason."""

    def __init__(self, code: int, message: str):
        super().__init__(message)
        self.code = code
        self.message = message


@dataclass(frozen=True)
class WorldState:
    """An entity's state observed in the ENU world: position (m), orientation (w, x, y, z; base_link FLU to world),
    linear and angular velocity (m/s, rad/s) and acceleration (m/s^2, rad/s^2), all in world axes."""
    position_m: np.ndarray
    orientation_wxyz: np.ndarray
    linear_mps: np.ndarray
    angular_radps: np.ndarray
    linear_accel_mps2: np.ndarray
    angular_accel_radps2: np.ndarray


# --- states ---------------------------------------------------------------------------------------------------------
def world_state(x, x_dot) -> WorldState:
    """The world-frame state of a model state ``x`` (NED/FRD) and its derivative ``x_dot``.
    v_w = R v_b, w_w = R w_b, a_w = R (v_b' + w_b x v_b), alpha_w = R w_b' (R: FRD -> NED), then NED -> ENU."""
    x, x_dot = np.asarray(x, float), np.asarray(x_dot, float)
    q_ned_frd = frames.quat_from_euler_zyx(*x[EULER])
    r = frames.quat_to_matrix(q_ned_frd)
    v_b, w_b = x[VELOCITY], x[RATES]
    return WorldState(
        position_m=frames.ned_to_enu(x[POSITION]),
        orientation_wxyz=frames.q_enu_flu_from_ned_frd(q_ned_frd),
        linear_mps=frames.ned_to_enu(r @ v_b),
        angular_radps=frames.ned_to_enu(r @ w_b),
        linear_accel_mps2=frames.ned_to_enu(r @ (x_dot[VELOCITY] + np.cross(w_b, v_b))),
        angular_accel_radps2=frames.ned_to_enu(r @ x_dot[RATES]))


def _finite(name, values, code):
    v = np.asarray(values, float)
    if not np.all(np.isfinite(v)):
        raise Refusal(code, f"{name} is not finite: {v.tolist()}")
    return v


def checked_pose(position_enu, orientation_xyzw, code) -> tuple:
    """(position NED, (phi, theta, psi)) of a world pose, or Refusal(code): not finite, farther than
    MAX_POSITION_M from the origin, or a quaternion that is not a rotation."""
    p = _finite("position", position_enu, code)
    if np.linalg.norm(p) > MAX_POSITION_M:
        raise Refusal(code, f"position {p.tolist()} m is farther than {MAX_POSITION_M:g} m from the world's origin")
    qx, qy, qz, qw = _finite("orientation", orientation_xyzw, code)
    norm = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
    if abs(norm - 1.0) > QUATERNION_TOLERANCE:
        raise Refusal(code, f"orientation (x, y, z, w) = ({qx:g}, {qy:g}, {qz:g}, {qw:g}) is not a unit quaternion "
                            f"(|q| = {norm:g})")
    q_ned_frd = frames.q_ned_frd_from_enu_flu(np.array([qw, qx, qy, qz]) / norm)
    return frames.enu_to_ned(p), frames.euler_zyx_from_quat(q_ned_frd)


def placed_state(x, position_enu, orientation_xyzw, linear_enu, angular_enu) -> np.ndarray:
    """A copy of model state ``x`` moved to a world pose and twist (the sling keeps its swing relative to the hull),
    or Refusal(SET_STATE_INVALID_POSE / OPERATION_FAILED)."""
    position_ned, euler = checked_pose(position_enu, orientation_xyzw, SET_STATE_INVALID_POSE)
    v = _finite("linear velocity", linear_enu, OPERATION_FAILED)
    w = _finite("angular velocity", angular_enu, OPERATION_FAILED)
    if np.linalg.norm(v) > MAX_SPEED_MPS or np.linalg.norm(w) > MAX_RATE_RADPS:
        raise Refusal(OPERATION_FAILED, f"twist beyond {MAX_SPEED_MPS:g} m/s or {MAX_RATE_RADPS:g} rad/s: "
                                        f"linear {v.tolist()}, angular {w.tolist()}")
    out = np.array(x, float)
    out[POSITION] = position_ned
    out[EULER] = euler
    r_t = frames.quat_to_matrix(frames.quat_from_euler_zyx(*euler)).T         # NED -> FRD
    out[VELOCITY] = r_t @ frames.enu_to_ned(v)
    out[RATES] = r_t @ frames.enu_to_ned(w)
    return out


def start_state(position_enu, orientation_xyzw) -> np.ndarray:
    """The model state at rest at a world pose (a spawn's initial pose), or Refusal(INVALID_POSE)."""
    position_ned, euler = checked_pose(position_enu, orientation_xyzw, INVALID_POSE)
    x = zero_state()
    x[POSITION] = position_ned
    x[EULER] = euler
    return x


def check_frame(frame_id: str, world_frames) -> None:
    """A state is given in the world: '' or 'world', or a vehicle's odom frame (the same origin and axes)."""
    if frame_id not in ("", WORLD_FRAME, *world_frames):
        raise Refusal(NOT_FOUND, f"frame {frame_id!r} does not exist here: states are in the world frame, '' or "
                                 f"{WORLD_FRAME!r} (or a vehicle's odom frame: {', '.join(sorted(world_frames))})")


# --- bounds and filters -------------------------------------------------------------------------------------------
def vehicle_box(params) -> tuple:
    """(lower corner, upper corner) of a vehicle in its base_link (FLU), m: the hull's +-a across and +-c up and down,
    down to the bottom of the nacelle hanging at rest (suspension point, sling, ball)."""
    a, c = params.hull_semi_axis_a_m, params.hull_semi_axis_c_m
    bottom = c + params.sling_length_m + params.nacelle_diameter_m
    return np.array([-a, -a, -bottom]), np.array([a, a, c])


def world_box(params, state: WorldState) -> tuple:
    """The axis-aligned world box around a vehicle's box at its pose."""
    low, high = vehicle_box(params)
    corners = np.array([[x, y, z] for x in (low[0], high[0]) for y in (low[1], high[1]) for z in (low[2], high[2])])
    world = corners @ frames.quat_to_matrix(state.orientation_wxyz).T + state.position_m
    return world.min(axis=0), world.max(axis=0)


def checked_bounds(kind: int, points) -> tuple:
    """A filter's bounds: (kind, array of points) checked, or Refusal.  Boxes and spheres; convex hulls are not
    supported (FEATURE_UNSUPPORTED, as the standard asks)."""
    if kind == BOUNDS_EMPTY:
        return kind, np.zeros((0, 3))
    if kind == BOUNDS_CONVEX_HULL:
        raise Refusal(FEATURE_UNSUPPORTED, "convex hull bounds are not supported: use a box or a sphere")
    if kind not in (BOUNDS_BOX, BOUNDS_SPHERE):
        raise Refusal(OPERATION_FAILED, f"bounds type {kind} is none of EMPTY 0, BOX 1, CONVEX_HULL 2, SPHERE 3")
    p = _finite("bounds points", points, OPERATION_FAILED)
    if p.shape != (2, 3):
        raise Refusal(OPERATION_FAILED, f"a box or sphere has 2 points, got {len(p)}")
    if kind == BOUNDS_SPHERE and not p[1, 0] >= 0.0:
        raise Refusal(OPERATION_FAILED, f"a sphere's radius (the second point's x) is negative: {p[1, 0]:g}")
    return kind, p


def overlaps(bounds: tuple, box: tuple) -> bool:
    """Whether checked bounds overlap a world box (lower, upper)."""
    kind, p = bounds
    low, high = box
    if kind == BOUNDS_EMPTY:
        return True
    if kind == BOUNDS_BOX:
        b_low, b_high = np.minimum(p[0], p[1]), np.maximum(p[0], p[1])
        return bool(np.all(b_low <= high) and np.all(low <= b_high))
    nearest = np.clip(p[0], low, high)                          # the sphere: its centre's distance to the box
    return bool(np.linalg.norm(nearest - p[0]) <= p[1, 0])


MAX_NAME_FILTER_CHARS = 256


def name_pattern(pattern: str):
    """An entity name filter as a regular expression, compiled by RE2 (google-re2): its matching takes time linear
    in the name whatever the pattern, so no filter can stall the sim by backtracking ('(a|a)+b', '.*' x 36).  RE2's
    syntax holds the standard's POSIX extended expressions, but not backreferences or lookaround.  At most
    MAX_NAME_FILTER_CHARS characters; Refusal otherwise."""
    import re2

    if not isinstance(pattern, str) or len(pattern) > MAX_NAME_FILTER_CHARS:
        raise Refusal(OPERATION_FAILED, f"a name filter is at most {MAX_NAME_FILTER_CHARS} characters, got "
                                        f"{len(pattern) if isinstance(pattern, str) else type(pattern).__name__}")
    options = re2.Options()
    options.log_errors = False                   # the refusal says it; RE2 would also print to stderr
    try:
        return re2.compile(pattern, options)
    except re2.error as exc:
        why = exc.args[0].decode(errors="replace") if exc.args and isinstance(exc.args[0], bytes) else str(exc)
        raise Refusal(OPERATION_FAILED,
                      f"name filter {pattern!r} is not a regular expression: {bounded(why)}") from None


def tags_match(tags, wanted, mode: int) -> bool:
    if not wanted:
        return True
    if mode == FILTER_MODE_ALL:
        return set(wanted) <= set(tags)
    if mode == FILTER_MODE_ANY:
        return bool(set(wanted) & set(tags))
    raise Refusal(OPERATION_FAILED, f"tags filter mode {mode} is neither ANY 0 nor ALL 1")


# --- spawning -------------------------------------------------------------------------------------------------------
def spawnables(folder: Path) -> list:
    """(uri, description) of what SpawnEntity takes: each preset, and each model file of the config folder."""
    out = [(f"{PRESET_SCHEME}{name}", (make.__doc__ or name).strip().splitlines()[0]) for name, make in PRESETS.items()]
    for path in sorted(Path(folder).glob("*.yaml")):
        if not path.stem.startswith("aerostat_"):             # the nodes' parameter files are no models
            out.append((f"{FILE_SCHEME}{path.resolve()}", f"model parameters from {path.name}"))
    return out


def within_folders(path: Path, folders) -> bool:
    """Whether ``path``, resolved (links followed, ``..`` taken), lies in one of ``folders`` (resolved too)."""
    resolved = Path(path).resolve()
    return any(resolved.is_relative_to(Path(folder).resolve()) for folder in folders)


def spawn_model(uri: str, resource_string: str, model_folders=()):
    """(model parameters, label) of a spawn's resource: ``preset://NAME``, a model file (``file://PATH`` or a path,
    .yaml) in one of ``model_folders``, or, with no uri, the model's parameters as YAML text; Refusal otherwise.
    A file outside the folders is refused before it is looked at: the answer says nothing of the host's files."""
    import yaml

    if uri:
        if uri.startswith(PRESET_SCHEME):
            name = uri[len(PRESET_SCHEME):]
            if name not in PRESETS:
                raise Refusal(NOT_FOUND, f"unknown preset {name!r}; known: {', '.join(PRESETS)} (GetSpawnables)")
            return preset(name), uri
        path = uri[len(FILE_SCHEME):] if uri.startswith(FILE_SCHEME) else uri
        if "://" in path or not path.endswith((".yaml", ".yml")):
            raise Refusal(UNSUPPORTED_FORMAT, f"{uri!r}: a spawn takes {PRESET_SCHEME}NAME or a model file (.yaml); "
                                              f"formats: {', '.join(SPAWN_FORMATS)}")
        if not within_folders(Path(path), model_folders):
            raise Refusal(NOT_FOUND, f"{bounded(uri)!r}: a model file is spawned from the sim's model folders only "
                                     "(config/ and the model_folders parameter; GetSpawnables lists them)")
        if not Path(path).is_file():
            raise Refusal(NOT_FOUND, f"model file {path!r} does not exist")
        try:
            return load_params(path), f"{FILE_SCHEME}{Path(path).resolve()}"
        except (ParameterError, OSError, UnicodeDecodeError) as exc:
            raise Refusal(RESOURCE_PARSE_ERROR, f"model file {path!r}: {exc}") from None
    if not resource_string:
        raise Refusal(NO_RESOURCE, "neither a uri nor a resource_string: name a preset or a model file "
                                   "(GetSpawnables), or give the model's parameters as YAML text")
    if len(resource_string) > MAX_MODEL_TEXT:
        raise Refusal(RESOURCE_PARSE_ERROR, f"resource_string of {len(resource_string)} characters (at most "
                                            f"{MAX_MODEL_TEXT})")
    try:
        data = load_yaml(resource_string)
        if data is not None and not isinstance(data, dict):
            raise ParameterError("<resource_string>", "the model is a mapping of parameter names to values")
        return from_mapping(data or {}), "resource_string"
    except (yaml.YAMLError, ParameterError, TypeError, ValueError) as exc:
        raise Refusal(RESOURCE_PARSE_ERROR, f"resource_string: {exc}") from None


def spawn_name(name: str, allow_renaming: bool, taken) -> str:
    """The name a spawned vehicle gets: ``name`` if it is a valid ROS name token and free; with allow_renaming, the
    first free ``name_K`` (``aerostat_K`` for no name); Refusal otherwise."""
    taken = set(taken)
    if name and not ENTITY_NAME.fullmatch(name):
        raise Refusal(NAME_INVALID, f"name {name!r}: letters, digits and _, starting with a letter (it is the "
                                    "vehicle's namespace and frame prefix)")
    if name and name not in taken:
        return name
    if not allow_renaming:
        if not name:
            raise Refusal(NAME_INVALID, "no name given (set allow_renaming to have one made)")
        raise Refusal(NAME_NOT_UNIQUE, f"an entity named {name!r} exists (set allow_renaming to have a free name made)")
    base = name or "aerostat"
    k = 2
    while f"{base}_{k}" in taken:
        k += 1
    return f"{base}_{k}"


def spawn_namespace(namespace: str, name: str, taken) -> str:
    """The spawned vehicle's namespace without its leading slash: ``namespace`` (absolute or not), or the name;
    Refusal(NAMESPACE_INVALID) when it is no valid ROS namespace or another vehicle has it."""
    ns = (namespace or name).strip("/") if namespace != "/" else ""
    if not ns or not all(ENTITY_NAME.fullmatch(part) for part in ns.split("/")):
        raise Refusal(NAMESPACE_INVALID, f"namespace {namespace!r}: tokens of letters, digits and _ separated by /, "
                                         "each starting with a letter, and not the root")
    if ns in set(taken):
        raise Refusal(NAMESPACE_INVALID, f"namespace /{ns} is another vehicle's")
    return ns


# --- named poses --------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class NamedPose:
    """A pose with a name (GetNamedPoses): the world's origin or a vehicle's start, ENU."""
    name: str
    description: str
    tags: tuple
    position_m: np.ndarray           # ENU world
    orientation_wxyz: np.ndarray


def named_poses(starts: dict) -> list:
    """home, and ``<vehicle>/start`` for each vehicle's start (starts: name -> model state)."""
    out = [NamedPose("home", "the world's origin, where home is", ("home",), np.zeros(3),
                     np.array([1.0, 0.0, 0.0, 0.0]))]
    for name, x in starts.items():
        out.append(NamedPose(f"{name}/start", f"where {name} starts (and goes back to on a reset)", ("start", name),
                             frames.ned_to_enu(x[POSITION]), frames.attitude_enu_flu(*x[EULER])))
    return out
