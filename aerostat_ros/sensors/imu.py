"""The IMU (docs/sensors.md §3): specific force and angular rate at its mount, lever arm included, with per axis
white noise, a bias (bias instability as a Gauss-Markov process, and a random walk), optional scale errors and
misalignment, and saturation at its range.  Defaults: a TDK ICM-42688-P."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from aerostat_ros.param import defaults_from, from_param

from .params import PARAMS, frd
from .kernels import IMU_DRAWS, imu_block
from .noise import GaussMarkov, RandomWalk, sigma_for_bias_instability, white_sigma
from .truth import Truth, specific_force_frd



@dataclass(frozen=True)
@defaults_from(PARAMS)
class ImuParams:
    """An IMU's error figures, SI.  Noise densities from the ICM-42688-P datasheet (DS-000347: gyro 2.8 mdps/sqrt(Hz),
    accelerometer 70 ug/sqrt(Hz)); bias instability, random walk and correlation time are assumptions typical of
    a consumer MEMS part's Allan deviation (docs/sensors.md §3)."""
    rate_hz: float = from_param("imu_rate_hz")
    position_frd_m: tuple = from_param("imu_position_m", frd)
    gyro_noise_density_radps_rthz: float = from_param("imu_gyro_noise_density")
    accel_noise_density_mps2_rthz: float = from_param("imu_accel_noise_density")
    gyro_bias_instability_radps: float = from_param("imu_gyro_bias_instability")
    accel_bias_instability_mps2: float = from_param("imu_accel_bias_instability")
    bias_correlation_time_s: float = from_param("imu_bias_correlation_time_s")
    gyro_random_walk_radps2_rthz: float = from_param("imu_gyro_random_walk")
    accel_random_walk_mps3_rthz: float = from_param("imu_accel_random_walk")
    gyro_range_radps: float = from_param("imu_gyro_range")
    accel_range_mps2: float = from_param("imu_accel_range")
    scale_error: tuple = from_param("imu_scale_error")
    misalignment_rad: tuple = from_param("imu_misalignment_rad", frd)


@dataclass
class ImuReading:
    """One IMU sample in the body frame (FRD)."""
    t_s: float
    accel_frd_mps2: np.ndarray
    gyro_frd_radps: np.ndarray
    saturated: bool = False


def axes_matrix(scale_error, misalignment_rad) -> np.ndarray:
    """C = diag(1 + s) (I - [m]x): the sensor's axes as it reads a body vector (small angles)."""
    mx, my, mz = misalignment_rad
    skew = np.array([[0.0, -mz, my], [mz, 0.0, -mx], [-my, mx, 0.0]])
    return np.diag(1.0 + np.asarray(scale_error, float)) @ (np.eye(3) - skew)


class Imu:
    """An IMU at its mount: ``sample(truth)`` for the sim, ``measure`` for blocks of true values (a test's still
    IMU)."""

    def __init__(self, params: ImuParams, rng: np.random.Generator):
        self.rng = rng
        self.saturations = 0
        self.params = None
        self.configure(params)

    def configure(self, params: ImuParams):
        """New figures; the biases carry on from where they are."""
        dt = 1.0 / params.rate_hz
        g_sigma = sigma_for_bias_instability(params.gyro_bias_instability_radps)
        a_sigma = sigma_for_bias_instability(params.accel_bias_instability_mps2)
        if self.params is None:
            self.gyro_bias = GaussMarkov(g_sigma, params.bias_correlation_time_s, dt, self.rng)
            self.accel_bias = GaussMarkov(a_sigma, params.bias_correlation_time_s, dt, self.rng)
            self.gyro_walk = RandomWalk(params.gyro_random_walk_radps2_rthz, dt, self.rng)
            self.accel_walk = RandomWalk(params.accel_random_walk_mps3_rthz, dt, self.rng)
        else:
            self.gyro_bias.retune(g_sigma, params.bias_correlation_time_s, dt)
            self.accel_bias.retune(a_sigma, params.bias_correlation_time_s, dt)
            self.gyro_walk.retune(params.gyro_random_walk_radps2_rthz, dt)
            self.accel_walk.retune(params.accel_random_walk_mps3_rthz, dt)
        self.params = params
        self.axes = axes_matrix(params.scale_error, params.misalignment_rad)
        self.gyro_sigma = white_sigma(params.gyro_noise_density_radps_rthz, params.rate_hz)
        self.accel_sigma = white_sigma(params.accel_noise_density_mps2_rthz, params.rate_hz)

    def measure(self, specific_force_frd_mps2, rate_frd_radps):
        """(accel, gyro, saturated) for blocks of true values, shape (n, 3) each: C v + bias + white noise, clipped
        to the range."""
        f = np.atleast_2d(np.asarray(specific_force_frd_mps2, float))
        w = np.atleast_2d(np.asarray(rate_frd_radps, float))
        n = f.shape[0]
        accel, gyro, saturated = np.empty((n, 3)), np.empty((n, 3)), np.empty(n, bool)
        p, ab, gb, aw, gw = self.params, self.accel_bias, self.gyro_bias, self.accel_walk, self.gyro_walk
        draws = self.rng.standard_normal((IMU_DRAWS, n, 3))
        self.saturations += imu_block(f, w, self.axes, draws, ab.value, ab.phi, ab.gain, gb.value, gb.phi, gb.gain,
                                      aw.value, aw.gain, gw.value, gw.gain, self.accel_sigma, self.gyro_sigma,
                                      p.accel_range_mps2, p.gyro_range_radps, accel, gyro, saturated)
        return accel, gyro, saturated

    def sample(self, truth: Truth) -> ImuReading:
        r = self.params.position_frd_m
        accel, gyro, saturated = self.measure(specific_force_frd(truth, r), truth.rates_frd_radps)
        return ImuReading(truth.t_s, accel[0], gyro[0], bool(saturated[0]))

    @property
    def gyro_variance(self) -> float:
        """Per-axis variance of a reading's error: white noise and the bias's spread (radps^2)."""
        return self.gyro_sigma ** 2 + float(self.gyro_bias.sigma[0]) ** 2

    @property
    def accel_variance(self) -> float:
        return self.accel_sigma ** 2 + float(self.accel_bias.sigma[0]) ** 2
