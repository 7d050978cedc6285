"""aerostat-bringup: start the whole stack as separate processes, each with its parameter file; prefix and
forward their logs; start a vehicle's processes when the sim spawns one at run time, stop them when it is deleted
(nodes/bringup_watch.py); stop them all, by PID, on Ctrl-C or as soon as one dies.  On Linux each child also gets
PR_SET_PDEATHSIG: should bringup itself be killed (SIGKILL, no chance to clean up), the kernel stops its nodes.

ROS installs can use launch/aerostat.launch.py instead (launch_ros is not on PyPI)."""

import argparse
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from aerostat_ros.contract import DEFAULT_NAMESPACE
from aerostat_ros.share import share_path
from aerostat_ros.stack import FLEET_SPACING_M, plan, ready_banner, ros_arguments, vehicle_plan

WATCH_PERIOD_S = 1.0        # how often bringup asks the sim which vehicles it has (--follow-spawns)
# a followed vehicle starts four processes (allocator, estimator, bridge, controller): about 850 MB and half a core
# at real time on the 2-core VM.  By default bringup follows as many as the machine's cores and memory hold.
FOLLOWED_MB = 850
FOLLOWED_CORES = 0.5


def default_follow_limit() -> int:
    """How many spawned vehicles this machine can hold the processes of: by its cores and its available memory,
    less the stack's own (the sim and one vehicle: about two followed vehicles' worth), at least 1."""
    import os

    cores = os.cpu_count() or 1
    try:
        free_mb = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") / 2 ** 20
    except (ValueError, OSError, AttributeError):
        free_mb = FOLLOWED_MB
    return max(1, min(int(cores / FOLLOWED_CORES) - 2, int(free_mb // FOLLOWED_MB) - 2))


def config_dir() -> Path:
    """The parameter files of the stack (config/ of the package)."""
    return share_path("config")


PR_SET_PDEATHSIG = 1        # prctl(2)


def _die_with_parent():
    """In the child, before exec: ask the kernel for SIGTERM when the parent dies (Linux; elsewhere nothing)."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)


def _forward(name, stream, lock):
    for line in iter(stream.readline, ""):
        with lock:
            sys.stdout.write(f"[{name}] {line}")
            sys.stdout.flush()
    stream.close()


def stop_all(procs, timeout_s=5.0):
    """SIGTERM to each (rclpy's handler shuts a running node down cleanly; one still importing ends at once, with no
    traceback), SIGKILL to any still there after ``timeout_s``."""
    for _, p in procs:
        if p.poll() is None:
            os.kill(p.pid, signal.SIGTERM)
    end = time.monotonic() + timeout_s
    for _, p in procs:
        try:
            p.wait(timeout=max(0.1, end - time.monotonic()))
        except subprocess.TimeoutExpired:
            os.kill(p.pid, signal.SIGKILL)
            p.wait()


class Fleet:
    """The vehicles bringup runs processes for, by the sim's entity name: their processes and MAVLink system ids;
    ``follow`` starts a spawned vehicle's and stops a deleted one's."""

    def __init__(self, args, procs, follow_limit: int):
        self.args, self.procs = args, procs
        self.follow_limit = follow_limit
        self.followed = 0
        self.unfollowed = set()
        if args.vehicles == 1:
            self.sim_namespace = args.namespace
            self.sim_node = f"{args.namespace.rstrip('/')}/aerostat_sim"
            name = args.namespace.strip("/") or "aerostat_sim"
            self.vehicles = {name: [label for label, _ in procs if label != "aerostat_sim"]}
            self.system_ids = {name: 1}
        else:
            self.sim_namespace, self.sim_node = "/", "/aerostat_sim"
            names = [f"aerostat{k}" for k in range(1, args.vehicles + 1)]
            self.vehicles = {n: [label for label, _ in procs if label.endswith(f"[{n}]")] for n in names}
            self.system_ids = {n: k for k, n in enumerate(names, start=1)}
        self.initial = set(self.vehicles)          # the stack's own: not counted against the limit

    def follow(self, entities, start):
        """The sim's entities now ({name: (namespace, model)}, or None when it did not answer): a deleted vehicle's
        processes stopped, then a spawned one's started while fewer than ``follow_limit`` are (one beyond it is
        told once, and followed when a place frees)."""
        if entities is None:
            return
        for name in [n for n in self.vehicles if n not in entities]:
            self._stop(name)
        self.unfollowed &= set(entities)
        for name, (namespace, model) in entities.items():
            if name in self.vehicles:
                continue
            if self.followed >= self.follow_limit:
                if name not in self.unfollowed:
                    self.unfollowed.add(name)
                    print(f"[bringup] {name} spawned: not followed, {self.followed} spawned vehicles have their "
                          f"processes already (--follow-limit {self.follow_limit}: each takes about {FOLLOWED_MB} MB "
                          f"and {FOLLOWED_CORES:g} core); it flies in the sim without an estimator, controller or "
                          "bridge", flush=True)
                continue
            self.unfollowed.discard(name)
            self._start(name, namespace, model, start)

    def _start(self, name, namespace, model, start):
        from aerostat_ros.nodes.bringup_watch import model_parameters

        self.followed += 1
        k = max(self.system_ids.values(), default=0) + 1
        self.system_ids[name] = k
        params = model_parameters(model)
        if not params:
            print(f"[bringup] {name}: its model ({model or 'unknown'}) is not a preset or a file: its nodes take "
                  "the stack's", flush=True)
        print(f"[bringup] {name} spawned: starting its processes (MAVLink system {k})", flush=True)
        a = self.args
        self.vehicles[name] = [start(p)[0] for p in vehicle_plan(name, namespace, k, a.use_sim_time, params,
                                                                  a.view, a.allocator_in_sim, self.sim_node)]

    def _stop(self, name):
        if name not in self.initial:
            self.followed -= 1
        labels = set(self.vehicles.pop(name))
        self.system_ids.pop(name, None)
        mine = [(n, p) for n, p in self.procs if n in labels]
        self.procs[:] = [(n, p) for n, p in self.procs if n not in labels]
        print(f"[bringup] {name} deleted: stopping its processes", flush=True)
        stop_all(mine)
        for n, p in mine:
            print(f"[bringup] {n} (pid {p.pid}) stopped ({p.returncode})", flush=True)


def argument_mistake(args, cfg: Path) -> str:
    """What is wrong with bringup's arguments, with the fix, before anything starts ('' when nothing is)."""
    import math

    from aerostat_ros.model.params import PRESETS
    from aerostat_ros.stack import STACK

    if args.preset is not None and args.preset not in PRESETS:
        return f"--preset {args.preset!r} is no preset: use one of {', '.join(PRESETS)}"
    ns = args.namespace
    if not ns.startswith("/"):
        return f"--namespace {ns!r} is relative: give it from the root, --namespace /{ns}"
    if ns != "/" and not all(t and (t[0].isalpha() or t[0] == "_") and t.replace("_", "").isalnum()
                             for t in ns[1:].rstrip("/").split("/")):
        return (f"--namespace {ns!r} is no ROS namespace: tokens of letters, digits and _, not starting with a digit "
                "(for example /aerostat)")
    if not math.isfinite(args.duration) or args.duration < 0:
        return f"--duration {args.duration:g}: seconds to run, 0 (until Ctrl-C) or more"
    if not 1 <= args.vehicles <= 64:
        return f"--vehicles {args.vehicles}: 1 to 64"
    if args.follow_limit is not None and not 0 <= args.follow_limit <= 63:
        return f"--follow-limit {args.follow_limit}: spawned vehicles to follow, 0 to 63"
    if not math.isfinite(args.spacing) or not 0.0 <= args.spacing * (args.vehicles - 1) <= 1e6:
        return f"--spacing {args.spacing:g}: metres between the vehicles, 0 or more (the row within 1000 km)"
    if not cfg.is_dir():
        return f"--config-dir {cfg} is no folder: give the folder of the parameter files (the package's config/)"
    missing = [n.params_file for n in STACK if not (cfg / n.params_file).is_file()]
    if missing:
        return f"--config-dir {cfg} lacks {', '.join(missing)}: copy them from the package's config/ folder"
    return ""


def main(argv=None):
    ap = argparse.ArgumentParser(prog="aerostat-bringup", description=__doc__)
    ap.add_argument("--duration", type=float, default=0.0, help="stop after this many seconds (0: run until Ctrl-C)")
    ap.add_argument("--config-dir", type=Path, default=None, help="folder of the parameter files")
    ap.add_argument("--namespace", default=DEFAULT_NAMESPACE,
                    help=f"the nodes' namespace (default {DEFAULT_NAMESPACE})")
    ap.add_argument("--use-sim-time", action=argparse.BooleanOptionalAction, default=True,
                    help="every node but the sim on the sim's /clock (default on)")
    ap.add_argument("--preset", default=None, help="model preset for every node (default: the parameter files')")
    ap.add_argument("--view", action=argparse.BooleanOptionalAction, default=True,
                    help="the live view: Foxglove on 127.0.0.1:8765 and RViz markers (default on; --no-view)")
    ap.add_argument("--vehicles", type=int, default=1,
                    help="a fleet of N vehicles in one sim (aerostat1..N), an allocator and a bridge each")
    ap.add_argument("--spacing", type=float, default=FLEET_SPACING_M,
                    help=f"a fleet's vehicles start this far apart in m, in a row to the east (default "
                         f"{FLEET_SPACING_M:g})")
    ap.add_argument("--allocator-in-sim", action=argparse.BooleanOptionalAction, default=False,
                    help="host each vehicle's allocator in the sim's process (allocator_in_process: one hop less "
                         "from a controller's wrench to the physics)")
    ap.add_argument("--follow-spawns", action=argparse.BooleanOptionalAction, default=True,
                    help="start the processes of a vehicle spawned at run time (simulation_interfaces' "
                         "spawn_entity: allocator, estimator, MAVLink bridge as the next system id, controller, "
                         "viewer) and stop those of one deleted (default on)")
    ap.add_argument("--follow-limit", type=int, default=None,
                    help="follow at most this many spawned vehicles (default: what this machine's cores and free "
                         f"memory hold, {FOLLOWED_MB} MB and {FOLLOWED_CORES:g} core each); one beyond it flies in the "
                         "sim without processes of its own, and bringup says so")
    args = ap.parse_args(argv)
    cfg = args.config_dir or config_dir()
    mistake = argument_mistake(args, cfg)
    if mistake:
        print(f"aerostat-bringup: {mistake}", file=sys.stderr)
        return 2
    lock = threading.Lock()
    procs = []
    stopping = threading.Event()

    def on_signal(signum, frame):
        stopping.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)

    def start(planned):
        name = planned.label
        cmd = [sys.executable, "-u", "-m", planned.node.module, *ros_arguments(planned, cfg)]
        p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                             start_new_session=True, preexec_fn=_die_with_parent)
        procs.append((name, p))
        threading.Thread(target=_forward, args=(name, p.stdout, lock), daemon=True).start()
        print(f"[bringup] started {name} (pid {p.pid})", flush=True)
        return name, p

    planned_stack = plan(args.vehicles, args.namespace, args.use_sim_time, args.preset, args.view,
                         args.allocator_in_sim, args.spacing)
    for planned in planned_stack:
        start(planned)
    fleet = Fleet(args, procs, default_follow_limit() if args.follow_limit is None else args.follow_limit)
    from aerostat_ros.nodes.bringup_watch import EntityWatch

    watch = EntityWatch(fleet.sim_namespace)      # the sim's first answer says the stack is up; then it follows
    banner = ready_banner(planned_stack, cfg, share_path("docs") / "foxglove_layout.json")
    start_time = time.monotonic()
    next_watch = start_time
    code = 0
    while not stopping.is_set():
        dead = [(n, p) for n, p in procs if p.poll() is not None]
        if dead:
            for n, p in dead:
                print(f"[bringup] {n} (pid {p.pid}) exited with {p.returncode}; stopping the stack", flush=True)
            code = 1
            break
        if args.duration and time.monotonic() - start_time >= args.duration:
            break
        if time.monotonic() >= next_watch:
            next_watch = time.monotonic() + WATCH_PERIOD_S
            entities = watch.poll()
            if entities is not None and banner:
                with lock:
                    print("\n".join(f"[bringup] {line}" for line in banner.splitlines()), flush=True)
                banner = ""
            if args.follow_spawns:
                fleet.follow(entities, start)
        time.sleep(0.1)
    watch.close()
    stop_all(procs)
    for n, p in procs:
        print(f"[bringup] {n} (pid {p.pid}) stopped ({p.returncode})", flush=True)
    return code


if __name__ == "__main__":
    sys.exit(main())
