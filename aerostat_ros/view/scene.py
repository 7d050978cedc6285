"""The vehicle as shapes, in its body frame (base_link, FLU), from the model's own geometry: the hull as the
oblate spheroid it is (2a across, 2c thick), the nacelle ball at its offset, the sling from the suspension point
to it, each thruster an arrow from its place on the equator along its thrust, scaled by the thrust; and in the
world frame (odom, ENU) the wind at the hull and the controller's target.  No ROS: the viewer node turns these
into Foxglove SceneUpdate entities and RViz markers."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aerostat_ros import frames
from aerostat_ros.model.params import AerostatParams
from aerostat_ros.model.thrusters import E_RADIAL, THRUSTER_COUNT, thrust_matrix

ARROW_M_PER_N = 0.05          # a thrust arrow is this long per newton (100 N: 5 m on a 15 m hull)
WIND_ARROW_M_PER_MPS = 2.0
COLORS = {"hull": (0.85, 0.85, 0.9, 0.6), "nacelle": (0.3, 0.3, 0.35, 1.0), "sling": (0.1, 0.1, 0.1, 1.0),
          "thrust": (0.95, 0.45, 0.1, 1.0), "wind": (0.2, 0.5, 0.95, 1.0), "target": (0.1, 0.8, 0.2, 0.8)}


@dataclass(frozen=True)
class Shape:
    """One primitive: ``kind`` ellipsoid (centre, size), sphere (centre, size), line (points), arrow (start, end)."""
    key: str
    kind: str
    frame: str                    # "body" or "world"
    points: tuple                 # ellipsoid/sphere: (centre,); line: the points; arrow: (start, end)
    size: tuple = (0.0, 0.0, 0.0)
    color: tuple = (1.0, 1.0, 1.0, 1.0)


def vehicle_shapes(params: AerostatParams, thrust_n, tilt_rad, nacelle_offset_flu_m, wind_enu_mps=None,
                   hull_position_enu_m=None, target_enu_m=None) -> list:
    d = params.derived
    a, c = params.hull_semi_axis_a_m, params.hull_semi_axis_c_m
    shapes = [Shape("hull", "ellipsoid", "body", ((0.0, 0.0, 0.0),), (2 * a, 2 * a, 2 * c), COLORS["hull"])]
    nacelle = tuple(float(v) for v in nacelle_offset_flu_m)
    dia = params.nacelle_diameter_m
    shapes.append(Shape("nacelle", "sphere", "body", (nacelle,), (dia, dia, dia), COLORS["nacelle"]))
    suspension = tuple(frames.frd_to_flu(d.suspension_point_m).tolist())
    shapes.append(Shape("sling", "line", "body", (suspension, nacelle), color=COLORS["sling"]))
    h = thrust_matrix(np.asarray(tilt_rad, dtype=float), d.thruster_arm_m)
    thrust = np.asarray(thrust_n, dtype=float)
    for i in range(THRUSTER_COUNT):
        start = frames.frd_to_flu(d.thruster_arm_m * E_RADIAL[i])
        end = start + frames.frd_to_flu(h[:3, i]) * thrust[i] * ARROW_M_PER_N
        shapes.append(Shape(f"thruster_{i + 1}", "arrow", "body", (tuple(start.tolist()), tuple(end.tolist())),
                            color=COLORS["thrust"]))
    if wind_enu_mps is not None and hull_position_enu_m is not None:
        p = np.asarray(hull_position_enu_m, dtype=float) + np.array([0.0, 0.0, c + 2.0])     # above the hull
        w = np.asarray(wind_enu_mps, dtype=float) * WIND_ARROW_M_PER_MPS
        shapes.append(Shape("wind", "arrow", "world", (tuple(p.tolist()), tuple((p + w).tolist())),
                            color=COLORS["wind"]))
    if target_enu_m is not None:
        shapes.append(Shape("target", "sphere", "world", (tuple(float(v) for v in target_enu_m),), (2.0, 2.0, 2.0),
                            COLORS["target"]))
    return shapes
