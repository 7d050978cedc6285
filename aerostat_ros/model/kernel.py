"""The fast kernel: the coupled double-body ODE of model_spec.md §11 and fixed-step RK4, compiled by numba.

Design (why it is fast): the code is scalar, allocates nothing per evaluation, and replaces the spec's 8x8
LU solve by an exact O(6) one.  An inextensible massless sling pulls along itself, F_S = T n with n = l/|l|
(spec §10.4).  Dotting the nacelle's equation of motion with l and using l . l_ddot = -|l_dot|^2 (the
constraint differentiated twice) gives the tension as a linear function of the hull accelerations,

    T = T0 - mL (n . V_dot + k . w_dot),   k = r_S x n,   T0 = (mL/l) (l . A + |l_dot|^2),

so the hull equations become  (D + mL w w^T) a = b,  with D the diagonal of the rigid-body plus added mass
and inertia and w = [n; k]: a rank-one update of a diagonal matrix, solved by Sherman-Morrison.  The
nacelle's accelerations then follow from its own equation.  This is the same physics as the spec's 8x8
system (the tests check energy conservation and the spec's checks against it), only solved in closed form.

Everything here works in the model's frames (NED/FRD, see state.py).  Parameters arrive packed in a float
vector (layout below, filled by ``dynamics.pack``); the aerodynamic curves as spline coefficients
(``aero.spline_coefficients``).
"""

import math

import numpy as np
from numba import njit, prange

from .aero import ALPHA_MAX_RAD, ALPHA_MIN_RAD
from .state import AUX_SIZE, LX, LX_DOT, LY, LY_DOT, P, PHI, PSI, Q, R, STATE_SIZE, THETA, U, V, W

# --- packed parameter layout ----------------------------------------------------------------------------
P_MB = 0          # main-body mass mB, kg
P_ML = 1          # nacelle mass mL, kg
P_IXX = 2         # main-body inertia, kg m^2
P_IYY = 3
P_IZZ = 4
P_M11 = 5         # added masses (m22 = m11, m55 = m44, m66 = 0)
P_M33 = 6
P_M44 = 7
P_RHO = 8         # air density, kg/m^3
P_VOL = 9         # hull volume (moment reference), m^3
P_SREF = 10       # reference area Vol^(2/3), m^2
P_G = 11          # gravity, m/s^2
P_RSZ = 12        # suspension point r_S = (0, 0, c), m
P_L = 13          # sling length l, m
P_SL = 14         # nacelle frontal area S_L, m^2
P_CDL = 15        # nacelle drag coefficient C_DL
P_KW0 = 16        # damping K_w0, K_wv, K_w2, K_r0 (spec §6.4)
P_KWV = 17
P_KW2 = 18
P_KR0 = 19
P_MUNK = 20       # 1.0: Munk moment through the added-mass terms (Convention 1); 0.0: in CM (Convention 2)
P_WIND_N = 21     # wind in E (NED), m/s
P_WIND_E = 22
P_WIND_D = 23
P_MIN_T = 24      # slack-cable threshold, N
P_MIN_LZ = 25     # sling-horizontal threshold on lz/l
P_SIZE = 26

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


@njit(cache=True)
def dynamics(x, tau, prm, spl, xd, aux):
    """x_dot = f(x, tau) into ``xd``, auxiliary outputs into ``aux``; returns a status code.

    On FAULT_SLING_HORIZONTAL ``xd`` is not valid; on FAULT_SLACK_CABLE it is (the caller decides).
    """
    phi, th, psi = x[PHI], x[THETA], x[PSI]
    u, v, w = x[U], x[V], x[W]
    p, q, r = x[P], x[Q], x[R]
    lx, ly, lxd, lyd = x[LX], x[LY], x[LX_DOT], x[LY_DOT]

    m_b, m_l = prm[P_MB], prm[P_ML]
    m11, m33, m44 = prm[P_M11], prm[P_M33], prm[P_M44]
    rho, g, c = prm[P_RHO], prm[P_G], prm[P_RSZ]
    sling = prm[P_L]

    # Kinematics (spec §4, paper Eqs. (1)-(2)): p_dot = R V, Theta_dot = T(Theta) w
    cph, sph = math.cos(phi), math.sin(phi)
    cth, sth = math.cos(th), math.sin(th)
    cps, sps = math.cos(psi), math.sin(psi)
    r00 = cps * cth
    r01 = cps * sth * sph - sps * cph
    r02 = cps * sth * cph + sps * sph
    r10 = sps * cth
    r11 = sps * sth * sph + cps * cph
    r12 = sps * sth * cph - cps * sph
    r20 = -sth
    r21 = cth * sph
    r22 = cth * cph
    xd[0] = r00 * u + r01 * v + r02 * w
    xd[1] = r10 * u + r11 * v + r12 * w
    xd[2] = r20 * u + r21 * v + r22 * w
    tth = sth / cth
    xd[PHI] = p + sph * tth * q + cph * tth * r
    xd[THETA] = cph * q - sph * r
    xd[PSI] = (sph * q + cph * r) / cth

    # Down direction in B: R^T e3; wind in B: R^T V_w (spec §5, §8)
    gx, gy, gz = r20, r21, r22
    wn, we, wdn = prm[P_WIND_N], prm[P_WIND_E], prm[P_WIND_D]
    wbx = r00 * wn + r10 * we + r20 * wdn
    wby = r01 * wn + r11 * we + r21 * wdn
    wbz = r02 * wn + r12 * we + r22 * wdn
    ua, va, wa = u - wbx, v - wby, w - wbz
    vh = math.sqrt(ua * ua + va * va)
    speed = math.sqrt(ua * ua + va * va + wa * wa)

    # Hull aerodynamics, axisymmetric form (spec §6.2), damping (§6.4)
    fax = fay = faz = max_ = may = 0.0
    alpha = 0.0
    if speed > 0.0:
        alpha = math.atan2(wa, vh)
        if vh > 0.0:
            cb, sb = ua / vh, va / vh
        else:
            cb, sb = 1.0, 0.0
        qdyn = 0.5 * rho * speed * speed
        cx = _spline(spl, 0, alpha)
        cz = _spline(spl, 1, alpha)
        cm = _spline(spl, 2, alpha)
        fs = qdyn * prm[P_SREF]
        fax, fay, faz = fs * cx * cb, fs * cx * sb, fs * cz
        ms = qdyn * prm[P_VOL] * cm
        max_, may = -ms * sb, ms * cb
    kw = prm[P_KW0] + prm[P_KWV] * speed
    kw2 = prm[P_KW2]
    max_ -= kw * p + kw2 * p * abs(p)
    may -= kw * q + kw2 * q * abs(q)
    maz = -prm[P_KR0] * r

    # Hull right-hand sides (spec §11), force part: -mB w x V - w x (M11 V_a) - M11 (w x V_w^B) + F_A + F_GB + F_T
    wvx, wvy, wvz = q * w - r * v, r * u - p * w, p * v - q * u
    mvx, mvy, mvz = m11 * ua, m11 * va, m33 * wa
    fgb = (m_b - rho * prm[P_VOL]) * g                       # paper Eq. (12)
    fhx = -m_b * wvx - (q * mvz - r * mvy) - m11 * (q * wbz - r * wby) + fax + fgb * gx + tau[0]
    fhy = -m_b * wvy - (r * mvx - p * mvz) - m11 * (r * wbx - p * wbz) + fay + fgb * gy + tau[1]
    fhz = -m_b * wvz - (p * mvy - q * mvx) - m33 * (p * wby - q * wbx) + faz + fgb * gz + tau[2]
    # moment part: -w x ((I + M22) w) - [Munk] V_a x (M11 V_a) + M_A + M_T
    d3, d4, d5 = prm[P_IXX] + m44, prm[P_IYY] + m44, prm[P_IZZ]
    hx, hy, hz = d3 * p, d4 * q, d5 * r
    munk = prm[P_MUNK]
    mhx = -(q * hz - r * hy) - munk * (va * mvz - wa * mvy) + max_ + tau[3]
    mhy = -(r * hx - p * hz) - munk * (wa * mvx - ua * mvz) + may + tau[4]
    mhz = -(p * hy - q * hx) - munk * (ua * mvy - va * mvx) + maz + tau[5]

    # Nacelle on the sling (spec §10)
    lz2 = sling * sling - lx * lx - ly * ly
    lz_min = prm[P_MIN_LZ] * sling
    if not (lz2 > lz_min * lz_min):
        aux[1] = math.sqrt(lz2) if lz2 > 0.0 else 0.0
        return FAULT_SLING_HORIZONTAL
    lz = math.sqrt(lz2)
    lzd = -(lx * lxd + ly * lyd) / lz
    rlx, rly, rlz = lx, ly, c + lz                            # r_L = r_S + l (paper Eq. (16))
    wrx, wry, wrz = q * rlz - r * rly, r * rlx - p * rlz, p * rly - q * rlx      # w x r_L
    vlx = u + wrx + lxd - wbx                                 # v_L - V_w^B (paper Eqs. (17), (19))
    vly = v + wry + lyd - wby
    vlz = w + wrz + lzd - wbz
    kd = -0.5 * rho * prm[P_SL] * prm[P_CDL] * math.sqrt(vlx * vlx + vly * vly + vlz * vlz)
    # A = (G_L + F_LA)/mL - w x V - w x (w x r_L) - 2 w x l_dot
    ax = g * gx + kd * vlx / m_l - wvx - (q * wrz - r * wry) - 2.0 * (q * lzd - r * lyd)
    ay = g * gy + kd * vly / m_l - wvy - (r * wrx - p * wrz) - 2.0 * (r * lxd - p * lzd)
    az = g * gz + kd * vlz / m_l - wvz - (p * wry - q * wrx) - 2.0 * (p * lyd - q * lxd)
    nx, ny, nz = lx / sling, ly / sling, lz / sling
    kx, ky = -c * ny, c * nx                                  # k = r_S x n (k_z = 0)
    t0 = m_l / sling * (lx * ax + ly * ay + lz * az + lxd * lxd + lyd * lyd + lzd * lzd)

    # (D + mL w w^T) a = b, w = [n; k]: Sherman-Morrison
    d0 = m_b + m11
    d2 = m_b + m33
    y0, y1, y2 = (fhx + t0 * nx) / d0, (fhy + t0 * ny) / d0, (fhz + t0 * nz) / d2
    y3, y4, y5 = (mhx + t0 * kx) / d3, (mhy + t0 * ky) / d4, mhz / d5
    z0, z1, z2, z3, z4 = nx / d0, ny / d0, nz / d2, kx / d3, ky / d4
    wy = nx * y0 + ny * y1 + nz * y2 + kx * y3 + ky * y4
    wz = nx * z0 + ny * z1 + nz * z2 + kx * z3 + ky * z4
    s = m_l * wy / (1.0 + m_l * wz)
    udot, vdot, wdot = y0 - z0 * s, y1 - z1 * s, y2 - z2 * s
    pdot, qdot, rdot = y3 - z3 * s, y4 - z4 * s, y5
    tension = t0 - m_l * (nx * udot + ny * vdot + nz * wdot + kx * pdot + ky * qdot)

    # nacelle: l_ddot = A - T n / mL - V_dot - w_dot x r_L; the state keeps its x and y parts
    lxdd = ax - tension * nx / m_l - udot - (qdot * rlz - rdot * rly)
    lydd = ay - tension * ny / m_l - vdot - (rdot * rlx - pdot * rlz)

    xd[U], xd[V], xd[W] = udot, vdot, wdot
    xd[P], xd[Q], xd[R] = pdot, qdot, rdot
    xd[LX], xd[LY] = lxd, lyd
    xd[LX_DOT], xd[LY_DOT] = lxdd, lydd

    fsx, fsy, fsz = tension * nx, tension * ny, tension * nz  # F_S, the sling's pull on the hull
    aux[0] = tension
    aux[1] = lz
    aux[2] = alpha
    aux[3] = speed
    aux[4], aux[5], aux[6] = fax, fay, faz
    aux[7], aux[8], aux[9] = max_, may, maz
    aux[10], aux[11], aux[12] = fsx, fsy, fsz
    aux[13], aux[14], aux[15] = -c * fsy, c * fsx, 0.0    # M_S = r_S x F_S (paper Eq. (23))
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
    k1, k2, k3, k4, tmp = work[0], work[1], work[2], work[3], work[4]
    st = dynamics(x, tau, prm, spl, k1, aux)
    if st != OK:
        return st
    h2 = 0.5 * dt
    for i in range(STATE_SIZE):
        tmp[i] = x[i] + h2 * k1[i]
    st = dynamics(tmp, tau, prm, spl, k2, aux)
    if st != OK:
        return st
    for i in range(STATE_SIZE):
        tmp[i] = x[i] + h2 * k2[i]
    st = dynamics(tmp, tau, prm, spl, k3, aux)
    if st != OK:
        return st
    for i in range(STATE_SIZE):
        tmp[i] = x[i] + dt * k3[i]
    st = dynamics(tmp, tau, prm, spl, k4, aux)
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


@njit(cache=True)
def rk4_steps(x, tau, prm, spl, dt, n_steps, aux):
    """Advance ``x`` in place by n_steps RK4 steps with a constant tau; returns (status, steps done)."""
    work = np.empty((5, STATE_SIZE))
    for k in range(n_steps):
        st = rk4_step(x, tau, prm, spl, dt, x, aux, work)
        if st != OK:
            return st, k
    return OK, n_steps


@njit(cache=True)
def rk4_trajectory(x, tau_steps, prm, spl, dt, stride, out_x, out_aux, aux):
    """Integrate ``x`` in place with tau_steps[k] held over step k, storing every ``stride``-th state and
    its outputs (row 0 = the initial state).  Returns (status, steps done); on a fault ``x`` is the last
    good state and ``aux`` holds the failing evaluation's outputs.
    """
    work = np.empty((5, STATE_SIZE))
    xd = np.empty(STATE_SIZE)
    st = dynamics(x, tau_steps[0], prm, spl, xd, aux)
    out_x[0] = x
    out_aux[0] = aux
    if st != OK:
        return st, 0
    row = 1
    for k in range(tau_steps.shape[0]):
        st = rk4_step(x, tau_steps[k], prm, spl, dt, x, aux, work)
        if st != OK:
            return st, k
        if (k + 1) % stride == 0:
            st = dynamics(x, tau_steps[k], prm, spl, xd, aux)
            out_x[row] = x
            out_aux[row] = aux
            row += 1
            if st != OK:
                return st, k + 1
    return OK, tau_steps.shape[0]


@njit(cache=True, parallel=True)
def rk4_batch(states, taus, prms, spl, dt, n_steps, status, steps_done):
    """Step many scenarios together (in parallel): states (n, 16) in place, taus (n, 6), prms (n, P_SIZE).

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

