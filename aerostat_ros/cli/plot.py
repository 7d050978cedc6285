"""aerostat-plot: the paper-style panels of a recorded run (aerostat-record's MCAP), so a flight can be seen
without Foxglove: u, w, q and the nacelle's fore-aft swing; the four thrusts; the sling tension; the track on the
ground.  The FLU/ENU topics are turned back into the paper's FRD/NED quantities (aerostat_ros.frames).

  aerostat-plot RUN.mcap [--out DIR] [--namespace /aerostat]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from aerostat_ros import contract

PROG = "aerostat-plot"


class RunError(Exception):
    """A file that is not a readable recording; the message says what is wrong."""


def read_run(path: Path, namespace: str = contract.DEFAULT_NAMESPACE) -> dict:
    """{series name: (t, values)} from a recording: t is the log time (sim time), s."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    sim = contract.load("aerostat_sim")
    names = {key: contract.resolve(sim.topic(key).name, namespace)
             for key in ("odom", "thruster_state", "nacelle_joint_states", "sling_wrench")}
    wanted = set(names.values())
    rows = {key: [] for key in names}
    by_topic = {v: k for k, v in names.items()}
    try:
        with open(path, "rb") as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            for _schema, channel, message, decoded in reader.iter_decoded_messages(topics=sorted(wanted)):
                rows[by_topic[channel.topic]].append((message.log_time * 1e-9, decoded))
    except FileNotFoundError:
        raise RunError(f"{path}: no such file") from None
    except (McapError, EOFError, ValueError, KeyError, AssertionError, OSError) as exc:
        raise RunError(f"{path}: not a readable MCAP recording ({type(exc).__name__}: {exc})") from None
    except Exception as exc:  # noqa: BLE001 - a truncated or foreign file fails in many ways inside the reader
        raise RunError(f"{path}: not a readable MCAP recording ({type(exc).__name__}: {exc})") from None
    if not rows["odom"]:
        raise RunError(f"{path}: no odometry on {names['odom']} (recorded in another namespace? --namespace)")
    out = {}
    t = np.array([r[0] for r in rows["odom"]])
    lin = np.array([[m.twist.twist.linear.x, m.twist.twist.linear.y, m.twist.twist.linear.z] for _, m in rows["odom"]])
    ang = np.array([[m.twist.twist.angular.x, m.twist.twist.angular.y, m.twist.twist.angular.z]
                    for _, m in rows["odom"]])
    pos = np.array([[m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z] for _, m in rows["odom"]])
    out["u"], out["w"], out["q"] = (t, lin[:, 0]), (t, -lin[:, 2]), (t, -ang[:, 1])     # FLU -> FRD
    out["east"], out["north"] = (t, pos[:, 0]), (t, pos[:, 1])
    if rows["nacelle_joint_states"]:
        ts = np.array([r[0] for r in rows["nacelle_joint_states"]])
        out["swing_deg"] = (ts, np.degrees([m.position[0] for _, m in rows["nacelle_joint_states"]]))
    if rows["thruster_state"]:
        tt = np.array([r[0] for r in rows["thruster_state"]])
        out["thrust_n"] = (tt, np.array([list(m.effort) for _, m in rows["thruster_state"]]))
    if rows["sling_wrench"]:
        tw = np.array([r[0] for r in rows["sling_wrench"]])
        f = np.array([[m.wrench.force.x, m.wrench.force.y, m.wrench.force.z] for _, m in rows["sling_wrench"]])
        out["tension_n"] = (tw, np.linalg.norm(f, axis=1))
    return out


def plot(run: dict, out_dir: Path, title: str) -> list:
    from aerostat_ros.studies.output import DPI, PANEL_IN, finish, plt

    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    fig, axes = plt.subplots(4, 1, figsize=(PANEL_IN[0], 4 * PANEL_IN[1]), dpi=DPI, sharex=True)
    for ax, (key, label) in zip(axes, (("u", "u (m/s)"), ("w", "w (m/s)"), ("q", "q (rad/s)"),
                                       ("swing_deg", "swing g1 (deg)"))):
        if key in run:
            ax.plot(*run[key], lw=1.0)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t (s, sim time)")
    paths.append(finish(fig, out_dir / "longitudinal.png", f"{title}: u, w, q and the nacelle's swing"))

    fig, axes = plt.subplots(2, 1, figsize=(PANEL_IN[0], 2 * PANEL_IN[1] + 0.6), dpi=DPI, sharex=True)
    if "thrust_n" in run:
        t, f = run["thrust_n"]
        for i in range(f.shape[1]):             # opposite thrusters often thrust alike: f3 and f4 dashed, thin
            wide = i < 2                        # and on top of f1 and f2, so that two equal lines both show
            axes[0].plot(t, f[:, i], "-" if wide else "--", lw=2.4 if wide else 1.0, zorder=2 if wide else 3,
                         label=f"f{i + 1}")
        axes[0].legend(fontsize=7)
    axes[0].set_ylabel("thrust (N)")
    if "tension_n" in run:
        axes[1].plot(*run["tension_n"], lw=1.0)
    axes[1].set_ylabel("sling tension (N)")
    axes[1].set_xlabel("t (s, sim time)")
    for ax in axes:
        ax.grid(alpha=0.3)
    paths.append(finish(fig, out_dir / "thrust_tension.png", f"{title}: thrusts and tension"))

    fig, ax = plt.subplots(1, 1, figsize=(PANEL_IN[0], PANEL_IN[0]), dpi=DPI)
    ax.plot(run["east"][1], run["north"][1], lw=1.0)
    ax.plot(run["east"][1][:1], run["north"][1][:1], "o", color="C2", label="start")
    ax.plot(run["east"][1][-1:], run["north"][1][-1:], "s", color="C3", label="end")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    paths.append(finish(fig, out_dir / "track.png", f"{title}: track on the ground"))
    return paths


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", type=Path, help="the MCAP file aerostat-record wrote")
    ap.add_argument("--out", type=Path, default=None, help="folder for the PNGs (default: next to the file)")
    ap.add_argument("--namespace", default=contract.DEFAULT_NAMESPACE,
                    help="the vehicle's namespace (default /aerostat)")
    args = ap.parse_args(argv)
    try:
        run = read_run(args.run, args.namespace)
        out = args.out or args.run.with_suffix("")
        paths = plot(run, out, args.run.name)
    except RunError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    t = run["u"][0]
    span = f"{t[0]:.1f} .. {t[-1]:.1f} s" if len(t) else "empty"
    print(f"{args.run}: {len(t)} odometry samples, sim time {span} -> {', '.join(str(p) for p in paths)}")
    return 0 if all(math.isfinite(v) for v in (t[0], t[-1])) else 1


if __name__ == "__main__":
    sys.exit(main())
