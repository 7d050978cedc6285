"""A picture of the scene the live view shows, rendered here with matplotlib (for README, and for users without
Foxglove): the same shapes (aerostat_ros.view.scene) in the body frame, drawn in 3-D.

  python -m aerostat_ros.view.render docs/figures/scene.png
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from aerostat_ros.model.params import preset
from aerostat_ros.view.scene import vehicle_shapes


def render(shapes, path: Path, title: str) -> Path:
    """The shapes drawn into a PNG file."""
    from aerostat_ros.studies.output import DPI, finish, plt

    fig = plt.figure(figsize=(7.0, 5.5), dpi=DPI)
    draw(fig.add_subplot(projection="3d"), shapes)
    return finish(fig, path, title)


def render_rgb(shapes, title: str, size_px: tuple = (480, 360)) -> np.ndarray:
    """The shapes drawn into an RGB array (height, width, 3) of uint8, off screen (the Gymnasium rgb_array)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    dpi = 80
    fig = Figure(figsize=(size_px[0] / dpi, size_px[1] / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    draw(fig.add_subplot(projection="3d"), shapes)
    fig.suptitle(title, fontsize=9)
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[:, :, :3].copy()


def draw(ax, shapes):
    """The shapes on a 3-D axis, in the body frame (x forward, y left, z up)."""
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 48), np.linspace(0, np.pi, 24))
    for s in shapes:
        if s.kind in ("ellipsoid", "sphere"):
            c, (sx, sy, sz) = np.asarray(s.points[0]), s.size
            ax.plot_surface(c[0] + sx / 2 * np.cos(u) * np.sin(v), c[1] + sy / 2 * np.sin(u) * np.sin(v),
                            c[2] + sz / 2 * np.cos(v), color=s.color[:3], alpha=s.color[3], linewidth=0)
        elif s.kind == "line":
            pts = np.asarray(s.points)
            ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], color=s.color[:3], lw=2)
        else:
            a, b = np.asarray(s.points[0]), np.asarray(s.points[1])
            ax.quiver(*a, *(b - a), color=s.color[:3], lw=2, arrow_length_ratio=0.25)
    ax.set_xlabel("x forward (m)")
    ax.set_ylabel("y left (m)")
    ax.set_zlabel("z up (m)")
    ax.set_box_aspect((1.0, 1.0, 0.6))
    ax.view_init(elev=18, azim=-60)


def main(argv=None) -> int:
    out = Path((argv or sys.argv[1:] or ["scene.png"])[0])
    out.parent.mkdir(parents=True, exist_ok=True)
    params = preset("demo_15m")
    # 40 N forward on the side thrusters, 10 N up on the others; the nacelle swung back a little; the wind in body
    # axes drawn at the hull (the body frame at the origin)
    shapes = vehicle_shapes(params, [10.0, 40.0, 10.0, 40.0], [0.0, -1.2, 0.0, 1.2], [-0.25, 0.0, -3.97],
                            [-1.5, 0.0, 0.0], [0.0, 0.0, 0.0])
    render(shapes, out, "demo_15m as the live view draws it (base_link, FLU)")
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
