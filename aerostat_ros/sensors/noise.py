"""The error processes the sensor models share (docs/sensors.md §1): white noise given as a density, a
first-order Gauss-Markov process, a random walk, and the Allan variance that characterises them.  Each process is
vectorised over its axes and draws a block of samples at once (one sample in the sim, a million in a test), from
its own numpy Generator."""

from __future__ import annotations

import math

import numpy as np

from .kernels import gauss_markov_block, random_walk_block

# The flat part of the Allan deviation of flicker (bias instability B) is sqrt(2 ln 2 / pi) B (IEEE Std 952).
FLICKER_ALLAN_FACTOR = math.sqrt(2.0 * math.log(2.0) / math.pi)      # 0.664


def white_sigma(density: float, rate_hz: float) -> float:
    """Standard deviation of one sample of white noise of spectral density N (units/sqrt(Hz)) at a sample rate:
    sigma = N sqrt(f_s) = N / sqrt(dt)."""
    return density * math.sqrt(rate_hz)


def gauss_markov_allan_variance(sigma: float, tau_c_s: float, tau_s):
    """Allan variance at averaging times tau of a first-order Gauss-Markov process of standard deviation sigma and
    correlation time T_c: (2 sigma^2 / x) (1 - (3 - 4 e^-x + e^-2x) / (2x)), x = tau / T_c."""
    x = np.asarray(tau_s, float) / tau_c_s
    return 2.0 * sigma ** 2 / x * (1.0 - (3.0 - 4.0 * np.exp(-x) + np.exp(-2.0 * x)) / (2.0 * x))


def _gm_peak() -> float:
    x = np.linspace(0.5, 5.0, 4501)
    return float(np.sqrt(np.max(gauss_markov_allan_variance(1.0, 1.0, x))))


GAUSS_MARKOV_ALLAN_PEAK = _gm_peak()     # 0.6175: the Allan deviation's peak (near tau = 1.89 T_c) over sigma


def sigma_for_bias_instability(bias_instability: float) -> float:
    """The sigma of a Gauss-Markov bias whose Allan deviation peaks at the flicker floor of a bias instability B
    (0.664 B): the model of bias instability over the decade around its correlation time."""
    return FLICKER_ALLAN_FACTOR * bias_instability / GAUSS_MARKOV_ALLAN_PEAK


class GaussMarkov:
    """b_k+1 = phi b_k + sigma sqrt(1 - phi^2) w_k, phi = exp(-dt / T_c): stationary with standard deviation sigma
    (the exact discretisation of db/dt = -b / T_c + w).  Starts at a draw from its stationary distribution."""

    def __init__(self, sigma, tau_c_s: float, dt_s: float, rng: np.random.Generator, size: int = 3):
        self.rng, self.size = rng, size
        self.value = np.zeros(size)
        self.retune(sigma, tau_c_s, dt_s)
        self.value = self.sigma * rng.standard_normal(size)

    def retune(self, sigma, tau_c_s: float, dt_s: float):
        """New sigma, correlation time or step; the current value carries on."""
        self.sigma = np.broadcast_to(np.asarray(sigma, float), (self.size,)).copy()
        self.tau_c_s, self.dt_s = tau_c_s, dt_s
        self.phi = math.exp(-dt_s / tau_c_s) if tau_c_s > 0 else 0.0
        self.gain = self.sigma * math.sqrt(1.0 - self.phi ** 2)

    def step(self, n: int = 1, draws=None) -> np.ndarray:
        """The next n values, shape (n, size); draws: the (n, size) standard normal draws to use (default: new)."""
        out = np.empty((n, self.size))
        gauss_markov_block(self.value, self.phi, self.gain,
                           self.rng.standard_normal((n, self.size)) if draws is None else draws, out)
        return out


class RandomWalk:
    """b_k+1 = b_k + K sqrt(dt) w_k: the integral of white noise of density K (a rate random walk in an IMU)."""

    def __init__(self, density, dt_s: float, rng: np.random.Generator, size: int = 3):
        self.rng, self.size = rng, size
        self.value = np.zeros(size)
        self.retune(density, dt_s)

    def retune(self, density, dt_s: float):
        self.density = np.broadcast_to(np.asarray(density, float), (self.size,)).copy()
        self.dt_s = dt_s
        self.gain = self.density * math.sqrt(dt_s)

    def step(self, n: int = 1, draws=None) -> np.ndarray:
        out = np.empty((n, self.size))
        random_walk_block(self.value, self.gain, self.rng.standard_normal((n, self.size)) if draws is None else draws,
                          out)
        return out


def allan_deviation(samples, rate_hz: float, cluster_sizes=None):
    """Overlapping Allan deviation of a uniformly sampled signal (one column per axis): (tau_s, adev), with
    adev of shape (len(tau), axes).  Cluster sizes default to about ten per decade up to a ninth of the record."""
    y = np.asarray(samples, float)
    y = y[:, None] if y.ndim == 1 else y
    n = y.shape[0]
    if cluster_sizes is None:
        cluster_sizes = np.unique(np.logspace(0, math.log10(max(n // 9, 2)), 60).astype(int))
    m = np.asarray(cluster_sizes, int)
    theta = np.vstack([np.zeros((1, y.shape[1])), np.cumsum(y, axis=0)]) / rate_hz     # the integral
    tau = m / rate_hz
    adev = np.empty((len(m), y.shape[1]))
    for i, k in enumerate(m):
        d = theta[2 * k:] - 2.0 * theta[k:-k] + theta[:-2 * k]
        adev[i] = np.sqrt(np.sum(d ** 2, axis=0) / (2.0 * tau[i] ** 2 * (n - 2 * k + 1)))
    return tau, adev
