"""Test-wide settings: ROS 2 traffic stays on this machine, in a domain of its own, logs in the work tree."""

import os
import random
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(random.Random(os.getpid()).randint(100, 200)))
os.environ.setdefault("ROS_LOG_DIR", str(ROOT / "log" / "ros"))
os.environ.setdefault("ROS_PYTHON_CHECK_FIELDS", "1")


import pytest  # noqa: E402

# the time-out of each tier, s (pytest-timeout): a hang fails with the test's name instead of stalling CI
TIMEOUT_S = {"unit": 60, "integration": 300, "slow": 600}
PROCESS_FIXTURES = {"ros", "start_node"}     # what only an integration test may use


def pytest_addoption(parser):
    parser.addoption("--cpu-hog", type=int, default=0, metavar="N",
                     help="run the tests beside N busy processes that the session starts and stops (a loaded "
                          "machine: make test-loaded); each also ends itself after --cpu-hog-max-s")
    parser.addoption("--cpu-hog-max-s", type=float, default=3600.0, metavar="S",
                     help="the longest a busy process of --cpu-hog runs (default 3600 s)")


HOG = "import time\nend = time.monotonic() + {max_s}\nwhile time.monotonic() < end:\n    pass\n"


def pytest_sessionstart(session):
    """The --cpu-hog processes, started before the first test; pytest_sessionfinish stops them by PID."""
    import subprocess
    import sys

    n, max_s = session.config.getoption("--cpu-hog"), session.config.getoption("--cpu-hog-max-s")
    session.config.cpu_hogs = [subprocess.Popen([sys.executable, "-c", HOG.format(max_s=max_s)],
                                                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL)
                               for _ in range(max(0, n))]


def pytest_sessionfinish(session):
    import signal

    for hog in getattr(session.config, "cpu_hogs", ()):
        if hog.poll() is None:
            os.kill(hog.pid, signal.SIGKILL)
        hog.wait(timeout=10)


def pytest_report_header(config):
    n = config.getoption("--cpu-hog")
    return f"beside {n} busy processes (--cpu-hog)" if n else None


def pytest_collection_modifyitems(config, items):
    """Every test is unit or integration: a test module that starts nodes or clients says so with
    ``pytestmark = pytest.mark.integration``; the rest are unit, and a unit test that asks for rclpy or a node
    process is a collection error.  Each tier gets its time-out unless the test sets its own."""
    for item in items:
        if item.get_closest_marker("integration") is None:
            wrong = PROCESS_FIXTURES & set(getattr(item, "fixturenames", ()))
            if wrong:
                raise pytest.UsageError(f"{item.nodeid} uses {sorted(wrong)} but is not marked integration")
            item.add_marker(pytest.mark.unit)
        if item.get_closest_marker("timeout") is None:
            tier = ("slow" if item.get_closest_marker("slow") else
                    "integration" if item.get_closest_marker("integration") else "unit")
            item.add_marker(pytest.mark.timeout(TIMEOUT_S[tier]))


@pytest.fixture
def start_node(tmp_path):
    """start_node(module, **ros_params) -> NodeProcess, logging to tmp_path; every one is stopped by PID after."""
    from ros_helpers import NodeProcess

    procs = []

    def start(module, **params):
        args = []
        for k, v in params.items():
            if isinstance(v, bool):
                v = str(v).lower()
            elif isinstance(v, (list, tuple)):
                v = "[" + ",".join(str(x).lower() if isinstance(x, bool) else f"'{x}'" if isinstance(x, str)
                                   else str(x) for x in v) + "]"
            args += ["-p", f"{k}:={v}"]
        proc = NodeProcess(module, args, tmp_path / f"{module.rsplit('.', 1)[-1]}{len(procs)}.log")
        procs.append(proc)
        return proc

    yield start
    for p in procs:
        p.stop()
        assert p.proc.returncode is not None


@pytest.fixture(scope="module")
def ros():
    """rclpy initialised for one test module."""
    import rclpy

    rclpy.init()
    yield
    rclpy.shutdown()
