"""The solar array on the saucer's curved upper surface (docs/energy.md §3): the hull's oblate spheroid (x^2 + y^2)
/ a^2 + z^2 / c^2 = 1 cut into patches, each with its area and its own outward normal in the body frame (FRD),
the cells on the share of the upper surface nearest its crown, and the power they give for a sun direction.

Each patch takes the direct beam on its own normal, max(0, n.s) I_dir: on a convex hull no patch shades another,
so a patch facing away from the sun (the lower surface, the far side of the rim) is in the hull's own shade and
nothing else is.  The diffuse sky and the albedo come on the patch's view of the sky, (1 + n.u) / 2, and of the
Earth, (1 - n.u) / 2 (u up; Liu & Jordan's isotropic sky).  The cells turn a share eta [1 + gamma (T_cell - 25 C)]
of it into power (PVWatts, Dobos 2014), T_cell by Ross's model, T_air + (NOCT - 20) / 800 G (pvlib.temperature
.ross), and the tracker passes eta_MPPT of that."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

RINGS = 48             # patches from the crown to the equator: the integral over the surface within 0.1 %
SECTORS = 96           # and around it
REFERENCE_CELL_C = 25.0          # STC: the cell efficiency's temperature
ROSS_REFERENCE_W_M2 = 800.0      # the irradiance and air temperature of NOCT's definition
ROSS_REFERENCE_AIR_C = 20.0


RESPONSE_NODES = 1025           # the direct beam's response, tabulated over the sun's height above the hull's plane
RESPONSE_AZIMUTHS = 4           # and averaged over this many azimuths within a sector


@dataclass(frozen=True)
class HullArray:
    """The covered patches of the hull: their areas (m^2) and outward unit normals (FRD), their total area, the
    area-weighted sum of the normals, and the direct beam's response (``direct_response``): sum A_i max(0, n_i.s)
    for a sun at height c = -s_z above the hull's plane (body frame), at RESPONSE_NODES values of c from -1 to 1.
    The patches are rings about the hull's axis, so that sum depends on c alone (to the sectors' 1e-4)."""
    area_m2: np.ndarray
    normal_frd: np.ndarray
    normal_sum_frd: np.ndarray
    direct_response: np.ndarray

    @property
    def total_area_m2(self) -> float:
        return float(self.area_m2.sum())


def _hull_array(area_m2, normal_frd, sectors: int) -> HullArray:
    """The patches with their normals' sum and the direct beam's response table."""
    c = np.linspace(-1.0, 1.0, RESPONSE_NODES)
    horizontal = np.sqrt(np.maximum(1.0 - c * c, 0.0))
    response = np.zeros(RESPONSE_NODES)
    for k in range(RESPONSE_AZIMUTHS):
        phi = (k + 0.5) / RESPONSE_AZIMUTHS * 2.0 * math.pi / sectors
        sun = np.stack([horizontal * math.cos(phi), horizontal * math.sin(phi), -c])          # (3, nodes)
        response += area_m2 @ np.maximum(normal_frd @ sun, 0.0)
    return HullArray(area_m2, normal_frd, np.ascontiguousarray(area_m2 @ normal_frd if len(area_m2) else np.zeros(3)),
                     response / RESPONSE_AZIMUTHS)


def _ring_area(a, c, beta0, beta1):
    """The area of the spheroid's band between parametric latitudes beta0 < beta1 (numerically, fine steps)."""
    b = np.linspace(beta0, beta1, 65)
    integrand = a * np.cos(b) * np.sqrt(c * c * np.cos(b) ** 2 + a * a * np.sin(b) ** 2) * 2.0 * math.pi
    return float(np.sum((integrand[1:] + integrand[:-1]) * 0.5 * np.diff(b)))


def hull_array(a_m: float, c_m: float, coverage: float, rings: int = RINGS, sectors: int = SECTORS) -> HullArray:
    """The patches of the upper surface of the spheroid of semi-axes a (equatorial) and c (polar), the share
    ``coverage`` of its area covered from the crown outward (the last ring covered in part, by area).

    A point at parametric latitude beta and azimuth lam is (a cos b cos l, a cos b sin l, -c sin b) in FRD (up is
    -z); its outward normal is along (cos b cos l / a, cos b sin l / a, -sin b / c), and its area element
    a cos b sqrt(c^2 cos^2 b + a^2 sin^2 b) db dl."""
    if not (a_m > 0.0 and c_m > 0.0):
        raise ValueError(f"the hull's semi-axes must be > 0, got a = {a_m!r}, c = {c_m!r}")
    if not (0.0 <= coverage <= 1.0):
        raise ValueError(f"coverage must be within 0..1, got {coverage!r}")
    edges = np.linspace(math.pi / 2.0, 0.0, rings + 1)            # from the crown down to the equator
    bands = np.array([_ring_area(a_m, c_m, lo, hi) for hi, lo in zip(edges[:-1], edges[1:])])
    wanted = coverage * bands.sum()
    covered = np.clip(wanted - np.concatenate([[0.0], np.cumsum(bands)[:-1]]), 0.0, bands)
    lam = (np.arange(sectors) + 0.5) * 2.0 * math.pi / sectors
    areas, normals = [], []
    for k in range(rings):
        if covered[k] <= 0.0:
            break
        beta = 0.5 * (edges[k] + edges[k + 1])
        n = np.stack([np.cos(beta) * np.cos(lam) / a_m, np.cos(beta) * np.sin(lam) / a_m,
                      np.full(sectors, -math.sin(beta) / c_m)], axis=1)
        normals.append(n / np.linalg.norm(n, axis=1)[:, None])
        areas.append(np.full(sectors, covered[k] / sectors))
    if not areas:
        return _hull_array(np.zeros(0), np.zeros((0, 3)), sectors)
    return _hull_array(np.concatenate(areas), np.ascontiguousarray(np.concatenate(normals)), sectors)


@njit(cache=True)
def plane_of_array_w(area_m2, normal_frd, sun_frd, up_frd, direct_w_m2, diffuse, albedo):
    """The sunlight on the covered patches, W: sum A_i [I_dir max(0, n_i.s) + I_diff (1 + n_i.u) / 2 +
    I_alb (1 - n_i.u) / 2], s the sun and u the up direction, both unit vectors in the body frame."""
    total = 0.0
    for i in range(area_m2.shape[0]):
        n = normal_frd[i]
        cos_sun = n[0] * sun_frd[0] + n[1] * sun_frd[1] + n[2] * sun_frd[2]
        cos_up = n[0] * up_frd[0] + n[1] * up_frd[1] + n[2] * up_frd[2]
        total += area_m2[i] * (direct_w_m2 * max(cos_sun, 0.0) + 0.5 * diffuse * (1.0 + cos_up)
                               + 0.5 * albedo * (1.0 - cos_up))
    return total


@njit(cache=True)
def array_incident_w(direct_response, area_m2, normal_sum_frd, sun_frd, up_frd, direct_w_m2, diffuse, albedo):
    """``plane_of_array_w`` from the array's tables (HullArray): the direct beam's response at the sun's height
    above the hull's plane (linear between nodes), and the sky's and the Earth's views exactly, sum A_i (1 +- n_i.u)
    / 2 = (A +- N.u) / 2 with N the normals' area-weighted sum."""
    n = direct_response.shape[0]
    s = (min(max(-sun_frd[2], -1.0), 1.0) + 1.0) * 0.5 * (n - 1)
    i = min(int(s), n - 2)
    f = s - i
    beam = direct_response[i] + f * (direct_response[i + 1] - direct_response[i])
    nu = normal_sum_frd[0] * up_frd[0] + normal_sum_frd[1] * up_frd[1] + normal_sum_frd[2] * up_frd[2]
    return direct_w_m2 * beam + 0.5 * diffuse * (area_m2 + nu) + 0.5 * albedo * (area_m2 - nu)


@njit(cache=True)
def cell_temperature_c(air_temperature_c, irradiance_w_m2, noct_c):
    """Ross's model (pvlib.temperature.ross): T_cell = T_air + (NOCT - 20) / 800 G."""
    return air_temperature_c + (noct_c - ROSS_REFERENCE_AIR_C) / ROSS_REFERENCE_W_M2 * irradiance_w_m2


@njit(cache=True)
def array_power_w(incident_w, area_m2, efficiency, gamma_per_k, cell_c, mppt_efficiency):
    """The power out of the tracker: eta_MPPT eta [1 + gamma (T_cell - 25)] P_incident (PVWatts), never < 0; the
    array's area sets the mean irradiance the cell temperature takes."""
    if incident_w <= 0.0 or area_m2 <= 0.0:
        return 0.0
    factor = 1.0 + gamma_per_k * (cell_c - REFERENCE_CELL_C)
    return max(mppt_efficiency * efficiency * factor * incident_w, 0.0)
