"""colcon builds the package into a fresh workspace; the installed executable runs the way `ros2 run`
does (ament index lookup, then exec) with --params-file and a remap; its odometry arrives.  The launch file
compiles and names only executables that exist."""

import ast
import os
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest
import rclpy
from nav_msgs.msg import Odometry

from aerostat_ros.nodes.topics import seconds_of
from ros_helpers import ROOT, Probe

pytestmark = [pytest.mark.integration, pytest.mark.slow]

RUN_LIKE_ROS2 = """
import os, sys
from ament_index_python.packages import get_package_prefix
exe = os.path.join(get_package_prefix('aerostat_ros'), 'lib', 'aerostat_ros', sys.argv[1])
os.execv(exe, [exe] + sys.argv[2:])
"""


def _tracked_files():
    out = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT, capture_output=True,
                         text=True, check=True).stdout.split()
    return [f for f in out if (ROOT / f).is_file()]


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    if shutil.which("colcon", path=os.path.dirname(sys.executable)) is None:
        pytest.fail("colcon is not installed in the venv (requirements-dev.txt)")
    ws = tmp_path_factory.mktemp("ws")
    src = ws / "src" / "aerostat_ros"
    for f in _tracked_files():
        (src / f).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / f, src / f)
    env = dict(os.environ, AMENT_PREFIX_PATH=sys.prefix, PATH=os.path.dirname(sys.executable) + ":" +
               os.environ["PATH"])
    build = subprocess.run([os.path.join(os.path.dirname(sys.executable), "colcon"), "build", "--base-paths",
                            "src"], cwd=ws, env=env, capture_output=True, text=True, timeout=300)
    assert build.returncode == 0, build.stdout + build.stderr
    return ws


def test_colcon_installs_every_executable(workspace):
    lib = workspace / "install" / "aerostat_ros" / "lib" / "aerostat_ros"
    installed = {p.name for p in lib.iterdir()}
    assert {"aerostat_sim", "aerostat_allocator", "aerostat-bringup", "aerostat_baseline",
            "aerostat-study"} <= installed
    share = workspace / "install" / "aerostat_ros" / "share"
    assert (share / "ament_index" / "resource_index" / "packages" / "aerostat_ros").exists()
    assert (share / "aerostat_ros" / "msg_schemas" / "aerostat_sim.yaml").exists()
    assert (share / "aerostat_ros" / "config" / "aerostat_sim.yaml").exists()


def test_installed_executable_runs_like_ros2_run(workspace, tmp_path):
    params = tmp_path / "params.yaml"
    params.write_text("/**/aerostat_sim:\n  ros__parameters:\n    publish_rate_hz: 20.0\n")
    cmd = (f". install/setup.sh && exec {sys.executable} -c \"$RUN\" aerostat_sim "
           f"--ros-args --params-file {params} -r /aerostat/odom:=/colcon_test/odom")
    log = open(tmp_path / "sim.log", "w")
    proc = subprocess.Popen(["bash", "-c", cmd], cwd=workspace, env=dict(os.environ, RUN=RUN_LIKE_ROS2),
                            stdout=log, stderr=subprocess.STDOUT)
    rclpy.init()
    probe = Probe("colcon_probe")
    try:
        probe.listen(Odometry, "/colcon_test/odom")
        assert probe.wait_for(lambda: len(probe.messages["/colcon_test/odom"]) >= 10, 90), \
            (tmp_path / "sim.log").read_text()
        stamps = [seconds_of(m.header.stamp) for _, m in probe.messages["/colcon_test/odom"]]
        assert np.median(np.diff(stamps)) == pytest.approx(1 / 20.0, rel=1e-3)   # params file read: 20 Hz
    finally:
        probe.destroy()
        rclpy.shutdown()
        proc.terminate()         # bash exec'd into the node: this is the node's PID
        proc.wait(timeout=10)
        log.close()


def test_launch_file_compiles_and_names_existing_executables(workspace):
    """The launch file compiles and takes its nodes from the one stack definition, whose executables colcon
    installed and whose parameter files exist (launch_ros itself is not on PyPI, so it is not run here)."""
    from aerostat_ros.stack import STACK

    path = ROOT / "launch" / "aerostat.launch.py"
    text = path.read_text()
    compile(ast.parse(text, filename=str(path)), str(path), "exec")
    assert re.search(r"from aerostat_ros\.stack import [^\n]*\bplan\b", text) and "plan(" in text
    for arg in ("namespace", "use_sim_time", "preset", "vehicles", "spacing"):
        assert f'DeclareLaunchArgument("{arg}"' in text
    lib = workspace / "install" / "aerostat_ros" / "lib" / "aerostat_ros"
    assert all((lib / n.name).exists() for n in STACK)
    assert all((ROOT / "config" / n.params_file).exists() for n in STACK)