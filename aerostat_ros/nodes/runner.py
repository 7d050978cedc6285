"""A node's main (``run_node``): build it, its companions, their sim time and the executor; a startup error
exits 2 with one line; spin until Ctrl-C or shutdown, and a stop that lands at any point ends it quietly."""

from __future__ import annotations

import signal
import sys

import rclpy
from rclpy.executors import ExternalShutdownException

from aerostat_ros.model.params import ParameterError
from aerostat_ros.nodes.node_parameters import warn_undeclared_overrides
from aerostat_ros.nodes.rclpy_internals import RequestInfoExecutor
from aerostat_ros.nodes.timing import SimTime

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
