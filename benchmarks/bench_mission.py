"""Benchmark of missions end to end (a benchmark, not a test): the sim in controller lock-step as fast as the loop
runs, the allocator, the controller and the bridge; MAVSDK uploads and flies a 4-waypoint square of 40 m sides at
1.5 m/s; a raw pymavlink client records LOCAL_POSITION_NED.  Prints the upload time of 100 items (MAVSDK and a
raw pymavlink upload; goal < 1 s), the mission's completion in sim and wall time, the cross-track error p95 against
the square's legs (the controller's benchmark: bench_control.py), and the bridge's CPU while it flies.  Ends with
one JSON line."""

import asyncio
import json
import math
import threading
import time

from ros_bench_env import ROOT, cpu_seconds  # noqa: E402  (first: the environment and the test helpers)

import numpy as np  # noqa: E402
import pymap3d  # noqa: E402

from mavlink_helpers import GroundStation, free_udp_ports  # noqa: E402
from ros_helpers import NodeProcess  # noqa: E402

from aerostat_ros.control.scores import cross_track_m  # noqa: E402
from aerostat_ros.mavlink import mavlink2 as mav  # noqa: E402

HOME = (31.025, 121.433, 20_000.0)
SIDE_M = 40.0
SQUARE = [(0.0, SIDE_M), (SIDE_M, SIDE_M), (SIDE_M, 0.0), (0.0, 0.0)]     # (north, east), from home
MANY = 100


def raw_upload_s(gcs, count):
    """A pymavlink upload of `count` waypoints, MISSION_COUNT to MISSION_ACK (seconds), or None."""
    items = []
    for seq in range(count):
        lat, lon, _ = pymap3d.ned2geodetic(seq * 2.0, 0.0, 0.0, *HOME)
        items.append(mav.MAVLink_mission_item_int_message(1, 1, seq, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                                          mav.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, math.nan,
                                                          int(lat * 1e7), int(lon * 1e7), 0.0))
    gcs.drain()
    t0 = time.perf_counter()
    gcs.mav.mission_count_send(1, 1, count, mav.MAV_MISSION_TYPE_MISSION)
    while True:
        m = gcs.conn.recv_match(type=["MISSION_REQUEST_INT", "MISSION_ACK"], blocking=True, timeout=3.0)
        if m is None:
            return None
        if m.get_type() == "MISSION_ACK":
            return time.perf_counter() - t0 if m.type == mav.MAV_MISSION_ACCEPTED else None
        gcs.mav.send(items[m.seq])


async def fly_with_mavsdk(port, bridge_pid):
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.mission import MissionAsync, MissionItem, MissionPlan

    def item(n, e):
        lat, lon, _ = pymap3d.ned2geodetic(n, e, 0.0, *HOME)
        return MissionItem(latitude_deg=lat, longitude_deg=lon, relative_altitude_m=0.0, speed_m_s=1.5,
                           is_fly_through=True, acceptance_radius_m=3.0)

    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as sdk:
        await sdk.add_any_connection(f"udpin://127.0.0.1:{port}")
        system = await sdk.first_autopilot(timeout_s=30.0)
        mission, action = MissionAsync(system), ActionAsync(system)
        await mission.set_return_to_launch_after_mission(False)
        t0 = time.perf_counter()
        await mission.upload_mission(MissionPlan([item(2.0 * k, 0.0) for k in range(MANY)]))
        many_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        await mission.upload_mission(MissionPlan([item(n, e) for n, e in SQUARE]))
        square_s = time.perf_counter() - t0
        await action.arm()
        cpu0, wall0 = cpu_seconds(bridge_pid), time.monotonic()
        await mission.start_mission()
        while not await mission.is_mission_finished():
            if time.monotonic() - wall0 > 600:
                raise SystemExit("the mission did not finish in 600 s")
            await asyncio.sleep(0.2)
        wall_s = time.monotonic() - wall0
        cpu = (cpu_seconds(bridge_pid) - cpu0) / wall_s
        await action.hold()
        return many_s, square_s, wall_s, cpu


def main():
    raw, sdk = free_udp_ports(2)
    log_dir = ROOT / "log" / "bench_mission"
    log_dir.mkdir(parents=True, exist_ok=True)
    sim_time = ["-p", "use_sim_time:=true"]
    endpoints = f"['udpout:127.0.0.1:{raw}','udpout:127.0.0.1:{sdk}']"
    procs = [NodeProcess("aerostat_ros.nodes.sim_node", ["-p", "start_armed:=false", "-p", "controller_lockstep:=true",
                                                         "-p", "real_time_factor:=0.0", "-p",
                                                         "controller_timeout_s:=0.05"], log_dir / "sim.log"),
             NodeProcess("aerostat_ros.nodes.allocator_node", sim_time, log_dir / "allocator.log"),
             NodeProcess("aerostat_ros.nodes.controller_node", sim_time, log_dir / "controller.log"),
             NodeProcess("aerostat_ros.nodes.mavlink_bridge_node", sim_time + ["-p", f"endpoints:={endpoints}"],
                         log_dir / "bridge.log")]
    gcs = GroundStation(raw)
    track, stop = [], threading.Event()
    try:
        if gcs.wait_heartbeat(60) is None or gcs.wait("LOCAL_POSITION_NED", 60) is None:
            raise SystemExit("the stack did not come up: " + procs[3].output()[-2000:])
        raw_s = raw_upload_s(gcs, MANY)

        def listen():
            while not stop.is_set():
                m = gcs.conn.recv_match(type="LOCAL_POSITION_NED", blocking=True, timeout=0.2)
                if m is not None:
                    track.append((m.time_boot_ms / 1000.0, m.x, m.y))

        listener = threading.Thread(target=listen)
        listener.start()
        many_s, square_s, wall_s, cpu = asyncio.run(fly_with_mavsdk(sdk, procs[3].proc.pid))
        stop.set()
        listener.join()
    finally:
        stop.set()
        gcs.close()
        for p in reversed(procs):
            p.stop()
    t = np.array([s[0] for s in track])
    pts = np.array([s[1:] for s in track])
    moving = np.nonzero(np.linalg.norm(pts - pts[0], axis=1) > 0.5)[0]
    start = moving[0] if len(moving) else 0
    flown = pts[start:]
    xt = cross_track_m(flown, [(0.0, 0.0)] + SQUARE)
    sim_s = t[-1] - t[start]
    print(f"upload of {MANY} waypoints: MAVSDK {many_s:.2f} s, pymavlink "
          + (f"{raw_s:.2f} s" if raw_s is not None else "FAILED") + " (goal < 1 s)")
    print(f"upload of the 4-waypoint square (MAVSDK, with its speed items): {square_s:.2f} s")
    print(f"mission of a {SIDE_M:.0f} m square at 1.5 m/s: finished in {sim_s:.0f} s of sim time, {wall_s:.0f} s of "
          f"wall time (real-time factor {sim_s / wall_s:.1f})")
    print(f"cross-track error: p95 {np.percentile(xt, 95):.2f} m, max {xt.max():.2f} m (the controller's "
          f"benchmark: p95 <= 3 m)")
    print(f"bridge process: {100 * cpu:.0f} % of a core while the mission flies")
    print(json.dumps({"upload_100_mavsdk_s": round(many_s, 3),
                      "upload_100_pymavlink_s": None if raw_s is None else round(raw_s, 3),
                      "upload_square_s": round(square_s, 3), "mission_sim_s": round(float(sim_s), 1),
                      "mission_wall_s": round(wall_s, 1), "cross_track_p95_m": round(float(np.percentile(xt, 95)), 3),
                      "cross_track_max_m": round(float(xt.max()), 3), "bridge_cpu_fraction": round(cpu, 3),
                      "samples": len(flown)}))


if __name__ == "__main__":
    main()
