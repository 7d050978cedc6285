"""Every place the nodes lean on rclpy below its public API, in one module, for the rclpy this package pins.

- ``RequestInfoExecutor``: the single-threaded executor, keeping each service request's rmw info (its source
  timestamp) on the Service while the callback runs (it overrides ``Executor._take_service``);
- ``take_messages``: the messages waiting on a subscription, taken straight from its handle (``take_message``),
  without an executor callback apiece (``Taps``);
- ``detach_time_source``: rclpy's TimeSource without its /clock subscription (``Node._time_source``; ``SimTime``);
- ``RCLError``: the error rcl raises for a bad argument or parameter file (``rclpy.impl``).

Importing it on another rclpy than the pinned series fails at once, naming both versions, instead of failing
somewhere inside a callback.
"""

from __future__ import annotations

from importlib import metadata

RCLPY_DISTRIBUTION = "ros-jazzy-rclpy"
RCLPY_SERIES = "7.1."            # rclpy of ROS 2 Jazzy, pinned in requirements.txt (7.1.6)


def check_rclpy_version(version: str | None = None) -> str:
    """The installed rclpy's version; RuntimeError naming it when it is not of RCLPY_SERIES."""
    if version is None:
        try:
            version = metadata.version(RCLPY_DISTRIBUTION)
        except metadata.PackageNotFoundError:
            version = "unknown (not installed as the ros-jazzy-rclpy wheel)"
    if not version.startswith(RCLPY_SERIES):
        raise RuntimeError(f"aerostat_ros relies on internals of rclpy {RCLPY_SERIES}x ({__name__}); found rclpy "
                           f"{version}: install the version pinned in requirements.txt")
    return version


check_rclpy_version()

from rclpy.exceptions import InvalidHandle  # noqa: E402
from rclpy.executors import SingleThreadedExecutor, await_or_execute  # noqa: E402
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy  # noqa: E402

RCLError = _rclpy.RCLError


class RequestInfoExecutor(SingleThreadedExecutor):
    """The single-threaded executor, also keeping each service request's rmw_service_info (its DDS source and
    received timestamps) on the Service as ``last_request_info`` while the callback runs, so that a node can
    refuse a request that waited too long to be served (rclpy's callbacks see only the request).  The method it
    overrides is rclpy 7's; the rest of the executor is rclpy's own."""

    # rclpy's Executor.__del__ reads this, which its __init__ sets last: one whose context was shut down while it was
    # being made (a stop that lands during a node's start) must be collected quietly, not with a traceback
    _sigint_gc = None

    def _take_service(self, srv):
        try:
            with srv.handle:
                request_and_header = srv.handle.service_take_request(srv.srv_type.Request)
        except InvalidHandle:
            return None

        async def _execute():
            request, header = request_and_header
            if header is None:
                return
            srv.last_request_info = header
            try:
                response = await await_or_execute(srv.callback, request, srv.srv_type.Response())
            finally:
                srv.last_request_info = None
            srv.send_response(response, header)
        return _execute


def take_messages(sub, limit: int = 100_000) -> list:
    """[(message, info)] waiting on one subscription (serialized bytes for a raw one), oldest first."""
    out = []
    with sub.handle:
        for _ in range(limit):
            got = sub.handle.take_message(sub.msg_type, sub.raw)
            if got is None:
                break
            out.append(got)
    return out


def detach_time_source(node) -> None:
    """Drop the /clock subscription of the node's TimeSource; its use_sim_time switch stays."""
    node._time_source.detach_node()


def parameter_overrides(node) -> dict:
    """The values given to a node at its start (-p, --params-file), by name: rclpy's own dict, which
    declare_parameter reads (nodes/node_parameters.py takes an integer for a float parameter by changing it here)."""
    return node._parameter_overrides
