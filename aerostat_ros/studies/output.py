"""CSV and PNG output of the studies (matplotlib, headless)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

DPI = 100
PANEL_IN = (6.0, 2.4)           # one panel, inches (600 x 240 px)
UNITS = {"u": "u (m/s)", "w": "w (m/s)", "q": "q (rad/s)", "lx": "lx (m)", "v": "v (m/s)", "p": "p (rad/s)",
         "r": "r (rad/s)", "ly": "ly (m)", "z": "z (m, down)", "tension": "tension (N)"}


def finish(fig, path: Path, title: str) -> Path:
    """Title, tight layout, write the PNG, close the figure."""
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def write_csv(path: Path, header, rows):
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)
    return path


def response_layout(case):
    """(rows, columns) of panels: channels down (two columns of them for the coupling case), groups across."""
    groups = list(dict.fromkeys(r.group for r in case.runs))
    if len(case.channels) > 4:
        return len(case.channels) // 2, 2 * len(groups)
    return len(case.channels), len(groups)


def response_figure(path: Path, case, results, title_suffix=""):
    rows, cols = response_layout(case)
    groups = list(dict.fromkeys(r.group for r in case.runs))
    fig, axes = plt.subplots(rows, cols, figsize=(PANEL_IN[0] * cols, PANEL_IN[1] * rows), dpi=DPI,
                             squeeze=False, sharex=True)
    per_group = len(case.channels) // (cols // len(groups))
    for gi, group in enumerate(groups):
        for ci, name in enumerate(case.channels):
            ax = axes[ci % per_group, gi * (cols // len(groups)) + ci // per_group]
            for run, data in results:
                if run.group != group or "fault" in data:
                    continue
                ax.plot(data["t"], data[name], lw=1.0, label=run.label)
            ax.set_ylabel(UNITS.get(name, name))
            ax.grid(alpha=0.3)
            if ci % per_group == 0:
                ax.set_title(group)
                ax.legend(fontsize=7, loc="best")
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    return finish(fig, path, case.title + title_suffix)


def _factor(points, field: str) -> float:
    """Where a time-domain check sits, as a multiple of the threshold (the study's margin: 0.85 and 1.15)."""
    ratios = [getattr(p, field) / p.max_thrust_n for p in points
              if math.isfinite(getattr(p, field)) and p.max_thrust_n > 0]
    return ratios[0] if ratios else math.nan


def envelope_figure(path: Path, points, title_suffix=""):
    fig, axes = plt.subplots(2, 1, figsize=(PANEL_IN[0], 2 * PANEL_IN[1] + 0.8), dpi=DPI, sharex=True)
    r = [p.mass_ratio for p in points]
    axes[0].plot(r, [p.max_thrust_n for p in points], "-", color="C0", label="largest stable X_T")
    below = [(p.mass_ratio, p.below_thrust_n) for p in points if p.below_decays]
    above = [(p.mass_ratio, p.above_thrust_n) for p in points if p.above_grows]
    below_x, above_x = (_factor(points, "below_thrust_n"), _factor(points, "above_thrust_n"))
    if below:
        axes[0].plot(*zip(*below), "o", ms=3, color="C2", label=f"time domain at {below_x:.2f} X_T,max: decays")
    if above:
        axes[0].plot(*zip(*above), "x", ms=4, color="C3", label=f"time domain at {above_x:.2f} X_T,max: grows")
    axes[0].set_ylabel("X_T,max (N)")
    axes[0].legend(fontsize=7)
    axes[1].plot(r, [p.max_speed_mps for p in points], "-", color="C1")
    axes[1].set_ylabel("u at X_T,max (m/s)")
    axes[1].set_xlabel("mass ratio mL / mB")
    for ax in axes:
        ax.grid(alpha=0.3)
    return finish(fig, path, "Open-loop stability envelope (Fig. 26)" + title_suffix)


def modes_figure(path: Path, rows, title_suffix=""):
    fig, axes = plt.subplots(1, 2, figsize=(2 * PANEL_IN[0], 2 * PANEL_IN[1]), dpi=DPI, squeeze=False)
    for ax, (sweep, label) in zip(axes[0], (("sling_length_m", "sling length l (m)"),
                                            ("nacelle_mass_kg", "nacelle mass mL (kg)"))):
        sub = [r for r in rows if r.sweep == sweep and r.plane == "longitudinal" and math.isfinite(r.period_s)]
        for name in sorted({r.mode for r in sub}):
            pts = sorted((r.value, r.period_s) for r in sub if r.mode == name)
            ax.plot(*zip(*pts), "o-", ms=3, label=name)
        ax.set_xlabel(label)
        ax.set_ylabel("period (s)")
        ax.set_yscale("log")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    return finish(fig, path, "Longitudinal modes at trim" + title_suffix)


def gust_figure(path: Path, axes_channels: dict, results, title_suffix=""):
    """One column per gust axis, its channels down, one line per amplitude; the gust itself on top."""
    names = list(axes_channels)
    n_rows = 1 + max(len(c) for c in axes_channels.values())
    fig, axes = plt.subplots(n_rows, len(names), figsize=(PANEL_IN[0] * len(names), PANEL_IN[1] * n_rows),
                             dpi=DPI, squeeze=False, sharex=True)
    for col, axis in enumerate(names):
        for run, data in results:
            if run.axis != axis or "fault" in data:
                continue
            label = f"{run.amplitude_mps:g} m/s"
            wind = (data["wind_n"] ** 2 + data["wind_e"] ** 2 + data["wind_d"] ** 2) ** 0.5
            axes[0, col].plot(data["t"], wind, lw=1.0, label=label)
            for row, name in enumerate(axes_channels[axis], start=1):
                axes[row, col].plot(data["t"], data[name], lw=1.0, label=label)
                axes[row, col].set_ylabel(UNITS.get(name, name))
        axes[0, col].set_title(axis)
        axes[0, col].set_ylabel("|gust| (m/s)")
        axes[0, col].legend(fontsize=7, loc="best")
        for ax in axes[:, col]:
            ax.grid(alpha=0.3)
        for ax in axes[1 + len(axes_channels[axis]):, col]:
            ax.set_visible(False)
        axes[len(axes_channels[axis]), col].set_xlabel("t (s)")
        axes[len(axes_channels[axis]), col].tick_params(labelbottom=True)
    return finish(fig, path, "Open-loop responses to a 1 - cosine gust" + title_suffix)


def turbulence_figure(path: Path, results, stats, title_suffix=""):
    """The spread over seeds of each statistic (a box per statistic, grouped by unit)."""
    good = [r for r in results if "fault" not in r]
    groups = (("deg", [s for s in stats if s.endswith("_deg")]), ("N", ["tension_range_n"]), ("m", ["drift_m"]))
    fig, axes = plt.subplots(1, 3, figsize=(2.2 * PANEL_IN[0], 2 * PANEL_IN[1]), dpi=DPI,
                             gridspec_kw={"width_ratios": [6, 1, 1]})
    for ax, (unit, names) in zip(axes, groups):
        ax.boxplot([[r[n] for r in good] for n in names], showfliers=True)
        ax.set_xticks(range(1, len(names) + 1), [n.rsplit("_", 1)[0] for n in names], rotation=30, fontsize=7)
        ax.set_ylabel(unit)
        ax.grid(alpha=0.3)
    return finish(fig, path, f"Motion in Dryden turbulence over {len(good)} seeds" + title_suffix)


def closed_loop_figure(path: Path, points, title_suffix=""):
    """Largest stable forward speed against the mass ratio, open loop (Fig. 26) and closed loop, with the
    reachable speed; below, the closed loop's least damping ratio over the speeds."""
    fig, axes = plt.subplots(2, 1, figsize=(PANEL_IN[0], 2 * PANEL_IN[1] + 0.8), dpi=DPI, sharex=True)
    r = [p.mass_ratio for p in points]
    # the closed loop is often stable up to the reachable speed: the reachable line, thin and marked, on top
    axes[0].plot(r, [p.closed_loop_max_speed_mps for p in points], "-", color="C2", lw=3.0, zorder=2,
                 label="closed loop")
    axes[0].plot(r, [p.open_loop_max_speed_mps for p in points], "-", color="C0", zorder=3, label="open loop (Fig. 26)")
    axes[0].plot(r, [p.reachable_speed_mps for p in points], "--", marker="x", ms=4, color="0.2", lw=1.0, zorder=4,
                 label="reachable (largest thrust)")
    axes[0].set_ylabel("largest stable speed (m/s)")
    axes[0].legend(fontsize=7)
    axes[1].plot(r, [p.least_damping for p in points], "-", color="C2")
    axes[1].set_ylabel("closed loop: least damping")
    axes[1].set_xlabel("mass ratio mL / mB")
    for ax in axes:
        ax.grid(alpha=0.3)
    return finish(fig, path, "Stability envelope, open and closed loop" + title_suffix)



def endurance_figure(path: Path, run, where: str) -> Path:
    """One endurance flight: the state of charge, the solar, thrust and hotel power, the sun's elevation and the
    distance from the station against time, the reserve and the first time it was reached marked."""
    import numpy as np

    t = run.column("t_h")
    panels = (("state of charge (%)", [("state_of_charge", 100.0)]),
              ("power (kW)", [("solar_w", 1e-3), ("thrusters_w", 1e-3), ("hotel_w", 1e-3)]),
              ("sun elevation (deg)", [("sun_elevation_deg", 1.0)]),
              ("distance from the station (m)", [("distance_m", 1.0)]))
    fig, axes = plt.subplots(len(panels), 1, figsize=(PANEL_IN[0] * 1.5, PANEL_IN[1] * len(panels)), sharex=True)
    for ax, (label, columns) in zip(axes, panels):
        for name, scale in columns:
            ax.plot(t, scale * run.column(name), label=name.replace("_w", "").replace("_", " "))
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        if len(columns) > 1:
            ax.legend(loc="upper right", fontsize="small")
    axes[0].axhline(100.0 * run.reserve_soc, color="grey", linestyle="--", linewidth=0.8, label="reserve")
    if math.isfinite(run.reserve_reached_h):
        for ax in axes:
            ax.axvline(run.reserve_reached_h, color="red", linewidth=0.8)
    axes[2].axhline(0.0, color="grey", linewidth=0.5)
    axes[-1].set_xlabel("time from the start (h)")
    axes[-1].set_ylim(bottom=0.0, top=max(1.0, float(np.max(run.column("distance_m")))) * 1.1)
    task = run.task
    return finish(fig, path, f"endurance at {where} from {task.date_utc[:16]}, wind {task.wind_speed_mps:g} m/s")


def endurance_sweep_figure(path: Path, runs, where: str) -> Path:
    """A sweep: for each date (a row) and wind speed (across), the lowest state of charge, each flight marked held
    (o) or lost (x), and red where the night's reserve was reached."""
    dates = list(dict.fromkeys(r.task.date_utc for r in runs))
    fig, ax = plt.subplots(figsize=(PANEL_IN[0] * 1.5, PANEL_IN[1] * 1.5))
    for i, date in enumerate(dates):
        rs = [r for r in runs if r.task.date_utc == date]
        winds = [r.task.wind_speed_mps for r in rs]
        lows = [100.0 * r.summary()["min_state_of_charge"] for r in rs]
        line, = ax.plot(winds, lows, label=date[:10])
        for r, w, low in zip(rs, winds, lows):
            reached = math.isfinite(r.reserve_reached_h)
            ax.plot(w, low, "o" if r.held else "x", color="red" if reached else line.get_color(), markersize=8)
    ax.axhline(100.0 * runs[0].reserve_soc, color="grey", linestyle="--", linewidth=0.8)
    ax.set_xlabel("mean wind (m/s)")
    ax.set_ylabel("lowest state of charge (%)")
    ax.grid(True, alpha=0.3)
    ax.legend(title="start", fontsize="small")
    return finish(fig, path, f"endurance sweep at {where}: o held, x lost, red: the reserve reached")
