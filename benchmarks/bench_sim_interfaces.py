"""Benchmark of the standard simulator interface (simulation_interfaces) on aerostat_sim (a benchmark, not a test):
the round trip of StepSimulation of 1 and of 1000 physics steps (200 Hz physics, 50 Hz outputs) from a client in
another process, median and p95 over REPEATS calls; the SimulateSteps action's steps per wall second; and the time
from a SpawnEntity call to the new vehicle's first odometry at the client, median over SPAWNS spawns (each
deleted after; the client subscribes before it spawns, so discovery is in the figure).  Ends with one JSON line."""

import json
import statistics
import time

from ros_bench_env import ROOT  # noqa: E402,F401  (first: the environment and the test helpers)

import rclpy  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.action import ActionClient  # noqa: E402
from simulation_interfaces.action import SimulateSteps  # noqa: E402
from simulation_interfaces.msg import SimulationState  # noqa: E402
from simulation_interfaces.srv import DeleteEntity, SetSimulationState, SpawnEntity, StepSimulation  # noqa: E402

from ros_helpers import NodeProcess, Probe  # noqa: E402

REPEATS = {1: 200, 1000: 30}
SPAWNS = 10
NS = "/aerostat"


def percentile(values, q):
    values = sorted(values)
    return values[min(len(values) - 1, int(round(q * (len(values) - 1))))]


def timed_calls(probe, client, request, n):
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        future = client.call_async(request)
        while not future.done():
            rclpy.spin_once(probe.node, timeout_sec=0.01)
        out.append(time.perf_counter() - t0)
        assert future.result().result.result == 1, future.result().result.error_message
    return out


def main():
    import tempfile
    from pathlib import Path

    rclpy.init()
    logs = Path(tempfile.mkdtemp(prefix="bench_sim_interfaces_"))
    sim = NodeProcess("aerostat_ros.nodes.sim_node", ["-p", "command_timeout_s:=1000.0"], logs / "sim.log")
    probe = Probe("bench_sim_interfaces")
    try:
        state = probe.node.create_client(SetSimulationState, f"{NS}/set_simulation_state")
        assert state.wait_for_service(timeout_sec=60), sim.output()
        pause = SetSimulationState.Request(state=SimulationState(state=SimulationState.STATE_PAUSED))
        probe.call(SetSimulationState, f"{NS}/set_simulation_state", pause)
        step = probe.node.create_client(StepSimulation, f"{NS}/step_simulation")
        assert step.wait_for_service(timeout_sec=10)
        result = {}
        for n, repeats in REPEATS.items():
            timed_calls(probe, step, StepSimulation.Request(steps=n), 3)               # warm
            times = timed_calls(probe, step, StepSimulation.Request(steps=n), repeats)
            result[f"step_{n}_median_ms"] = 1e3 * statistics.median(times)
            result[f"step_{n}_p95_ms"] = 1e3 * percentile(times, 0.95)
            print(f"StepSimulation of {n:>4} step(s): median {result[f'step_{n}_median_ms']:7.2f} ms, "
                  f"p95 {result[f'step_{n}_p95_ms']:7.2f} ms over {repeats} calls "
                  f"({n / statistics.median(times):,.0f} steps/s)")

        action = ActionClient(probe.node, SimulateSteps, f"{NS}/simulate_steps")
        assert action.wait_for_server(timeout_sec=10)
        steps = 20_000
        t0 = time.perf_counter()
        sent = action.send_goal_async(SimulateSteps.Goal(steps=steps))
        probe.wait_for(sent.done, 10)
        done = sent.result().get_result_async()
        probe.wait_for(done.done, 300)
        wall = time.perf_counter() - t0
        assert done.result().result.result.result == 1
        result["action_steps_per_s"] = steps / wall
        print(f"SimulateSteps of {steps} steps: {wall:.2f} s, {steps / wall:,.0f} steps/s (feedback included)")

        play = SetSimulationState.Request(state=SimulationState(state=SimulationState.STATE_PLAYING))
        probe.call(SetSimulationState, f"{NS}/set_simulation_state", play)
        latencies = []
        for k in range(SPAWNS):
            name = f"bench{k}"
            probe.listen(Odometry, f"/{name}/odom")
            req = SpawnEntity.Request(name=name, uri="preset://demo_15m")
            req.initial_pose.pose.position.x = 50.0 * (k + 1)
            t0 = time.perf_counter()
            res = probe.call(SpawnEntity, f"{NS}/spawn_entity", req, timeout=60)
            assert res.result.result == 1, res.result.error_message
            assert probe.wait_for(lambda: probe.last(f"/{name}/odom") is not None, 30)
            latencies.append(time.perf_counter() - t0)
            probe.call(DeleteEntity, f"{NS}/delete_entity", DeleteEntity.Request(entity=name))
        result["spawn_to_first_odometry_median_ms"] = 1e3 * statistics.median(latencies)
        result["spawn_to_first_odometry_max_ms"] = 1e3 * max(latencies)
        print(f"SpawnEntity to the new vehicle's first odometry at the client (playing): median "
              f"{result['spawn_to_first_odometry_median_ms']:.0f} ms, "
              f"max {result['spawn_to_first_odometry_max_ms']:.0f} "
              f"ms over {SPAWNS} spawns")
        print(json.dumps({"bench_sim_interfaces": {k: round(v, 3) for k, v in result.items()}}))
    finally:
        probe.destroy()
        sim.stop()
        rclpy.shutdown()


if __name__ == "__main__":
    main()
