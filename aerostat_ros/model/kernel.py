"""The fast kernel: the coupled double-body ODE of docs/model.md §11 and fixed-step RK4, compiled by numba.

Design (why it is fast): the code is scalar, allocates nothing per evaluation, and replaces the paper's 8x8
LU solve by an exact O(6) one.  An inextensible massless sling pulls along itself, F_S = T n with n = l/|l|
(§10.4).  Dotting the nacelle's equation of motion with l and using l . l_ddot = -|l_dot|^2 (the
constraint differentiated twice) gives the tension as a linear function of the hull accelerations,

    T = T0 - mL (n . V_dot + k . w_dot),   k = r_S x n,   T0 = (mL/l) (l . A + |l_dot|^2),

so the hull equations become  (D + mL w w^T) a = b,  with D the diagonal of the rigid-body plus added mass
and inertia and w = [n; k]: a rank-one update of a diagonal matrix, solved by Sherman-Morrison.  The
nacelle's accelerations then follow from its own equation.  This is the same physics as the paper's 8x8
system (the tests check energy conservation and the paper's behaviours against it), only solved in closed form.

Everything here works in the model's frames (NED/FRD, see state.py).  Parameters arrive packed in a float
vector (layout below, filled by ``dynamics.pack``); the aerodynamic curves as spline coefficients
(``aero.spline_coefficients``).
"""

import math

import numpy as np
from numba import njit, prange

from .aero import ALPHA_MAX_RAD, ALPHA_MIN_RAD
from .state import (AUX_AERO_FX, AUX_AERO_FY, AUX_AERO_FZ, AUX_AERO_MX, AUX_AERO_MY, AUX_AERO_MZ, AUX_AIRSPEED,
                    AUX_INCIDENCE, AUX_LZ, AUX_SIZE, AUX_SLING_FX, AUX_SLING_FY, AUX_SLING_FZ, AUX_SLING_MX,
                    AUX_SLING_MY, AUX_SLING_MZ, AUX_TENSION, LX, LX_DOT, LY, LY_DOT, P, PHI, PSI, Q, R,
                    STATE_SIZE, TAU_L, TAU_M, TAU_N, TAU_X, TAU_Y, TAU_Z, THETA, U, V, W, X_N, Y_E, Z_D)

# --- packed parameter layout ----------------------------------------------------------------------------
# One list: each element's index is declared with where pack() (dynamics.py) takes it from, a function of the
# parameter set (AerostatParams).  The kernel reads prm[P_...]; the wind elements are set again every step.
PACKED_SOURCES = []


def _packed(source) -> int:
    """The next element of the packed vector, taken from ``source(params)``; its index."""
    PACKED_SOURCES.append(source)
    return len(PACKED_SOURCES) - 1


P_MB = _packed(lambda p: p.derived.main_body_mass_kg)        # main-body mass mB, kg
P_ML = _packed(lambda p: p.nacelle_mass_kg)                  # nacelle mass mL, kg
P_IXX = _packed(lambda p: p.derived.inertia_kgm2[0])         # main-body inertia, kg m^2
P_IYY = _packed(lambda p: p.derived.inertia_kgm2[1])
P_IZZ = _packed(lambda p: p.derived.inertia_kgm2[2])
P_M11 = _packed(lambda p: p.derived.m11_kg)                  # added masses (m22 = m11, m55 = m44, m66 = 0)
P_M33 = _packed(lambda p: p.derived.m33_kg)
P_M44 = _packed(lambda p: p.derived.m44_kgm2)
P_RHO = _packed(lambda p: p.derived.density_kgpm3)           # air density, kg/m^3
P_VOL = _packed(lambda p: p.derived.volume_m3)               # hull volume (moment reference), m^3
P_SREF = _packed(lambda p: p.derived.s_ref_m2)               # reference area Vol^(2/3), m^2
P_G = _packed(lambda p: p.gravity_mps2)                      # gravity, m/s^2
P_RSZ = _packed(lambda p: p.derived.suspension_point_m[2])   # suspension point r_S = (0, 0, c), m
P_L = _packed(lambda p: p.sling_length_m)                    # sling length l, m
P_SL = _packed(lambda p: p.derived.nacelle_area_m2)          # nacelle frontal area S_L, m^2
P_CDL = _packed(lambda p: p.nacelle_drag_coefficient)        # nacelle drag coefficient C_DL
P_KW0 = _packed(lambda p: p.k_omega0_nms_per_rad)            # damping K_w0, K_wv, K_w2, K_r0 (§6.4)
P_KWV = _packed(lambda p: p.k_omegav_nms2_per_radm)
P_KW2 = _packed(lambda p: p.derived.k_omega2_nms2_per_rad2)
P_KR0 = _packed(lambda p: p.k_r0_nms_per_rad)
# 1.0: Munk moment through the added-mass terms (Convention 1); 0.0: in CM (Convention 2)
P_MUNK = _packed(lambda p: 1.0 if p.munk_moment_in_added_mass else 0.0)
P_WIND_N = _packed(lambda p: p.wind_ned_mps[0])      # wind in E (NED) at the step's start, m/s (set every step
P_WIND_E = _packed(lambda p: p.wind_ned_mps[1])      # from the wind input, §19.5)
P_WIND_D = _packed(lambda p: p.wind_ned_mps[2])
P_MIN_T = _packed(lambda p: p.min_tension_n)                 # slack-cable threshold, N
P_MIN_LZ = _packed(lambda p: p.min_sling_lz_ratio)           # sling-horizontal threshold on lz/l
P_WIND_AN = _packed(lambda p: 0.0)                   # wind acceleration in E (NED) over the step, m/s^2 (§19.5)
P_WIND_AE = _packed(lambda p: 0.0)
P_WIND_AD = _packed(lambda p: 0.0)
P_ALT0 = _packed(lambda p: p.altitude_m)     # altitude of z_g = 0, m (the mean wind profile is looked up at
                                             # P_ALT0 - z_g)
P_SIZE = len(PACKED_SOURCES)

# --- status codes -----------------------------------------------------------------------------------------
OK = 0
FAULT_NONFINITE_STATE = 1
FAULT_NONFINITE_INPUT = 2
FAULT_SLACK_CABLE = 3
FAULT_SLING_HORIZONTAL = 4

_H_ALPHA = ALPHA_MAX_RAD - ALPHA_MIN_RAD


@njit(cache=True, inline="always")
def _spline(spl, k, alpha):
    n = spl.shape[1]
    s = (alpha - ALPHA_MIN_RAD) * (n / _H_ALPHA)
    i = int(s)
    if i < 0:
        i = 0
    elif i > n - 1:
        i = n - 1
    d = alpha - (ALPHA_MIN_RAD + i * (_H_ALPHA / n))
    return spl[k, i, 0] + d * (spl[k, i, 1] + d * (spl[k, i, 2] + d * spl[k, i, 3]))


# --- the pieces of one evaluation, each with its equation (docs/model.md) --------------------------------
# Small inline helpers in the manner of Fossen's gnc.py: scalars in, scalars out, nothing allocated.

@njit(cache=True, inline="always")
def euler_trig(phi, theta, psi):
    """(cos, sin) of each Euler angle, computed once per evaluation."""
    return math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)


@njit(cache=True, inline="always")
def rotation(cph, sph, cth, sth, cps, sps):
    """R = Rz(psi) Ry(theta) Rx(phi), body (FRD) to earth (NED), row by row (§4, Eq. (1))."""
    return (cps * cth, cps * sth * sph - sps * cph, cps * sth * cph + sps * sph,
            sps * cth, sps * sth * sph + cps * cph, sps * sth * cph - cps * sph,
            -sth, cth * sph, cth * cph)


@njit(cache=True, inline="always")
def euler_rates(cph, sph, cth, sth, p, q, r):
    """Theta_dot = T(Theta) omega (§4, Eq. (2)); singular at theta = +-90 deg."""
    tth = sth / cth
    return (p + sph * tth * q + cph * tth * r,
            cph * q - sph * r,
            (sph * q + cph * r) / cth)


@njit(cache=True, inline="always")
def earth_to_body(r00, r01, r02, r10, r11, r12, r20, r21, r22, vn, ve, vd):
    """R^T v: an earth-frame (NED) vector in the body frame (§5, Eq. (3))."""
    return (r00 * vn + r10 * ve + r20 * vd,
            r01 * vn + r11 * ve + r21 * vd,
            r02 * vn + r12 * ve + r22 * vd)


@njit(cache=True, inline="always")
def airspeed_and_incidence(ua, va, wa):
    """|V_a|, in-plane speed V_h, incidence alpha = atan2(w_a, V_h), and (cos, sin) of the flow azimuth
    beta_h (§2, §5, Eqs. (4), (7)); beta_h = 0 when there is no in-plane flow."""
    vh = math.sqrt(ua * ua + va * va)
    speed = math.sqrt(ua * ua + va * va + wa * wa)
    alpha = math.atan2(wa, vh) if speed > 0.0 else 0.0
    if vh > 0.0:
        return speed, alpha, ua / vh, va / vh
    return speed, alpha, 1.0, 0.0


@njit(cache=True, inline="always")
def hull_aero(spl, rho, s_ref, vol, speed, alpha, cb, sb):
    """Steady hull loads, axisymmetric form (§6.2, Eqs. (5)-(6)):
    F_A = Q S_ref [CX cos b, CX sin b, CZ],  M_A = Q Vol CM [-sin b, cos b, 0]; zero in still air."""
    if speed <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0
    qdyn = 0.5 * rho * speed * speed
    fs = qdyn * s_ref
    cx = _spline(spl, 0, alpha)
    fz = fs * _spline(spl, 1, alpha)
    ms = qdyn * vol * _spline(spl, 2, alpha)
    return fs * cx * cb, fs * cx * sb, fz, -ms * sb, ms * cb


@njit(cache=True, inline="always")
def rotational_damping(kw0, kwv, kw2, kr0, speed, p, q, r):
    """M_damp = -[k_w p + K_w2 p|p|, k_w q + K_w2 q|q|, K_r0 r], k_w = K_w0 + K_wv |V_a| (§6.4)."""
    kw = kw0 + kwv * speed
    return -(kw * p + kw2 * p * abs(p)), -(kw * q + kw2 * q * abs(q)), -kr0 * r


@njit(cache=True, inline="always")
def cross(ax, ay, az, bx, by, bz):
    """a x b."""
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@njit(cache=True, inline="always")
def sling_kinematics(sling, c, lx, ly, lxd, lyd):
    """lz = +sqrt(l^2 - lx^2 - ly^2), lz_dot = -(lx lx_dot + ly ly_dot)/lz, r_L = r_S + l (§10.1, Eq. (16))."""
    lz = math.sqrt(sling * sling - lx * lx - ly * ly)
    lzd = -(lx * lxd + ly * lyd) / lz
    return lz, lzd, lx, ly, c + lz


@njit(cache=True, inline="always")
def nacelle_free_acceleration(g, gx, gy, gz, kd_over_ml, vlx, vly, vlz, wvx, wvy, wvz,
                              p, q, r, rlx, rly, rlz, lxd, lyd, lzd):
    """A = (G_L + F_LA)/mL - w x V - w x (w x r_L) - 2 w x l_dot: the nacelle's acceleration terms that do
    not depend on the hull's accelerations (§10.4; Eqs. (18)-(21)); F_LA/mL = kd_over_ml v_La."""
    wrx, wry, wrz = cross(p, q, r, rlx, rly, rlz)
    wwx, wwy, wwz = cross(p, q, r, wrx, wry, wrz)
    wlx, wly, wlz = cross(p, q, r, lxd, lyd, lzd)
    return (g * gx + kd_over_ml * vlx - wvx - wwx - 2.0 * wlx,
            g * gy + kd_over_ml * vly - wvy - wwy - 2.0 * wly,
            g * gz + kd_over_ml * vlz - wvz - wwz - 2.0 * wlz)


@njit(cache=True, inline="always")
def solve_hull_accelerations(m_l, d0, d2, d3, d4, d5, fhx, fhy, fhz, mhx, mhy, mhz, t0, nx, ny, nz, kx, ky):
    """(D + mL w w^T) a = b with w = [n; k], b = [F_h + T0 n; M_h + T0 k], by Sherman-Morrison (§11):
    a = y - z (mL w.y)/(1 + mL w.z), y = D^-1 b, z = D^-1 w.  Returns (V_dot, omega_dot)."""
    y0, y1, y2 = (fhx + t0 * nx) / d0, (fhy + t0 * ny) / d0, (fhz + t0 * nz) / d2
    y3, y4, y5 = (mhx + t0 * kx) / d3, (mhy + t0 * ky) / d4, mhz / d5
    z0, z1, z2, z3, z4 = nx / d0, ny / d0, nz / d2, kx / d3, ky / d4
    wy = nx * y0 + ny * y1 + nz * y2 + kx * y3 + ky * y4
    wz = nx * z0 + ny * z1 + nz * z2 + kx * z3 + ky * z4
    s = m_l * wy / (1.0 + m_l * wz)
    return y0 - z0 * s, y1 - z1 * s, y2 - z2 * s, y3 - z3 * s, y4 - z4 * s, y5


@njit(cache=True)
def dynamics(x, tau, prm, spl, xd, aux, t_off=0.0):
    """x_dot = f(x, tau) into ``xd``, auxiliary outputs into ``aux``; returns a status code (§11).

    The wind is prm's wind plus t_off times its acceleration (t_off: time into the step, §19.5).
    On FAULT_SLING_HORIZONTAL ``xd`` is not valid; on FAULT_SLACK_CABLE it is (the caller decides).
    """
    u, v, w = x[U], x[V], x[W]
    p, q, r = x[P], x[Q], x[R]
    m_b, m_l = prm[P_MB], prm[P_ML]
    m11, m33, m44 = prm[P_M11], prm[P_M33], prm[P_M44]
    rho, g, c, sling = prm[P_RHO], prm[P_G], prm[P_RSZ], prm[P_L]

    # kinematics (§4): p_dot = R V, Theta_dot = T(Theta) omega
    cph, sph, cth, sth, cps, sps = euler_trig(x[PHI], x[THETA], x[PSI])
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation(cph, sph, cth, sth, cps, sps)
    xd[X_N] = r00 * u + r01 * v + r02 * w
    xd[Y_E] = r10 * u + r11 * v + r12 * w
    xd[Z_D] = r20 * u + r21 * v + r22 * w
    xd[PHI], xd[THETA], xd[PSI] = euler_rates(cph, sph, cth, sth, p, q, r)

    # gravity direction R^T e3 = (r20, r21, r22) and the wind in B (§5, §8)
    gx, gy, gz = r20, r21, r22
    awn, awe, awd = prm[P_WIND_AN], prm[P_WIND_AE], prm[P_WIND_AD]
    wbx, wby, wbz = earth_to_body(r00, r01, r02, r10, r11, r12, r20, r21, r22, prm[P_WIND_N] + t_off * awn,
                                  prm[P_WIND_E] + t_off * awe, prm[P_WIND_D] + t_off * awd)
    abx, aby, abz = earth_to_body(r00, r01, r02, r10, r11, r12, r20, r21, r22, awn, awe, awd)   # R^T a_w
    ua, va, wa = u - wbx, v - wby, w - wbz                                      # V_a = V - V_w^B
    speed, alpha, cb, sb = airspeed_and_incidence(ua, va, wa)

    # hull air loads (§6.2, §6.4)
    fax, fay, faz, max_, may = hull_aero(spl, rho, prm[P_SREF], prm[P_VOL], speed, alpha, cb, sb)
    dmx, dmy, dmz = rotational_damping(prm[P_KW0], prm[P_KWV], prm[P_KW2], prm[P_KR0], speed, p, q, r)
    max_, may, maz = max_ + dmx, may + dmy, dmz

    # hull forces (§11, §19.5): -mB w x V - w x (M11 V_a) - M11 (w x V_w^B) + (rho Vol + M11) R^T a_w
    #                          + F_A + F_GB + F_T
    wvx, wvy, wvz = cross(p, q, r, u, v, w)
    mvx, mvy, mvz = m11 * ua, m11 * va, m33 * wa                               # M11 V_a
    cmx, cmy, cmz = cross(p, q, r, mvx, mvy, mvz)
    cwx, cwy, cwz = cross(p, q, r, wbx, wby, wbz)
    fgb = (m_b - rho * prm[P_VOL]) * g                                          # Eq. (12)
    m_air = rho * prm[P_VOL]                                                    # displaced air (Froude-Krylov)
    fhx = -m_b * wvx - cmx - m11 * cwx + (m_air + m11) * abx + fax + fgb * gx + tau[TAU_X]
    fhy = -m_b * wvy - cmy - m11 * cwy + (m_air + m11) * aby + fay + fgb * gy + tau[TAU_Y]
    fhz = -m_b * wvz - cmz - m33 * cwz + (m_air + m33) * abz + faz + fgb * gz + tau[TAU_Z]
    # hull moments: -w x ((I + M22) w) - [Munk] V_a x (M11 V_a) + M_A + M_T  (§7.3)
    d3, d4, d5 = prm[P_IXX] + m44, prm[P_IYY] + m44, prm[P_IZZ]
    hwx, hwy, hwz = cross(p, q, r, d3 * p, d4 * q, d5 * r)
    vmx, vmy, vmz = cross(ua, va, wa, mvx, mvy, mvz)
    munk = prm[P_MUNK]
    mhx = -hwx - munk * vmx + max_ + tau[TAU_L]
    mhy = -hwy - munk * vmy + may + tau[TAU_M]
    mhz = -hwz - munk * vmz + maz + tau[TAU_N]

    # nacelle on the sling (§10)
    lx, ly, lxd, lyd = x[LX], x[LY], x[LX_DOT], x[LY_DOT]
    lz2 = sling * sling - lx * lx - ly * ly
    lz_min = prm[P_MIN_LZ] * sling
    if not (lz2 > lz_min * lz_min):
        aux[AUX_LZ] = math.sqrt(lz2) if lz2 > 0.0 else 0.0
        return FAULT_SLING_HORIZONTAL
    lz, lzd, rlx, rly, rlz = sling_kinematics(sling, c, lx, ly, lxd, lyd)
    wrx, wry, wrz = cross(p, q, r, rlx, rly, rlz)
    vlx = u + wrx + lxd - wbx                                 # v_L - V_w^B (Eqs. (17), (19))
    vly = v + wry + lyd - wby
    vlz = w + wrz + lzd - wbz
    kd_over_ml = -0.5 * rho * prm[P_SL] * prm[P_CDL] * math.sqrt(vlx * vlx + vly * vly + vlz * vlz) / m_l
    ax, ay, az = nacelle_free_acceleration(g, gx, gy, gz, kd_over_ml, vlx, vly, vlz, wvx, wvy, wvz,
                                           p, q, r, rlx, rly, rlz, lxd, lyd, lzd)
    nx, ny, nz = lx / sling, ly / sling, lz / sling           # n = l/|l|
    kx, ky = -c * ny, c * nx                                  # k = r_S x n (k_z = 0)
    t0 = m_l / sling * (lx * ax + ly * ay + lz * az + lxd * lxd + lyd * lyd + lzd * lzd)    # T0 (§10.4)

    udot, vdot, wdot, pdot, qdot, rdot = solve_hull_accelerations(
        m_l, m_b + m11, m_b + m33, d3, d4, d5, fhx, fhy, fhz, mhx, mhy, mhz, t0, nx, ny, nz, kx, ky)
    tension = t0 - m_l * (nx * udot + ny * vdot + nz * wdot + kx * pdot + ky * qdot)   # T (§10.4)

    # nacelle: l_ddot = A - T n / mL - V_dot - w_dot x r_L; the state keeps its x and y parts
    ox, oy, _ = cross(pdot, qdot, rdot, rlx, rly, rlz)
    xd[U], xd[V], xd[W] = udot, vdot, wdot
    xd[P], xd[Q], xd[R] = pdot, qdot, rdot
    xd[LX], xd[LY] = lxd, lyd
    xd[LX_DOT] = ax - tension * nx / m_l - udot - ox
    xd[LY_DOT] = ay - tension * ny / m_l - vdot - oy

    fsx, fsy, fsz = tension * nx, tension * ny, tension * nz  # F_S = T n, the sling's pull on the hull
    aux[AUX_TENSION] = tension
    aux[AUX_LZ] = lz
    aux[AUX_INCIDENCE] = alpha
    aux[AUX_AIRSPEED] = speed
    aux[AUX_AERO_FX], aux[AUX_AERO_FY], aux[AUX_AERO_FZ] = fax, fay, faz
    aux[AUX_AERO_MX], aux[AUX_AERO_MY], aux[AUX_AERO_MZ] = max_, may, maz
    aux[AUX_SLING_FX], aux[AUX_SLING_FY], aux[AUX_SLING_FZ] = fsx, fsy, fsz
    aux[AUX_SLING_MX], aux[AUX_SLING_MY], aux[AUX_SLING_MZ] = cross(0.0, 0.0, c, fsx, fsy, fsz)   # Eq. (23)
    if not (tension > prm[P_MIN_T]):
        return FAULT_SLACK_CABLE
    return OK


@njit(cache=True)
def _all_finite(a):
    for i in range(a.shape[0]):
        if not math.isfinite(a[i]):
            return False
    return True


@njit(cache=True)
def rk4_step(x, tau, prm, spl, dt, xout, aux, work):
    """One classical RK4 step of length dt with tau held; ``work`` is a (5, 16) scratch array.

    Returns a status code; on a fault ``xout`` is left untouched.  Every stage is checked for faults (the
    end state is checked by the next step's first stage); ``aux`` holds the outputs at the start state.
    """
    if not _all_finite(tau):
        return FAULT_NONFINITE_INPUT
    if not _all_finite(x):
        return FAULT_NONFINITE_STATE
    if not (math.isfinite(prm[P_WIND_N] + prm[P_WIND_E] + prm[P_WIND_D])
            and math.isfinite(prm[P_WIND_AN] + prm[P_WIND_AE] + prm[P_WIND_AD])):
        return FAULT_NONFINITE_INPUT
    k1, k2, k3, k4, tmp = work[0], work[1], work[2], work[3], work[4]
    st = dynamics(x, tau, prm, spl, k1, aux, 0.0)
    if st != OK:
        return st
    h2 = 0.5 * dt
    for i in range(STATE_SIZE):
        tmp[i] = x[i] + h2 * k1[i]
    st = dynamics(tmp, tau, prm, spl, k2, aux, h2)
    if st != OK:
        return st
    for i in range(STATE_SIZE):
        tmp[i] = x[i] + h2 * k2[i]
    st = dynamics(tmp, tau, prm, spl, k3, aux, h2)
    if st != OK:
        return st
    for i in range(STATE_SIZE):
        tmp[i] = x[i] + dt * k3[i]
    st = dynamics(tmp, tau, prm, spl, k4, aux, dt)
    if st != OK:
        return st
    h6 = dt / 6.0
    for i in range(STATE_SIZE):
        tmp[i] = x[i] + h6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])
    if not _all_finite(tmp):
        return FAULT_NONFINITE_STATE
    for i in range(STATE_SIZE):
        xout[i] = tmp[i]
    return OK


@njit(cache=True, inline="always")
def mean_wind(profile, altitude_m):
    """The mean wind (NED) at an altitude from profile rows (altitude_m, n, e, d): linear, held beyond the ends
    (§19.1)."""
    k = profile.shape[0]
    if k == 1 or altitude_m <= profile[0, 0]:
        return profile[0, 1], profile[0, 2], profile[0, 3]
    if altitude_m >= profile[k - 1, 0]:
        return profile[k - 1, 1], profile[k - 1, 2], profile[k - 1, 3]
    i = 0
    while profile[i + 1, 0] < altitude_m:
        i += 1
    f = (altitude_m - profile[i, 0]) / (profile[i + 1, 0] - profile[i, 0])
    return (profile[i, 1] + f * (profile[i + 1, 1] - profile[i, 1]),
            profile[i, 2] + f * (profile[i + 1, 2] - profile[i, 2]),
            profile[i, 3] + f * (profile[i + 1, 3] - profile[i, 3]))


@njit(cache=True)
def set_wind(prm, x, wind_series, k, profile, dt):
    """prm's wind for step k: the mean at the hull's altitude plus wind_series[k], accelerating to
    wind_series[k + 1] over the step (linear in time, §19.5); with k = the last row, no acceleration."""
    mn, me, md = mean_wind(profile, prm[P_ALT0] - x[Z_D])
    prm[P_WIND_N] = mn + wind_series[k, 0]
    prm[P_WIND_E] = me + wind_series[k, 1]
    prm[P_WIND_D] = md + wind_series[k, 2]
    if k + 1 < wind_series.shape[0]:
        prm[P_WIND_AN] = (wind_series[k + 1, 0] - wind_series[k, 0]) / dt
        prm[P_WIND_AE] = (wind_series[k + 1, 1] - wind_series[k, 1]) / dt
        prm[P_WIND_AD] = (wind_series[k + 1, 2] - wind_series[k, 2]) / dt
    else:
        prm[P_WIND_AN] = prm[P_WIND_AE] = prm[P_WIND_AD] = 0.0


@njit(cache=True)
def rk4_steps(x, tau, prm, spl, dt, n_steps, aux, wind_series, profile):
    """Advance ``x`` in place by n_steps RK4 steps with a constant tau; returns (status, steps done).

    The wind of step k comes from ``profile`` at the hull's altitude plus wind_series[k] (n_steps + 1 rows,
    §19.5); prm's wind entries are written as it goes and left at the wind of the final time.
    """
    work = np.empty((5, STATE_SIZE))
    for k in range(n_steps):
        set_wind(prm, x, wind_series, k, profile, dt)
        st = rk4_step(x, tau, prm, spl, dt, x, aux, work)
        if st != OK:
            return st, k
    set_wind(prm, x, wind_series, n_steps, profile, dt)
    return OK, n_steps


@njit(cache=True)
def rk4_trajectory(x, tau_steps, prm, spl, dt, stride, out_x, out_aux, aux, wind_series, profile):
    """Integrate ``x`` in place with tau_steps[k] held over step k, storing every ``stride``-th state and
    its outputs (row 0 = the initial state).  The wind as in rk4_steps (wind_series: len(tau_steps) + 1 rows;
    prm's wind entries are overwritten).  Returns (status, steps done); on a fault ``x`` is the last good
    state and ``aux`` holds the failing evaluation's outputs.
    """
    work = np.empty((5, STATE_SIZE))
    xd = np.empty(STATE_SIZE)
    set_wind(prm, x, wind_series, 0, profile, dt)
    st = evaluate(x, tau_steps[0], prm, spl, xd, aux)
    out_x[0] = x
    out_aux[0] = aux
    if st != OK:
        return st, 0
    row = 1
    for k in range(tau_steps.shape[0]):
        set_wind(prm, x, wind_series, k, profile, dt)
        st = rk4_step(x, tau_steps[k], prm, spl, dt, x, aux, work)
        if st != OK:
            return st, k
        if (k + 1) % stride == 0:
            set_wind(prm, x, wind_series, k + 1, profile, dt)
            st = dynamics(x, tau_steps[k], prm, spl, xd, aux, 0.0)
            out_x[row] = x
            out_aux[row] = aux
            row += 1
            if st != OK:
                return st, k + 1
    return OK, tau_steps.shape[0]


@njit(cache=True, parallel=True)
def rk4_batch(states, taus, prms, spl, dt, n_steps, status, steps_done):
    """Step many scenarios together (in parallel): states (n, 16) in place, taus (n, 6), prms (n, P_SIZE),
    each with the steady wind its prm holds.

    A scenario that faults stops where it was; ``status`` and ``steps_done`` say what happened to each.
    """
    n = states.shape[0]
    for j in prange(n):
        work = np.empty((5, STATE_SIZE))
        aux = np.empty(AUX_SIZE)
        x = states[j]
        st = OK
        k = 0
        while k < n_steps:
            st = rk4_step(x, taus[j], prms[j], spl, dt, x, aux, work)
            if st != OK:
                break
            k += 1
        status[j] = st
        steps_done[j] = k


@njit(cache=True)
def evaluate(x, tau, prm, spl, xd, aux):
    """Checked single evaluation (finite inputs), for the adaptive integrator and linear analysis."""
    if not _all_finite(tau):
        return FAULT_NONFINITE_INPUT
    if not _all_finite(x):
        return FAULT_NONFINITE_STATE
    return dynamics(x, tau, prm, spl, xd, aux)

