"""A study's runs as MCAP (the ROS 2 profile, no ROS): each run under its own namespace (/run_1, /run_2, ...), with
the topics the sim would publish for it (odometry, the nacelle's swing and offset, the sling and aero wrenches,
the wind), stamped with the run's sim time, so Foxglove, PlotJuggler and aerostat-plot show a study like a
flight (`aerostat-plot FILE.mcap --namespace /run_1`)."""

from __future__ import annotations

import math

import numpy as np

from aerostat_ros import contract, frames
from aerostat_ros.model.state import (AUX_AERO_FORCE, AUX_AERO_MOMENT, AUX_LZ, AUX_SLING_FORCE, AUX_SLING_MOMENT,
                                      EULER, LX, LX_DOT, LY, LY_DOT, POSITION, RATES, VELOCITY)

from .writer import Ros2McapWriter


def _stamp(t_s):
    sec = math.floor(t_s)
    return {"sec": int(sec), "nanosec": int(round((t_s - sec) * 1e9)) % 1_000_000_000}


def _vec(v):
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


def write_run(writer: Ros2McapWriter, namespace: str, params, t, states, aux, wind_ned=None):
    """One run's samples (t, states (n, 16), aux (n, 16), wind NED (n, 3) or None) under ``namespace``."""
    sim = contract.load("aerostat_sim")
    name = {k: contract.resolve(sim.topic(k).name, namespace) for k in
            ("odom", "nacelle_joint_states", "nacelle_offset", "sling_wrench", "aero_wrench", "wind")}
    c = params.derived.suspension_point_m[2]
    for i, ts in enumerate(t):
        x, a = states[i], aux[i]
        header = {"stamp": _stamp(float(ts)), "frame_id": "odom"}
        ns = int(round(float(ts) * 1e9))
        q = frames.attitude_enu_flu(*x[EULER])
        writer.write_dict(name["odom"], "nav_msgs/msg/Odometry", {
            "header": header, "child_frame_id": "base_link",
            "pose": {"pose": {"position": _vec(frames.ned_to_enu(x[POSITION])),
                              "orientation": {"w": float(q[0]), "x": float(q[1]), "y": float(q[2]), "z": float(q[3])}},
                     "covariance": [0.0] * 36},
            "twist": {"twist": {"linear": _vec(frames.frd_to_flu(x[VELOCITY])),
                                "angular": _vec(frames.frd_to_flu(x[RATES]))}, "covariance": [0.0] * 36}}, ns)
        body = {"stamp": _stamp(float(ts)), "frame_id": "base_link"}
        angles, rates = frames.nacelle_swing_angles(x[LX], x[LY], x[LX_DOT], x[LY_DOT], params.sling_length_m)
        writer.write_dict(name["nacelle_joint_states"], "sensor_msgs/msg/JointState", {
            "header": body, "name": list(sim.topic("nacelle_joint_states").joints), "position": list(angles),
            "velocity": list(rates), "effort": []}, ns)
        writer.write_dict(name["nacelle_offset"], "geometry_msgs/msg/Vector3Stamped", {
            "header": body, "vector": _vec(frames.frd_to_flu([x[LX], x[LY], c + a[AUX_LZ]]))}, ns)
        for key, force, moment in (("sling_wrench", AUX_SLING_FORCE, AUX_SLING_MOMENT),
                                   ("aero_wrench", AUX_AERO_FORCE, AUX_AERO_MOMENT)):
            writer.write_dict(name[key], "geometry_msgs/msg/WrenchStamped", {
                "header": body, "wrench": {"force": _vec(frames.frd_to_flu(a[force])),
                                           "torque": _vec(frames.frd_to_flu(a[moment]))}}, ns)
        if wind_ned is not None:
            writer.write_dict(name["wind"], "geometry_msgs/msg/Vector3Stamped", {
                "header": header, "vector": _vec(frames.ned_to_enu(np.asarray(wind_ned[i])))}, ns)
