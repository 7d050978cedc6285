"""The sensors' per-sample arithmetic, compiled with numba (as the physics kernel is): the error processes over a
block of samples, and the IMU's measurement.  One path for one sample in the sim and a million in a test; the
formulas are those of docs/sensors.md §1 and §3."""

from __future__ import annotations

from numba import njit

IMU_DRAWS = 6         # the IMU's draw streams per sample and axis: accel bias, walk, white; gyro bias, walk, white


@njit(cache=True)
def gauss_markov_block(value, phi, gain, draws, out):
    """b_k+1 = phi b_k + gain w_k for each row of draws (n, k), in place on value (k); the values into out (n, k)."""
    for i in range(draws.shape[0]):
        for j in range(value.shape[0]):
            value[j] = phi * value[j] + gain[j] * draws[i, j]
            out[i, j] = value[j]


@njit(cache=True)
def random_walk_block(value, gain, draws, out):
    """b_k+1 = b_k + gain w_k, as gauss_markov_block."""
    for i in range(draws.shape[0]):
        for j in range(value.shape[0]):
            value[j] = value[j] + gain[j] * draws[i, j]
            out[i, j] = value[j]


@njit(cache=True)
def imu_block(true_force, true_rate, axes, draws, a_bias, a_phi, a_gain, g_bias, g_phi, g_gain, a_walk, a_walk_gain,
              g_walk, g_walk_gain, a_sigma, g_sigma, a_range, g_range, accel, gyro, saturated):
    """For each sample i: accel = sat(C f + b_a + walk_a + sigma_a w), gyro likewise (§3), the biases advanced in
    place; draws (IMU_DRAWS, n, 3): the bias, walk and white draws of the accelerometer, then the gyro's.  Returns
    the count of saturated samples."""
    count = 0
    for i in range(true_force.shape[0]):
        hit = False
        for j in range(3):
            a_bias[j] = a_phi * a_bias[j] + a_gain[j] * draws[0, i, j]
            a_walk[j] += a_walk_gain[j] * draws[1, i, j]
            g_bias[j] = g_phi * g_bias[j] + g_gain[j] * draws[3, i, j]
            g_walk[j] += g_walk_gain[j] * draws[4, i, j]
            f = axes[j, 0] * true_force[i, 0] + axes[j, 1] * true_force[i, 1] + axes[j, 2] * true_force[i, 2]
            w = axes[j, 0] * true_rate[i, 0] + axes[j, 1] * true_rate[i, 1] + axes[j, 2] * true_rate[i, 2]
            a = f + a_bias[j] + a_walk[j] + a_sigma * draws[2, i, j]
            g = w + g_bias[j] + g_walk[j] + g_sigma * draws[5, i, j]
            if abs(a) > a_range:
                hit = True
                a = a_range if a > 0 else -a_range
            if abs(g) > g_range:
                hit = True
                g = g_range if g > 0 else -g_range
            accel[i, j] = a
            gyro[i, j] = g
        saturated[i] = hit
        count += hit
    return count


@njit(cache=True)
def point_acceleration(v, w, v_dot, w_dot, r, out):
    """a_P = v_dot + w x v + w_dot x r + w x (w x r), all in the body frame (§2), into out."""
    wr0 = w[1] * r[2] - w[2] * r[1]
    wr1 = w[2] * r[0] - w[0] * r[2]
    wr2 = w[0] * r[1] - w[1] * r[0]
    out[0] = v_dot[0] + (w[1] * v[2] - w[2] * v[1]) + (w_dot[1] * r[2] - w_dot[2] * r[1]) + (w[1] * wr2 - w[2] * wr1)
    out[1] = v_dot[1] + (w[2] * v[0] - w[0] * v[2]) + (w_dot[2] * r[0] - w_dot[0] * r[2]) + (w[2] * wr0 - w[0] * wr2)
    out[2] = v_dot[2] + (w[0] * v[1] - w[1] * v[0]) + (w_dot[0] * r[1] - w_dot[1] * r[0]) + (w[0] * wr1 - w[1] * wr0)


_warm = False


def warm():
    """Compile (or load from numba's cache) every kernel here once, so the first sample does not wait for it: a
    node calls this at start, before it serves a step."""
    global _warm
    if _warm:
        return
    import numpy as np

    v, g, o = np.zeros(3), np.ones(3), np.zeros((1, 3))
    gauss_markov_block(v.copy(), 0.5, g, o, o.copy())
    random_walk_block(v.copy(), g, o, o.copy())
    imu_block(o, o, np.eye(3), np.zeros((IMU_DRAWS, 1, 3)), v.copy(), 0.5, g, v.copy(), 0.5, g, v.copy(), g,
              v.copy(), g, 1.0, 1.0, 10.0, 10.0, o.copy(), o.copy(), np.zeros(1, bool))
    point_acceleration(v, v, v, v, v, v.copy())
    _warm = True
