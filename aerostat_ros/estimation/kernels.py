"""The filter's per-IMU-sample arithmetic, compiled with numba (as the physics and the sensors' kernels are): the
strapdown step of the nominal state and the error covariance's propagation.  The formulas are those of
docs/estimation.md §2; ekf.py holds the state and calls these in place."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

ERROR_SIZE = 19     # dp, dv, dtheta, db_g, db_a, db_n (3 each), db_p (1): ekf.py's slices
GNSS_ROWS = 6       # a GNSS update: position (3), then velocity (3)


@njit(cache=True)
def rotation_of(q, out):
    """R(q), FRD -> NED, into out (3, 3)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    out[0, 0] = 1 - 2 * (y * y + z * z)
    out[0, 1] = 2 * (x * y - w * z)
    out[0, 2] = 2 * (x * z + w * y)
    out[1, 0] = 2 * (x * y + w * z)
    out[1, 1] = 1 - 2 * (x * x + z * z)
    out[1, 2] = 2 * (y * z - w * x)
    out[2, 0] = 2 * (x * z - w * y)
    out[2, 1] = 2 * (y * z + w * x)
    out[2, 2] = 1 - 2 * (x * x + y * y)


@njit(cache=True)
def rotate_by(q, theta):
    """q <- q (x) q(theta), normalised: the body-frame rotation vector theta applied to q (in place)."""
    angle = math.sqrt(theta[0] ** 2 + theta[1] ** 2 + theta[2] ** 2)
    if angle < 1e-12:
        dw, s = 1.0, 0.5
    else:
        dw, s = math.cos(0.5 * angle), math.sin(0.5 * angle) / angle
    dx, dy, dz = s * theta[0], s * theta[1], s * theta[2]
    w, x, y, z = q[0], q[1], q[2], q[3]
    nw = w * dw - x * dx - y * dy - z * dz
    nx = w * dx + x * dw + y * dz - z * dy
    ny = w * dy - x * dz + y * dw + z * dx
    nz = w * dz + x * dy - y * dx + z * dw
    n = math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
    q[0], q[1], q[2], q[3] = nw / n, nx / n, ny / n, nz / n


@njit(cache=True)
def strapdown(p, v, q, accel, gyro, ba, bg, dt, gravity, R):
    """One strapdown step in place: a = R (f - b_a) + g, p += v dt + a dt^2 / 2, v += a dt, q <- q (x) q(omega dt)
    (§2.1); R (3, 3): scratch, left holding R(q) at the step's start."""
    rotation_of(q, R)
    f0, f1, f2 = accel[0] - ba[0], accel[1] - ba[1], accel[2] - ba[2]
    for i in range(3):
        a = R[i, 0] * f0 + R[i, 1] * f1 + R[i, 2] * f2 + (gravity if i == 2 else 0.0)
        p[i] += v[i] * dt + 0.5 * a * dt * dt
        v[i] += a * dt
    theta = np.empty(3)
    for i in range(3):
        theta[i] = (gyro[i] - bg[i]) * dt
    rotate_by(q, theta)


@njit(cache=True)
def predict(p, v, q, bg, ba, bn, bp, P, accel, gyro, dt, gravity, white_q, phi_n, q_n, phi_p, q_p, F, scratch):
    """The filter's prediction over dt, all in place (§2.1-§2.2): the nominal state by strapdown, the GNSS and
    barometer error states decayed, P <- F P F^T + Q.  white_q (4): the accelerometer's and gyro's noise densities
    squared, then the gyro's and accelerometer's bias walks squared; q_n (3), q_p: the Gauss-Markov states' process
    noise over dt; F (19, 19) and scratch (19, 19): work arrays."""
    R = np.empty((3, 3))
    f = np.empty(3)
    w = np.empty(3)
    for i in range(3):
        f[i] = accel[i] - ba[i]
        w[i] = gyro[i] - bg[i]
    strapdown(p, v, q, accel, gyro, ba, bg, dt, gravity, R)
    for i in range(3):
        bn[i] *= phi_n
    bp[0] *= phi_p
    F[:, :] = 0.0
    for i in range(ERROR_SIZE):
        F[i, i] = 1.0
    # skew(a) @ u = a x u; F[V, TH] = -R skew(f) dt, F[TH, TH] = I - skew(omega) dt
    sf = np.array([[0.0, -f[2], f[1]], [f[2], 0.0, -f[0]], [-f[1], f[0], 0.0]])
    for i in range(3):
        F[i, 3 + i] = dt                                   # dp += dv dt
        F[9 + i, 9 + i] = 1.0
        F[15 + i, 15 + i] = phi_n
        for j in range(3):
            acc = 0.0
            for k in range(3):
                acc += R[i, k] * sf[k, j]
            F[3 + i, 6 + j] = -acc * dt                    # dv += -R [f]x dtheta dt
            F[3 + i, 12 + j] = -R[i, j] * dt               # dv += -R db_a dt
        F[6 + i, 9 + i] = -dt                              # dtheta += -db_g dt
    F[6, 7], F[6, 8] = w[2] * dt, -w[1] * dt
    F[7, 6], F[7, 8] = -w[2] * dt, w[0] * dt
    F[8, 6], F[8, 7] = w[1] * dt, -w[0] * dt
    F[18, 18] = phi_p
    np.dot(F, P, scratch)
    np.dot(scratch, F.T, P)
    for i in range(3):
        P[3 + i, 3 + i] += white_q[0] * dt
        P[6 + i, 6 + i] += white_q[1] * dt
        P[9 + i, 9 + i] += white_q[2] * dt
        P[12 + i, 12 + i] += white_q[3] * dt
        P[15 + i, 15 + i] += q_n[i]
    P[18, 18] += q_p


@njit(cache=True)
def propagate(p, v, q, ba, bg, times, accels, gyros, t0, gravity):
    """The nominal state from t0 through the IMU samples (times (n,), accels and gyros (n, 3)), in place: the output
    predictor's forward pass from the fusion horizon to the newest sample (§2.4)."""
    R = np.empty((3, 3))
    t = t0
    for i in range(times.shape[0]):
        dt = min(times[i] - t, 1.0)
        t = times[i]
        if dt > 0.0:
            strapdown(p, v, q, accels[i], gyros[i], ba, bg, dt, gravity, R)


@njit(cache=True)
def kalman_update(P, H, y, R_meas, gate, dx, s_diag):
    """One gated measurement update (§3): S = H P H^T + R, the test ratio y^T S^-1 y / gate; at or under 1, the
    correction dx = K y and P <- (I - K H) P (I - K H)^T + K R K^T (Joseph form: P stays symmetric and positive),
    in place.  Returns the test ratio; s_diag gets S's diagonal.  Above 1 (or NaN) nothing changes."""
    PHt = P @ H.T
    S = H @ PHt + R_meas
    S_inv = np.linalg.inv(S)
    for i in range(S.shape[0]):
        s_diag[i] = S[i, i]
    ratio = (y @ (S_inv @ y)) / gate
    if not ratio <= 1.0:
        return ratio
    K = PHt @ S_inv
    dx[:] = K @ y
    I_KH = -(K @ H)
    for i in range(ERROR_SIZE):
        I_KH[i, i] += 1.0
    P[:, :] = I_KH @ P @ I_KH.T + K @ R_meas @ K.T
    return ratio



@njit(cache=True)
def inject(p, v, q, bg, ba, bn, bp, dx):
    """The error state into the nominal one, in place (§3): p += dp, v += dv, q <- q (x) q(dtheta), biases += theirs."""
    for i in range(3):
        p[i] += dx[i]
        v[i] += dx[3 + i]
        bg[i] += dx[9 + i]
        ba[i] += dx[12 + i]
        bn[i] += dx[15 + i]
    bp[0] += dx[18]
    rotate_by(q, dx[6:9])


@njit(cache=True)
def gnss_model(p, v, q, bn, r, omega, z_p, z_v, H, y):
    """A fix's innovation and Jacobian (§3), the antenna r from the navigation point (the IMU), omega the rates:
    y = (z_p - (p + R r + b_n), z_v - (v + R (omega x r))); H (6, 19) rows dp: I, dtheta: -R [r]x, db_n: I, then
    dv: I, dtheta: -R [omega x r]x (H zeroed here)."""
    R = np.empty((3, 3))
    rotation_of(q, R)
    H[:, :] = 0.0
    wr = np.array([omega[1] * r[2] - omega[2] * r[1], omega[2] * r[0] - omega[0] * r[2],
                   omega[0] * r[1] - omega[1] * r[0]])
    sr = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    swr = np.array([[0.0, -wr[2], wr[1]], [wr[2], 0.0, -wr[0]], [-wr[1], wr[0], 0.0]])
    for i in range(3):
        arm = R[i, 0] * r[0] + R[i, 1] * r[1] + R[i, 2] * r[2]
        arm_v = R[i, 0] * wr[0] + R[i, 1] * wr[1] + R[i, 2] * wr[2]
        y[i] = z_p[i] - (p[i] + arm + bn[i])
        y[3 + i] = z_v[i] - (v[i] + arm_v)
        H[i, i] = 1.0
        H[i, 15 + i] = 1.0
        H[3 + i, 3 + i] = 1.0
        for j in range(3):
            acc, acc_v = 0.0, 0.0
            for k in range(3):
                acc += R[i, k] * sr[k, j]
                acc_v += R[i, k] * swr[k, j]
            H[i, 6 + j] = -acc
            H[3 + i, 6 + j] = -acc_v


@njit(cache=True)
def to_hull(p, v, q, omega, r, position, velocity):
    """The navigation point's (the IMU's) state carried to the hull centre (§5): position = p - R r, velocity =
    v - R (omega x r), into the given arrays."""
    R = np.empty((3, 3))
    rotation_of(q, R)
    wr0 = omega[1] * r[2] - omega[2] * r[1]
    wr1 = omega[2] * r[0] - omega[0] * r[2]
    wr2 = omega[0] * r[1] - omega[1] * r[0]
    for i in range(3):
        position[i] = p[i] - (R[i, 0] * r[0] + R[i, 1] * r[1] + R[i, 2] * r[2])
        velocity[i] = v[i] - (R[i, 0] * wr0 + R[i, 1] * wr1 + R[i, 2] * wr2)

def warm():
    """Compile (or load from the cache) every kernel, so the first IMU sample does not wait for numba."""
    z3, q = np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0])
    P, F, S = np.eye(ERROR_SIZE), np.empty((ERROR_SIZE, ERROR_SIZE)), np.empty((ERROR_SIZE, ERROR_SIZE))
    predict(z3.copy(), z3.copy(), q.copy(), z3.copy(), z3.copy(), z3.copy(), np.zeros(1), P, z3, z3, 0.01, 9.8,
            np.zeros(4), 1.0, z3, 1.0, 0.0, F, S)
    propagate(z3.copy(), z3.copy(), q.copy(), z3, z3, np.zeros(1), np.zeros((1, 3)), np.zeros((1, 3)), -0.01, 9.8)
    to_hull(z3, z3, q, z3, z3, np.empty(3), np.empty(3))
    inject(z3.copy(), z3.copy(), q.copy(), z3.copy(), z3.copy(), z3.copy(), np.zeros(1), np.zeros(ERROR_SIZE))
    gnss_model(z3, z3, q, z3, z3, z3, z3, z3, np.zeros((GNSS_ROWS, ERROR_SIZE)), np.zeros(GNSS_ROWS))
    for rows in (1, GNSS_ROWS):
        kalman_update(np.eye(ERROR_SIZE), np.zeros((rows, ERROR_SIZE)), np.zeros(rows), np.eye(rows), 25.0,
                      np.zeros(ERROR_SIZE), np.zeros(rows))

