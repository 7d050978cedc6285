"""aerostat-plot: the paper-style panels of a recorded run (aerostat-record's MCAP), so a flight can be seen
without Foxglove: u, w, q and the nacelle's fore-aft swing; v, p, r and its sideways swing; the four thrusts with
their limit, the tilts and the sling tension; the track on the ground, with the estimate's and the position
setpoints.  The FLU/ENU topics are turned back into the paper's FRD/NED quantities (aerostat_ros.frames).

  aerostat-plot RUN.mcap [--out DIR] [--namespace /aerostat] [--thrust-max-n N]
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
    names["estimate"] = contract.resolve(contract.load("aerostat_estimator").topic("odom_estimate").name, namespace)
    names["setpoint"] = contract.resolve(contract.load("aerostat_controller").topic("position_setpoint").name,
                                         namespace)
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
    out["v"], out["p"], out["r"] = (t, -lin[:, 1]), (t, ang[:, 0]), (t, -ang[:, 2])
    out["east"], out["north"] = (t, pos[:, 0]), (t, pos[:, 1])
    stated = [(lt, m) for lt, m in rows["estimate"] if m.pose.covariance[0] >= 0.0]   # aligned: a state
    if stated:
        te = np.array([lt for lt, _ in stated])
        out["estimate_east"] = (te, np.array([m.pose.pose.position.x for _, m in stated]))
        out["estimate_north"] = (te, np.array([m.pose.pose.position.y for _, m in stated]))
    if rows["setpoint"]:
        out["setpoint_en"] = np.array([[m.pose.position.x, m.pose.position.y] for _, m in rows["setpoint"]])
    if rows["nacelle_joint_states"]:
        ts = np.array([r[0] for r in rows["nacelle_joint_states"]])
        swing = [list(m.position) for _, m in rows["nacelle_joint_states"]]
        out["swing_deg"] = (ts, np.degrees([a[0] for a in swing]))
        if all(len(a) > 1 for a in swing):
            out["swing_roll_deg"] = (ts, np.degrees([a[1] for a in swing]))
    if rows["thruster_state"]:
        tt = np.array([r[0] for r in rows["thruster_state"]])
        out["thrust_n"] = (tt, np.array([list(m.effort) for _, m in rows["thruster_state"]]))
        out["tilt_deg"] = (tt, np.degrees([list(m.position) for _, m in rows["thruster_state"]]))
    if rows["sling_wrench"]:
        tw = np.array([r[0] for r in rows["sling_wrench"]])
        f = np.array([[m.wrench.force.x, m.wrench.force.y, m.wrench.force.z] for _, m in rows["sling_wrench"]])
        out["tension_n"] = (tw, np.linalg.norm(f, axis=1))
    return out


def _channels(run: dict, out_path: Path, channels, title: str) -> Path:
    """One figure of time series stacked: each (run key, axis label); a channel not recorded is an empty axis."""
    from aerostat_ros.studies.output import DPI, PANEL_IN, finish, plt

    fig, axes = plt.subplots(len(channels), 1, figsize=(PANEL_IN[0], len(channels) * PANEL_IN[1]), dpi=DPI,
                             sharex=True)
    for ax, (key, label) in zip(axes, channels):
        if key in run:
            ax.plot(*run[key], lw=1.0)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t (s, sim time)")
    return finish(fig, out_path, title)


def _four(ax, t, values, symbol: str):
    """The four thrusters' series (labelled symbol + 1..4): opposite thrusters often act alike, so the third and
    fourth dashed, thin and on top of the first and second, so that two equal lines both show."""
    for i in range(values.shape[1]):
        wide = i < 2
        ax.plot(t, values[:, i], "-" if wide else "--", lw=2.4 if wide else 1.0, zorder=2 if wide else 3,
                label=f"{symbol}{i + 1}")
    ax.legend(fontsize=7, ncol=5)


def plot(run: dict, out_dir: Path, title: str, thrust_max_n: float | None = None) -> list:
    """The PNGs of a run (read_run's), in out_dir: longitudinal, lateral, thrusters and track."""
    from aerostat_ros.studies.output import DPI, PANEL_IN, finish, plt

    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [
        _channels(run, out_dir / "longitudinal.png", (("u", "u (m/s)"), ("w", "w (m/s)"), ("q", "q (rad/s)"),
                                                      ("swing_deg", "swing g1 (deg)")),
                  f"{title}: u, w, q and the nacelle's swing"),
        _channels(run, out_dir / "lateral.png", (("v", "v (m/s)"), ("p", "p (rad/s)"), ("r", "r (rad/s)"),
                                                 ("swing_roll_deg", "swing g2 (deg)")),
                  f"{title}: v, p, r and the nacelle's sideways swing")]

    fig, axes = plt.subplots(3, 1, figsize=(PANEL_IN[0], 3 * PANEL_IN[1] + 0.6), dpi=DPI, sharex=True)
    if "thrust_n" in run:
        _four(axes[0], *run["thrust_n"], "f")
    if "tilt_deg" in run:
        _four(axes[1], *run["tilt_deg"], "delta")
    if thrust_max_n is not None:
        axes[0].axhline(thrust_max_n, color="k", lw=0.8, ls=":", label="limit")
        axes[0].text(0.01, 0.97, f"limit {thrust_max_n:g} N", transform=axes[0].transAxes, va="top", fontsize=7)
    axes[0].set_ylabel("thrust f (N)")
    axes[1].set_ylabel("tilt delta (deg)")
    if "tension_n" in run:
        axes[2].plot(*run["tension_n"], lw=1.0)
    axes[2].set_ylabel("sling tension (N)")
    axes[2].set_xlabel("t (s, sim time)")
    for ax in axes:
        ax.grid(alpha=0.3)
    paths.append(finish(fig, out_dir / "thrust_tension.png", f"{title}: thrusts, tilts and tension"))

    fig, ax = plt.subplots(1, 1, figsize=(PANEL_IN[0], PANEL_IN[0]), dpi=DPI)
    ax.plot(run["east"][1], run["north"][1], lw=1.0, label="truth")
    if "estimate_east" in run:
        ax.plot(run["estimate_east"][1], run["estimate_north"][1], lw=0.8, ls="--", color="C1", label="estimate")
    if "setpoint_en" in run:
        ax.plot(run["setpoint_en"][:, 0], run["setpoint_en"][:, 1], "x", color="C4", ms=7, label="setpoint")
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
    ap.add_argument("--thrust-max-n", type=float, default=None,
                    help="the thrusters' limit to draw (default: the model's thrust_max_n default)")
    args = ap.parse_args(argv)
    if args.thrust_max_n is None:
        from aerostat_ros.model.params import AerostatParams

        args.thrust_max_n = AerostatParams().thrust_max_n
    if not (math.isfinite(args.thrust_max_n) and args.thrust_max_n > 0.0):
        print(f"{PROG}: error: --thrust-max-n must be a positive number, got {args.thrust_max_n!r}", file=sys.stderr)
        return 2
    try:
        run = read_run(args.run, args.namespace)
        out = args.out or args.run.with_suffix("")
        paths = plot(run, out, args.run.name, args.thrust_max_n)
    except RunError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    t = run["u"][0]
    span = f"{t[0]:.1f} .. {t[-1]:.1f} s" if len(t) else "empty"
    print(f"{args.run}: {len(t)} odometry samples, sim time {span} -> {', '.join(str(p) for p in paths)}")
    return 0 if all(math.isfinite(v) for v in (t[0], t[-1])) else 1


if __name__ == "__main__":
    sys.exit(main())
