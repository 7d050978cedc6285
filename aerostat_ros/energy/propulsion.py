"""The thrusters' electrical power (docs/energy.md §5): actuator-disc momentum theory with the axial inflow, then
the propeller's, motor's and speed controller's efficiencies.  A disc of area A making thrust T in air of density
rho, the air coming into it at V along its axis, induces v_i with T = 2 rho A v_i (V + v_i) (Glauert's actuator
disc; Leishman, Principles of Helicopter Aerodynamics, 2nd ed. 2006, ch. 2, the rotor in axial climb):

    v_i = -V/2 + sqrt(V^2/4 + T / (2 rho A)),     P_ideal = T (V + v_i),

which at V = 0 is T^1.5 / sqrt(2 rho A).  The electrical power is P_ideal / (eta_prop eta_motor eta_ESC).  An
inflow from behind (V < 0, the disc pushing against air that overtakes it) is taken as V = 0: momentum theory
does not hold there (the vortex-ring state) and the still-air power is the nearer bound.

The tilt servos are not a load of their own: a servo holding a thruster draws some watts against the kilowatts the
propellers draw at station keeping, within the hotel load's figure."""

import math

import numpy as np
from numba import njit

from aerostat_ros.model.thrusters import E_TANGENTIAL

TANGENTIAL = np.ascontiguousarray(E_TANGENTIAL)     # each thruster's e_t, FRD (docs/model.md §9.1)


@njit(cache=True)
def induced_velocity_mps(thrust_n, density_kgpm3, disc_area_m2, inflow_mps):
    """v_i = -V/2 + sqrt(V^2/4 + T / (2 rho A)) (momentum theory; V < 0 taken as 0)."""
    v = max(inflow_mps, 0.0)
    return -0.5 * v + math.sqrt(0.25 * v * v + max(thrust_n, 0.0) / (2.0 * density_kgpm3 * disc_area_m2))


@njit(cache=True)
def ideal_power_w(thrust_n, density_kgpm3, disc_area_m2, inflow_mps):
    """P = T (V + v_i), the power momentum theory says the disc gives the air."""
    if thrust_n <= 0.0:
        return 0.0
    v = max(inflow_mps, 0.0)
    return thrust_n * (v + induced_velocity_mps(thrust_n, density_kgpm3, disc_area_m2, v))


@njit(cache=True)
def electrical_power_w(thrust_n, density_kgpm3, disc_area_m2, inflow_mps, chain_efficiency):
    """P_ideal / (eta_prop eta_motor eta_ESC): the power one thruster draws from the bus."""
    return ideal_power_w(thrust_n, density_kgpm3, disc_area_m2, inflow_mps) / chain_efficiency


@njit(cache=True)
def thrusters_power_w(thrust_n, inflow_mps, scale, density_kgpm3, disc_area_m2, chain_efficiency):
    """The four thrusters' electrical power with every thrust times ``scale``."""
    total = 0.0
    for i in range(thrust_n.shape[0]):
        total += electrical_power_w(scale * thrust_n[i], density_kgpm3, disc_area_m2, inflow_mps[i],
                                    chain_efficiency)
    return total


@njit(cache=True)
def thrust_scale_for_power(thrust_n, inflow_mps, available_w, density_kgpm3, disc_area_m2, chain_efficiency):
    """The largest k in [0, 1] with the thrusters' power at k T within ``available_w`` (power rises with thrust,
    so bisection: 40 halvings, k to 1e-12)."""
    if thrusters_power_w(thrust_n, inflow_mps, 1.0, density_kgpm3, disc_area_m2, chain_efficiency) <= available_w:
        return 1.0
    if available_w <= 0.0:
        return 0.0
    low, high = 0.0, 1.0
    for _ in range(40):
        mid = 0.5 * (low + high)
        if thrusters_power_w(thrust_n, inflow_mps, mid, density_kgpm3, disc_area_m2, chain_efficiency) <= available_w:
            low = mid
        else:
            high = mid
    return low


def axial_inflow_mps(tilt_rad, airspeed_frd_mps) -> np.ndarray:
    """Each disc's axial inflow: the hull's velocity through the air along the thrust's direction, -cos(delta) e_z
    + sin(delta) e_t (the columns of the thrust matrix, docs/model.md §9.1; a thruster pushing into a headwind of
    V sees V coming in), one per thruster; the hull's rotation is left out."""
    out = np.empty(len(TANGENTIAL))
    axial_inflow_into(np.ascontiguousarray(tilt_rad, dtype=float), np.ascontiguousarray(airspeed_frd_mps, dtype=float),
                      out)
    return out



@njit(cache=True)
def axial_inflow_into(tilt_rad, airspeed_frd_mps, out):
    """``axial_inflow_mps`` into ``out``: (-cos(delta) e_z + sin(delta) e_t) . v_air for each thruster."""
    for i in range(out.shape[0]):
        c, s = math.cos(tilt_rad[i]), math.sin(tilt_rad[i])
        out[i] = (-c * airspeed_frd_mps[2] + s * (TANGENTIAL[i, 0] * airspeed_frd_mps[0]
                                                   + TANGENTIAL[i, 1] * airspeed_frd_mps[1]
                                                   + TANGENTIAL[i, 2] * airspeed_frd_mps[2]))


