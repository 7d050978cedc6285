"""The compiled parts of the Gymnasium environments (numba, no ROS, no Gymnasium): N flights advanced one control
step in one call, their observations and rewards, and the counter-based noise that drives each flight's
turbulence.  ``batch.FlightBatch`` owns the arrays; docs/gym.md describes the task.

One physics step of one flight is what ``sim.engine.SimEngine`` does: the actuators move toward their commands
(``model.actuators.actuator_step``), their wrench (``model.thrusters.thruster_wrench``) is held over an RK4 step of
the model (``model.kernel.rk4_step``), and the wind is the mean plus the Dryden turbulence (the exact discrete
filters of ``model.turbulence``) plus a 1 - cosine gust, linear over the step (docs/model.md §19.5).
"""

from __future__ import annotations

import math
import types

import numpy as np
from numba import njit, prange

from aerostat_ros.energy.propulsion import axial_inflow_into, electrical_power_w
from aerostat_ros.energy.sun import sun_at
from aerostat_ros.energy.system import (F_CHAIN_EFFICIENCY, F_DENSITY_KGPM3, F_DISC_AREA_M2, STEP_WORK_SIZE,
                                        power_step)
from aerostat_ros.model.actuators import actuator_step
from aerostat_ros.model.allocation import allocate_into
from aerostat_ros.model.kernel import OK, P_L, P_WIND_AN, P_WIND_D, P_WIND_E, P_WIND_N, dynamics, rk4_step, rotation
from aerostat_ros.model.state import (AUX_SIZE, LX, LX_DOT, LY, LY_DOT, P, PHI, PSI, Q, R, STATE_SIZE, THETA, U,
                                      V, W, WRENCH_SIZE, X_N, Y_E, Z_D)
from aerostat_ros.model.thrusters import THRUSTER_COUNT, thruster_wrench_cs
from aerostat_ros.model.turbulence import filter_output, filter_update
from aerostat_ros.model.wind import one_minus_cosine_jit

def serial_twin(parallel_kernel):
    """The same kernel compiled without threads (prange runs as range), under its own name (its own cache file).
    A batch of one steps with these: a process that has stepped only single environments has launched no OpenMP
    threads, so it may fork (Gymnasium's AsyncVectorEnv and SB3's SubprocVecEnv fork by default on Linux, and GNU
    OpenMP, numba's threading layer here, kills a child forked after its threads started)."""
    f = parallel_kernel.py_func
    twin = types.FunctionType(f.__code__, f.__globals__, f.__name__ + "_serial", f.__defaults__, f.__closure__)
    twin.__qualname__ = f.__qualname__ + "_serial"
    twin.__doc__ = f.__doc__
    return njit(cache=True)(twin)


# --- a flight's noise: SplitMix64 of (key + counter), two normals per draw by Box-Muller --------------------------
# Counter-based, so each flight's stream is its own whatever the batch it is stepped in (N single environments and
# one vector of N give the same trajectories), and drawn inside the compiled loop.
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_TWO_PI = 2.0 * math.pi


@njit(cache=True, inline="always")
def splitmix64(z):
    """SplitMix64's output function of a 64-bit counter value (Steele, Lea and Flood 2014)."""
    z = z + _GOLDEN
    z = (z ^ (z >> np.uint64(30))) * _MIX1
    z = (z ^ (z >> np.uint64(27))) * _MIX2
    return z ^ (z >> np.uint64(31))


@njit(cache=True, inline="always")
def normal_pair(key, counter):
    """Two independent standard normals from draw ``counter`` of stream ``key``: u1, u2 uniform on (0, 1) from two
    hashes, then sqrt(-2 ln u1) (cos, sin)(2 pi u2)."""
    c = np.uint64(2) * counter
    h1 = splitmix64(key + c)
    h2 = splitmix64(key + c + np.uint64(1))
    u1 = (float(h1 >> np.uint64(11)) + 0.5) * (1.0 / 9007199254740992.0)
    u2 = (float(h2 >> np.uint64(11)) + 0.5) * (1.0 / 9007199254740992.0)
    rad = math.sqrt(-2.0 * math.log(u1))
    return rad * math.cos(_TWO_PI * u2), rad * math.sin(_TWO_PI * u2)


@njit(cache=True)
def fill_normals(key, counter, out):
    """out (1-D, even length) filled with standard normals of stream ``key`` from draw ``counter``; returns the next
    counter (for the filters' stationary start, drawn in Python from the same stream)."""
    for i in range(0, out.shape[0], 2):
        a, b = normal_pair(key, counter)
        out[i], out[i + 1] = a, b
        counter += np.uint64(1)
    return counter


# --- gust and turbulence -----------------------------------------------------------------------------------------
# gust row: start time s, rise time s (length / reference speed), amplitude m/s, direction NED (3)
G_START, G_RISE, G_AMP, G_DN, G_DE, G_DD = 0, 1, 2, 3, 4, 5
GUST_SIZE = 6


@njit(cache=True, inline="always")
def gust_speed(gust, t_s):
    """The full 1 - cosine gust (MIL-F-8785C 3.7.4, docs/model.md §19.3): (v_m / 2)(1 - cos(pi x / d_m)), x / d_m =
    (t - start) / rise, clipped to [0, 2] (up over one rise time, back down over the next)."""
    if gust[G_AMP] == 0.0:
        return 0.0
    return one_minus_cosine_jit(gust[G_AMP], min(max((t_s - gust[G_START]) / gust[G_RISE], 0.0), 2.0))


@njit(cache=True, inline="always")
def turbulence_step(state, phi, root, c, axes, key, counter, out):
    """The state moves to the next sample on nine normals of the flight's stream (``model.turbulence``'s
    ``filter_update``), then out = the turbulence (NED) there (its ``filter_output``); returns the next noise
    counter."""
    a0, a1 = normal_pair(key, counter)
    a2, a3 = normal_pair(key, counter + np.uint64(1))
    a4, a5 = normal_pair(key, counter + np.uint64(2))
    a6, a7 = normal_pair(key, counter + np.uint64(3))
    a8, _ = normal_pair(key, counter + np.uint64(4))
    filter_update(state, phi, root, 0, a0, a1, a2)
    filter_update(state, phi, root, 1, a3, a4, a5)
    filter_update(state, phi, root, 2, a6, a7, a8)
    filter_output(state, c, axes, out)
    return counter + np.uint64(5)


# --- one control step of N flights ------------------------------------------------------------------------------
# actuator row: f_max N, decay e^(-dt/T), largest tilt move per step rad, thruster arm m
A_FMAX, A_DECAY, A_MOVE, A_ARM = 0, 1, 2, 3
ACT_SIZE = 4


@njit(cache=True, parallel=True)
def advance(active, x, thrust, tilt, cmd_thrust, cmd_tilt, act, prm, spl, dt, n_sub, wind_mean, gust,
            turb_on, turb_state, turb_phi, turb_root, turb_c, turb_axes, turb_now, noise_key, noise_counter,
            t_s, status, figures, power_sum, record_x, record_xd, record_t):
    """Advance each active flight n_sub physics steps of dt with its thruster commands held: x, the actuators, the
    turbulence, the noise counter and t_s in place.  The turbulence filters step once, over the whole control step
    (their exact discretization at that step), and the turbulence is linear between the two samples.  status:
    kernel codes (a flight that faults stops at its last good state); power_sum: the sum over the steps of the
    thrusters' electrical power, W (energy.propulsion, the energy figures' propellers, each disc's axial inflow that
    of the control step's start).  With record_x of n_sub rows per flight,
    the state, its derivative and the time at the start of each step are kept there (for the sensors)."""
    n = x.shape[0]
    recording = record_x.shape[1] == n_sub
    for j in prange(n):
        if not active[j]:
            continue
        work = np.empty((5, STATE_SIZE))
        aux = np.empty(AUX_SIZE)
        tau = np.empty(WRENCH_SIZE)
        f_new, d_new, rate = np.empty(THRUSTER_COUNT), np.empty(THRUSTER_COUNT), np.empty(THRUSTER_COUNT)
        cos_t, sin_t = np.empty(THRUSTER_COUNT), np.empty(THRUSTER_COUNT)
        for i in range(THRUSTER_COUNT):
            cos_t[i], sin_t[i] = math.cos(tilt[j, i]), math.sin(tilt[j, i])
        nxt = np.empty(3)
        pj = prm[j]
        xj = x[j]
        st = OK
        power = 0.0
        inflow, air = np.empty(THRUSTER_COUNT), np.empty(3)
        airspeed_frd(xj, pj, air)
        axial_inflow_into(tilt[j], air, inflow)
        rho, disc, chain = figures[F_DENSITY_KGPM3], figures[F_DISC_AREA_M2], figures[F_CHAIN_EFFICIENCY]
        counter = noise_counter[j]
        if turb_on[j]:                     # the turbulence at the end of the control step (its filters' step)
            counter = turbulence_step(turb_state[j], turb_phi[j], turb_root[j], turb_c[j], turb_axes[j],
                                      noise_key[j], counter, nxt)
        else:
            nxt[0] = nxt[1] = nxt[2] = 0.0
        for k in range(n_sub):
            actuator_step(thrust[j], tilt[j], cmd_thrust[j], cmd_tilt[j], act[j, A_FMAX], act[j, A_DECAY],
                          act[j, A_MOVE], dt, f_new, d_new, rate)
            for i in range(THRUSTER_COUNT):
                if d_new[i] != tilt[j, i]:        # a tilt that moved: its cosine and sine anew
                    cos_t[i], sin_t[i] = math.cos(d_new[i]), math.sin(d_new[i])
                thrust[j, i], tilt[j, i] = f_new[i], d_new[i]
                power += electrical_power_w(f_new[i], rho, disc, inflow[i], chain)
            thruster_wrench_cs(thrust[j], cos_t, sin_t, act[j, A_ARM], tau)
            t0 = t_s[j]
            g0, g1 = gust_speed(gust[j], t0), gust_speed(gust[j], t0 + dt)
            f0, f1 = k / n_sub, (k + 1) / n_sub                    # the turbulence, linear over the control step
            for a in range(3):
                w0 = wind_mean[j, a] + turb_now[j, a] + f0 * (nxt[a] - turb_now[j, a]) + g0 * gust[j, G_DN + a]
                w1 = wind_mean[j, a] + turb_now[j, a] + f1 * (nxt[a] - turb_now[j, a]) + g1 * gust[j, G_DN + a]
                pj[P_WIND_N + a] = w0
                pj[P_WIND_AN + a] = (w1 - w0) / dt
            if recording:
                record_t[j, k] = t0
                record_x[j, k] = xj
                dynamics(xj, tau, pj, spl, record_xd[j, k], aux, 0.0)
            st = rk4_step(xj, tau, pj, spl, dt, xj, aux, work)
            if st != OK:
                break
            t_s[j] = t0 + dt
        for a in range(3):
            turb_now[j, a] = nxt[a]
        # the wind now held in prm (the outputs between steps): the wind at the flight's time, still
        for a in range(3):
            pj[P_WIND_N + a] = pj[P_WIND_N + a] + dt * pj[P_WIND_AN + a] if st == OK else pj[P_WIND_N + a]
            pj[P_WIND_AN + a] = 0.0
        noise_counter[j] = counter
        status[j] = st
        power_sum[j] = power


@njit(cache=True, inline="always")
def airspeed_frd(xj, pj, out):
    """The hull's velocity through the air, body frame: (u, v, w) - R^T w, the wind that prm holds now."""
    cph, sph = math.cos(xj[PHI]), math.sin(xj[PHI])
    cth, sth = math.cos(xj[THETA]), math.sin(xj[THETA])
    cps, sps = math.cos(xj[PSI]), math.sin(xj[PSI])
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation(cph, sph, cth, sth, cps, sps)
    wn, we, wd = pj[P_WIND_N], pj[P_WIND_E], pj[P_WIND_D]
    out[0] = xj[U] - (r00 * wn + r10 * we + r20 * wd)
    out[1] = xj[V] - (r01 * wn + r11 * we + r21 * wd)
    out[2] = xj[W] - (r02 * wn + r12 * we + r22 * wd)


POWER_WORK_SIZE = 12 + STEP_WORK_SIZE


@njit(cache=True, parallel=True)
def power_batch(active, x, thrust, tilt, wanted_thrust, prm, figures, direct_response, array_area, normal_sum,
                constants, soc_nodes, cell_v_nodes, battery, tally, sun_unix, sun_enu, sun_distance, unix_s, dip_rad,
                pressure_pa, temperature_k, dt, inflow, sun_frd, work, out):
    """The power system's step (energy.system.power_step) of each active flight at its state now, over the next
    dt: its battery, tally, inflows, sun direction and figures (R_*) in place; the sun from its own table; work:
    scratch, POWER_WORK_SIZE a flight."""
    for j in prange(x.shape[0]):
        if not active[j]:
            continue
        xj, wj = x[j], work[j]
        enu, euler, velocity, wind = wj[0:3], wj[3:6], wj[6:9], wj[9:12]
        distance = sun_at(sun_unix[j], sun_enu[j], sun_distance[j], unix_s[j], enu)
        euler[0], euler[1], euler[2] = xj[PHI], xj[THETA], xj[PSI]
        velocity[0], velocity[1], velocity[2] = xj[U], xj[V], xj[W]
        wind[0], wind[1], wind[2] = prm[j, P_WIND_N], prm[j, P_WIND_E], prm[j, P_WIND_D]
        power_step(figures, direct_response, array_area, normal_sum, constants, soc_nodes, cell_v_nodes, battery[j],
                   tally[j], euler, velocity, wind, tilt[j], thrust[j], wanted_thrust[j], enu, distance, dip_rad,
                   pressure_pa, temperature_k, dt, inflow[j], sun_frd[j], wj[12:], out[j])


@njit(cache=True, parallel=True)
def allocate_batch(active, requests, tilt_prev, radius, weights, B, B_pinv, Q, lipschitz, thrust_max_n,
                   zero_thrust_n, request_limit, half_rad, max_iter, arm_m, thrust_out, tilt_out, achieved_out):
    """The constrained allocation (model.allocation.allocate_into) of each active flight's wrench request, each
    thruster's thrust within its flight's row of ``radius``."""
    for j in prange(requests.shape[0]):
        if not active[j]:
            continue
        limited = np.empty(THRUSTER_COUNT, dtype=np.bool_)
        allocate_into(requests[j], tilt_prev[j], radius[j], weights, B, B_pinv, Q, lipschitz, thrust_max_n[j],
                      zero_thrust_n, request_limit[j], half_rad, max_iter, arm_m, thrust_out[j], tilt_out[j],
                      achieved_out[j], limited)


# --- the target, the observation and the reward -------------------------------------------------------------------
# path: closed polyline rows (n, e, d) with cum[k] the arc length at row k; path_info: length m, speed m/s, rows
PI_LENGTH, PI_SPEED, PI_ROWS = 0, 1, 2


@njit(cache=True, inline="always")
def path_target(rows, cum, info, t_s):
    """The target at time t: the point at arc length s = v t (mod the length) along the closed path, and its
    velocity v times the leg's direction; one row: that point, still."""
    m = int(info[PI_ROWS])
    if m < 2 or info[PI_LENGTH] <= 0.0:
        return rows[0, 0], rows[0, 1], rows[0, 2], 0.0, 0.0, 0.0
    s = (info[PI_SPEED] * t_s) % info[PI_LENGTH]
    k = 0
    while k < m - 2 and cum[k + 1] <= s:
        k += 1
    seg = cum[k + 1] - cum[k]
    f = (s - cum[k]) / seg if seg > 0.0 else 0.0
    dn, de, dd = rows[k + 1, 0] - rows[k, 0], rows[k + 1, 1] - rows[k, 1], rows[k + 1, 2] - rows[k, 2]
    v = info[PI_SPEED] / seg if seg > 0.0 else 0.0
    return rows[k, 0] + f * dn, rows[k, 1] + f * de, rows[k, 2] + f * dd, v * dn, v * de, v * dd


# observation scales (docs/gym.md): what one unit of each group means
POSITION_SCALE_M = 50.0
VELOCITY_SCALE_MPS = 2.0
RATE_SCALE_RADPS = 0.2
SWING_RATE_SCALE_MPS = 1.0
WIND_SCALE_MPS = 10.0
# where each group of the observation starts (docs/gym.md; batch.observation_names names every component)
OBS_TARGET = 0         # the target from the hull, body frame (3)
OBS_VELOCITY = 3       # u, v, w (3)
OBS_ATTITUDE = 6       # sin and cos of roll, pitch, yaw (6)
OBS_RATES = 12         # p, q, r (3)
OBS_SWING = 15         # lx / l, ly / l, lx_dot, ly_dot (4)
OBS_TARGET_VELOCITY = 19   # the target's velocity, body frame (3)
OBS_CORE = 22          # then the last action, then (optionally) the wind, body frame (3)
OBS_LIMIT = 100.0      # every component is clipped to +-this (5 km of position, 200 m/s): the Box's bounds


@njit(cache=True, parallel=True)
def observe(which, x_obs, x_true, prm, path_rows, path_cum, path_info, t_s, last_action, with_wind, wind_now,
            radius_m, cliff, half_life_m, fence_m, power_weight, power_scale, power_sum, n_sub,
            obs, reward, distance, outside):
    """Each flight's observation (from x_obs: the truth or the estimate) and reward and true distance (from x_true):
    obs rows as OBS_NAMES lays them out; reward 1 within radius_m, else cliff * 2^(-(d - radius_m)/half_life_m),
    less power_weight times the mean power over the step (power_scale times the mean of power_sum) over
    the largest; outside: d beyond the fence.  Only the flights listed in ``which``."""
    n_act = last_action.shape[1]
    for w in prange(which.shape[0]):
        j = which[w]
        xo = x_obs[j]
        tn, te, td, vn, ve, vd = path_target(path_rows[j], path_cum[j], path_info[j], t_s[j])
        cph, sph = math.cos(xo[PHI]), math.sin(xo[PHI])
        cth, sth = math.cos(xo[THETA]), math.sin(xo[THETA])
        cps, sps = math.cos(xo[PSI]), math.sin(xo[PSI])
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation(cph, sph, cth, sth, cps, sps)
        en, ee, ed = tn - xo[X_N], te - xo[Y_E], td - xo[Z_D]
        o = obs[j]
        o[OBS_TARGET] = (r00 * en + r10 * ee + r20 * ed) / POSITION_SCALE_M          # R^T (target - position)
        o[OBS_TARGET + 1] = (r01 * en + r11 * ee + r21 * ed) / POSITION_SCALE_M
        o[OBS_TARGET + 2] = (r02 * en + r12 * ee + r22 * ed) / POSITION_SCALE_M
        o[OBS_VELOCITY] = xo[U] / VELOCITY_SCALE_MPS
        o[OBS_VELOCITY + 1] = xo[V] / VELOCITY_SCALE_MPS
        o[OBS_VELOCITY + 2] = xo[W] / VELOCITY_SCALE_MPS
        o[OBS_ATTITUDE], o[OBS_ATTITUDE + 1] = sph, cph
        o[OBS_ATTITUDE + 2], o[OBS_ATTITUDE + 3] = sth, cth
        o[OBS_ATTITUDE + 4], o[OBS_ATTITUDE + 5] = sps, cps
        o[OBS_RATES] = xo[P] / RATE_SCALE_RADPS
        o[OBS_RATES + 1] = xo[Q] / RATE_SCALE_RADPS
        o[OBS_RATES + 2] = xo[R] / RATE_SCALE_RADPS
        sling = prm[j, P_L]
        o[OBS_SWING], o[OBS_SWING + 1] = xo[LX] / sling, xo[LY] / sling
        o[OBS_SWING + 2], o[OBS_SWING + 3] = xo[LX_DOT] / SWING_RATE_SCALE_MPS, xo[LY_DOT] / SWING_RATE_SCALE_MPS
        o[OBS_TARGET_VELOCITY] = (r00 * vn + r10 * ve + r20 * vd) / VELOCITY_SCALE_MPS        # R^T (target velocity)
        o[OBS_TARGET_VELOCITY + 1] = (r01 * vn + r11 * ve + r21 * vd) / VELOCITY_SCALE_MPS
        o[OBS_TARGET_VELOCITY + 2] = (r02 * vn + r12 * ve + r22 * vd) / VELOCITY_SCALE_MPS
        for a in range(n_act):
            o[OBS_CORE + a] = last_action[j, a]
        if with_wind:
            wn, we, wd = wind_now[j, P_WIND_N], wind_now[j, P_WIND_E], wind_now[j, P_WIND_D]
            o[OBS_CORE + n_act] = (r00 * wn + r10 * we + r20 * wd) / WIND_SCALE_MPS
            o[OBS_CORE + n_act + 1] = (r01 * wn + r11 * we + r21 * wd) / WIND_SCALE_MPS
            o[OBS_CORE + n_act + 2] = (r02 * wn + r12 * we + r22 * wd) / WIND_SCALE_MPS
        for a in range(o.shape[0]):
            o[a] = min(max(o[a], -OBS_LIMIT), OBS_LIMIT)
        xt = x_true[j]
        dn, de, dd = tn - xt[X_N], te - xt[Y_E], td - xt[Z_D]
        d = math.sqrt(dn * dn + de * de + dd * dd)
        distance[j] = d
        near = 1.0 if d <= radius_m else cliff * 2.0 ** (-(d - radius_m) / half_life_m)
        reward[j] = near - power_weight * power_scale * power_sum[j] / n_sub
        outside[j] = d > fence_m


# the serial twins (serial_twin), for a batch of one
advance_serial = serial_twin(advance)
power_batch_serial = serial_twin(power_batch)
allocate_batch_serial = serial_twin(allocate_batch)
observe_serial = serial_twin(observe)
