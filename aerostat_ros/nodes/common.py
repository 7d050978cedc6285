"""What the nodes share: QoS from the contract, sim-time stamps, typed parameter declarations, model parameters
from the same preset or file the sim uses, throttled warnings."""

from __future__ import annotations

import math
import signal
from dataclasses import replace
import sys
import time

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.parameter import Parameter
from rclpy.time import Time

from builtin_interfaces.msg import Time as TimeMsg
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType,
                                SetParametersResult)
from rclpy.executors import ExternalShutdownException
from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                              ParameterUninitializedException)
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from aerostat_ros import contract
from aerostat_ros.nodes.cdr import stamp_parts
from aerostat_ros.nodes.rclpy_internals import (RequestInfoExecutor, detach_time_source, parameter_overrides,
                                                take_messages)
from aerostat_ros.model.params import AerostatParams, ParameterError, load_params, preset
from aerostat_ros.param import Param

# a Param's kind -> the ROS parameter type it is declared as
ROS_TYPES = {"bool": ParameterType.PARAMETER_BOOL, "integer": ParameterType.PARAMETER_INTEGER,
             "double": ParameterType.PARAMETER_DOUBLE, "string": ParameterType.PARAMETER_STRING,
             "bool_array": ParameterType.PARAMETER_BOOL_ARRAY,
             "double_array": ParameterType.PARAMETER_DOUBLE_ARRAY, "string_array": ParameterType.PARAMETER_STRING_ARRAY}


def prefixed(prefix: str, frame):
    """A contract frame id with the vehicle's prefix (None and '' stay as they are)."""
    return f"{prefix}{frame}" if frame else frame


def vehicle_name(node) -> str:
    """The vehicle a node serves: its namespace without the slash (the diagnostics' hardware_id)."""
    return node.get_namespace().strip("/") or node.get_name()


def qos_of(topic: contract.Topic) -> QoSProfile:
    q = topic.qos
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=int(q.get("depth", 10)),
        reliability=(ReliabilityPolicy.BEST_EFFORT if q.get("reliability") == "best_effort"
                     else ReliabilityPolicy.RELIABLE),
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if q.get("durability") == "transient_local"
                    else DurabilityPolicy.VOLATILE))


def quiet_publisher(node, msg_class, name: str, qos):
    """A publisher without rclpy's default QoS-event handlers (a warning, on the publisher's side, when a subscriber
    with incompatible QoS or type appears).  Each handler is a waitable that the executor sets up again around every
    callback: 13 publishers cost the sim about 45 us a wake-up, measured.  For the high-rate outputs of the sim and
    the allocator; the subscriber still warns of an incompatible QoS on its side (rclpy's and rclcpp's default)."""
    from rclpy.event_handler import PublisherEventCallbacks

    return node.create_publisher(msg_class, name, qos,
                                 event_callbacks=PublisherEventCallbacks(use_default_callbacks=False))


def stamp_of(t_s: float) -> TimeMsg:
    sec, nanosec = stamp_parts(t_s)
    return TimeMsg(sec=sec, nanosec=nanosec)


def seconds_of(stamp: TimeMsg) -> float:
    return stamp.sec + 1e-9 * stamp.nanosec


def descriptor(p: Param) -> ParameterDescriptor:
    """The ROS descriptor of a Param: its type, range and read-only flag; the unit after the description."""
    kind = ROS_TYPES[p.kind]
    d = ParameterDescriptor(description=p.description + (f" [{p.unit}]" if p.unit else ""), type=kind,
                            read_only=p.read_only)
    if kind == ParameterType.PARAMETER_DOUBLE and p.low is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(p.low), to_value=float(p.high), step=0.0)]
    if kind == ParameterType.PARAMETER_INTEGER and p.low is not None:
        d.integer_range = [IntegerRange(from_value=int(p.low), to_value=int(p.high), step=1)]
    return d


def declare_parameters(node, table, defaults=None) -> dict:
    """Declare a table of Params; return their values.  A value given at start (a parameter file, -p) out of its
    range or of another type, or refused by its Param (``Param.refusal``: not among its choices, an array of the
    wrong size), is a ParameterError naming it.  ``defaults``: name -> a default of this node's own (home_alt_m:
    the model's altitude) instead of the table's.  The node keeps the Params (``declared_params``), so that
    ``CheckedParameters`` asks each the same on a set."""
    values = {}
    declared = node.__dict__.setdefault("declared_params", {})
    for p in table:
        if defaults and p.name in defaults:
            p = replace(p, default=defaults[p.name])
        try:
            values[p.name] = _declare(node, p)
        except (InvalidParameterValueException, InvalidParameterTypeException) as exc:
            raise ParameterError(p.name, str(exc)) from None
        reason = p.refusal(values[p.name])
        if reason:
            raise ParameterError(p.name, reason)
        declared[p.name] = p
    return values


def _declare(node, p: Param):
    _integer_as_float(parameter_overrides(node), p.name, p.kind)
    if isinstance(p.default, list) and not p.default:
        # rclpy takes [] for a byte array: declare the type itself, and read "not set" as the empty default
        node.declare_parameter(p.name, Parameter.Type(ROS_TYPES[p.kind]), descriptor(p))
        try:
            return list(node.get_parameter(p.name).value or [])
        except ParameterUninitializedException:
            return []
    node.declare_parameter(p.name, p.default, descriptor(p))
    return node.get_parameter(p.name).value


def _integer_as_float(values: dict, name: str, kind: str):
    """An integer given for a floating-point parameter (-p real_time_factor:=10) is taken as that float."""
    given = values.get(name)
    if given is None:
        return
    if kind == "double" and given.type_ == Parameter.Type.INTEGER:
        values[name] = Parameter(name, Parameter.Type.DOUBLE, float(given.value))
    elif kind == "double_array" and given.type_ == Parameter.Type.INTEGER_ARRAY:
        values[name] = Parameter(name, Parameter.Type.DOUBLE_ARRAY, [float(v) for v in given.value])


def closest_parameter(node, name: str) -> str:
    """' (did you mean NAME?)' for the declared parameter closest to a name, or ''."""
    import difflib

    close = difflib.get_close_matches(name, list(node.list_parameters([], 0).names), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def warn_undeclared_overrides(node) -> list:
    """A warning for each value given at start (-p, a parameter file) that no parameter of the node declares (a
    misspelt name is otherwise ignored without a word); the names."""
    names = sorted(n for n in parameter_overrides(node) if not node.has_parameter(n))
    for n in names:
        node.get_logger().warning(f"parameter {n!r} given at start is not one of {node.get_name()}'s: ignored"
                                  f"{closest_parameter(node, n)}")
    return names


class CheckedParameters:
    """A node's parameter sets, answered with reasons (a mixin before rclpy's Node): a name that no parameter
    declares is refused naming it and the closest one (rclpy's own answer names neither), an empty name is
    refused, an integer for a floating-point parameter is taken as that float, and a value its Param refuses (not
    among its choices, an array of the wrong size or out of range: ``Param.refusal``) is refused with that
    reason."""

    def set_parameters_atomically(self, parameter_list):
        checked = []
        for prm in parameter_list:
            if not prm.name:
                return SetParametersResult(successful=False, reason="a parameter needs a name")
            if not self.has_parameter(prm.name):
                return SetParametersResult(successful=False,
                                           reason=f"no parameter {prm.name!r} on {self.get_name()}"
                                                  f"{closest_parameter(self, prm.name)}")
            kind = {ParameterType.PARAMETER_DOUBLE: "double", ParameterType.PARAMETER_DOUBLE_ARRAY: "double_array"}
            values = {prm.name: prm}
            _integer_as_float(values, prm.name, kind.get(self.describe_parameter(prm.name).type, ""))
            p = getattr(self, "declared_params", {}).get(prm.name)
            reason = p.refusal(values[prm.name].value) if p is not None and not p.read_only else ""
            if reason:
                return SetParametersResult(successful=False, reason=f"{prm.name}: {reason}")
            checked.append(values[prm.name])
        return super().set_parameters_atomically(checked)


def declare_with_model(node, table) -> tuple:
    """Declare a table that holds the model source (MODEL) and home_alt_m: the model first, then the rest, whose
    home_alt_m defaults to the model's altitude_m, so that a vehicle's GNSS altitude, its barometer and the
    atmosphere it flies in agree unless home_alt_m is given.  (values, model)."""
    first = [p for p in table if p.name in ("model_preset", "model_params_file")]
    values = declare_parameters(node, first)
    model = model_params_of(values)
    values.update(declare_parameters(node, [p for p in table if p not in first],
                                     defaults={"home_alt_m": float(model.altitude_m)}))
    return values, model


def model_params_of(values: dict) -> AerostatParams:
    """The model parameter set named by the model_preset / model_params_file parameters."""
    path = values["model_params_file"]
    return load_params(path) if path else preset(values["model_preset"])


class ThrottledLog:
    """At most one warning per key and period; the count of suppressed ones goes into the next."""

    def __init__(self, logger, period_s: float = 1.0):
        self.logger = logger
        self.period_s = period_s
        self._last = {}
        self._suppressed = {}

    def period_passed(self, key: str) -> bool:
        return time.monotonic() - self._last.get(key, -math.inf) >= self.period_s

    def warning(self, key: str, text: str) -> bool:
        """Log now unless this key logged within the period; True when it was logged."""
        now = time.monotonic()
        if now - self._last.get(key, -math.inf) >= self.period_s:
            n = self._suppressed.pop(key, 0)
            self._last[key] = now
            self.logger.warning(text + (f" ({n} more like it suppressed)" if n else ""))
            return True
        self._suppressed[key] = self._suppressed.get(key, 0) + 1
        return False


def guarded(handler, refused, key):
    """``handler`` as a ROS callback that never ends the node: whatever it raises on a message (a refusal with
    its reason, or a fault nobody foresaw) goes to ``refused(key, exc)``, which counts and logs it."""
    def callback(msg):
        try:
            handler(msg)
        except Exception as exc:  # noqa: BLE001 - nothing that arrives on a topic may end a node
            refused(key, exc)
    callback.__name__ = getattr(handler, "__name__", "callback")
    return callback


def request_age_s(service) -> float:
    """Seconds since the client sent the request being served (0 when the middleware gives no stamp)."""
    info = getattr(service, "last_request_info", None)
    sent_ns = getattr(info, "source_timestamp", 0) if info is not None else 0
    return max(0.0, (time.time_ns() - sent_ns) * 1e-9) if sent_ns > 0 else 0.0


def run_node(name: str, make_node, startup_errors=(ParameterError, OSError), args=None) -> int:
    """A node's main: build it (a startup error exits 2 with a one-line reason), spin until Ctrl-C or
    shutdown, clean up."""
    interrupted = []

    def on_sigint(signum, frame):       # rclpy's own handler runs first and chains to this one
        interrupted.append(signum)
        signal.default_int_handler(signum, frame)

    signal.signal(signal.SIGINT, on_sigint)
    rclpy.init(args=args)
    try:                                      # the start: the node, its companions, their sim time, the executor
        node = make_node()
        nodes = [node, *getattr(node, "companions", ())]     # nodes it hosts in its process spin with it
        for n in nodes:
            warn_undeclared_overrides(n)
        for n in nodes:
            n.sim_time = SimTime(n)
        executor = RequestInfoExecutor()
        for n in nodes[1:]:
            executor.add_node(n)
    except startup_errors as exc:
        print(f"{name}: cannot start: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    except KeyboardInterrupt:                 # Ctrl-C while it starts: it stops, quietly
        rclpy.try_shutdown()
        return 0
    except Exception:  # noqa: BLE001 - a stop (SIGTERM, SIGINT) that lands while the node is being made or its sim
        # time subscribed shuts its context down, and the next rclpy call fails: that is a stop, not a failure
        if rclpy.ok() and not interrupted:
            raise
        rclpy.try_shutdown()
        return 0
    try:
        rclpy.spin(node, executor=executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:  # noqa: BLE001 - a shutdown that lands mid-wait surfaces as an RCLError, a Ctrl-C that lands
        # inside a message's conversion as pybind11's RuntimeError: neither is a failure
        if rclpy.ok() and not interrupted:
            raise
    finally:
        for n in reversed(nodes):
            n.destroy_node()
        rclpy.try_shutdown()
    return 0


class Taps:
    """Subscriptions that no executor runs: their messages wait in the middleware's history (KEEP_LAST of the
    QoS depth) until ``drain`` takes them, all at once, from a timer.  For a node that takes many messages and
    needs them in batches, not one callback each (the recorder, the viewer, sim time): rclpy's executor rebuilds
    its wait set around every callback, which costs far more than the take itself.  The subscriptions belong to a
    second node in the owner's context, named ``<owner>_taps`` (one per owner: ``Taps.of``); topic names are
    resolved by the owner (its namespace and remappings)."""

    def __init__(self, owner: "rclpy.node.Node"):
        from rclpy.node import Node

        self.owner = owner
        self.node = Node(f"{owner.get_name()}_taps", namespace=owner.get_namespace(), context=owner.context,
                         start_parameter_services=False, enable_rosout=False)
        self.subs = []

    @classmethod
    def of(cls, owner: "rclpy.node.Node") -> "Taps":
        """The owner's one Taps, made on first use."""
        if getattr(owner, "_aerostat_taps", None) is None:
            owner._aerostat_taps = cls(owner)
        return owner._aerostat_taps

    def add(self, msg_class, topic: str, qos, raw: bool = False):
        sub = self.node.create_subscription(msg_class, self.owner.resolve_topic_name(topic), lambda *_: None, qos,
                                            raw=raw)
        self.subs.append(sub)
        return sub

    @staticmethod
    def drain(sub, limit: int = 100_000):
        """[(message, info)] waiting on one subscription (serialized bytes for a raw one), oldest first."""
        return take_messages(sub, limit)

    def remove(self, sub):
        self.subs.remove(sub)
        self.node.destroy_subscription(sub)

    def destroy(self):
        if self.subs is not None:
            self.subs = None
            self.node.destroy_node()


SIM_TIME_POLL_HZ = 100.0      # wall: how often SimTime sets a node's clock from the newest /clock


class SimTime:
    """``use_sim_time`` without an executor callback for every /clock message.

    rclpy's own TimeSource takes each /clock as a callback of the node's executor, about 150-250 us apiece on a
    small machine, and a lock-stepped or as-fast-as-possible sim sends thousands a second to every node.  Here, while
    use_sim_time is true, /clock waits in a tap that keeps only the newest message, and a steady timer sets the
    node's clock from it SIM_TIME_POLL_HZ times a wall second: the clock follows /clock to within one poll, and
    ROS-time timers fire as it passes them.  rclpy's TimeSource still turns ROS time on and off as use_sim_time
    changes; only its subscription is dropped (nodes/rclpy_internals.py).  ``run_node`` gives every
    node one."""

    def __init__(self, node: "rclpy.node.Node"):
        from rosgraph_msgs.msg import Clock as ClockMsg

        self.node, self.msg_class = node, ClockMsg
        detach_time_source(node)                  # its /clock subscription goes; its use_sim_time switch stays
        self.sub = self.timer = None
        self.polls = self.rejected = 0
        self.throttled = ThrottledLog(node.get_logger())
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._follow(node.get_parameter("use_sim_time").value)
        node.add_post_set_parameters_callback(self._on_parameters)

    def _on_parameters(self, parameters):
        for prm in parameters:
            if prm.name == "use_sim_time":
                self._follow(prm.value is True)

    def _follow(self, on: bool):
        if on and self.sub is None:
            self.sub = Taps.of(self.node).add(self.msg_class, "/clock",
                                              QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
            self.timer = self.node.create_timer(1.0 / SIM_TIME_POLL_HZ, self.poll, clock=self._steady)
        elif not on and self.sub is not None:
            self.node.destroy_timer(self.timer)
            Taps.of(self.node).remove(self.sub)
            self.sub = self.timer = None

    def poll(self):
        """Set the node clock from the newest /clock waiting (nothing when none came since the last poll).  A
        negative time is refused, counted and logged; the clock keeps its last good time."""
        self.polls += 1
        got = Taps.drain(self.sub, limit=2) if self.sub is not None else []
        if not got:
            return
        stamp = got[-1][0].clock
        if stamp.sec < 0:
            self.rejected += 1
            self.throttled.warning("clock", f"/clock at {stamp.sec} s {stamp.nanosec} ns refused ({self.rejected} so "
                                            "far): sim time is never negative; the clock keeps its last time")
            return
        self.node.get_clock().set_ros_time_override(Time.from_msg(stamp))
