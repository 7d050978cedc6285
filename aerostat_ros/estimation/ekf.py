"""The navigation filter (docs/estimation.md): an error-state Kalman filter in NED/FRD.

Nominal state: position p, velocity v (NED), attitude q (FRD -> NED), gyro bias b_g and accelerometer bias b_a
(FRD), the GNSS's slowly varying position error b_n (NED) and the barometer's drift b_p (Pa), both Gauss-Markov
processes as the sensors' are: without them the filter would average correlated readings as if they were
independent and claim a position it does not have.  Error state (19): dp, dv, dtheta (a small rotation in the body
frame: q_true = q (x) dq(dtheta)), db_g, db_a, db_n, db_p.  The IMU drives the prediction (strapdown); GNSS position
and velocity, barometric pressure and the
magnetometer's heading correct it, each gated on its innovation (the test ratio: the normalised innovation
squared over the gate; above 1 the measurement is refused and counted)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from aerostat_ros import frames
from aerostat_ros.model.atmosphere import G0, R_AIR, isa_temperature_pressure
from aerostat_ros.param import defaults_from, from_param
from aerostat_ros.sensors.params import frd

from . import kernels
from .params import PARAMS, SENSOR_FIGURES

P_, V_, TH, BG, BA, BN, BP = (slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12), slice(12, 15), slice(15, 18),
                              slice(18, 19))
ERROR_SIZE = kernels.ERROR_SIZE
GNSS_ROWS = kernels.GNSS_ROWS


@dataclass(frozen=True)
@defaults_from(PARAMS + SENSOR_FIGURES)
class FilterConfig:
    """The filter's noise model (the sensors' figures by default, docs/sensors.md) and gates: each field's default
    is its parameter's (estimation/params.py), through the conversion ``from_param`` names."""
    gyro_noise_density: float                   # rad/s/sqrt(Hz)
    accel_noise_density: float                  # m/s^2/sqrt(Hz)
    gyro_bias_walk: float                       # rad/s^2/sqrt(Hz): the bias's drift, walk and instability together
    accel_bias_walk: float                      # m/s^3/sqrt(Hz)
    gnss_antenna_frd_m: tuple = from_param("gnss_position_m", frd)
    gnss_error_sigma_m: tuple = from_param("gnss_error_sigma_m")    # the receiver's Gauss-Markov error (N, E, D)
    gnss_error_time_s: float = from_param("gnss_error_time_s")
    gnss_white_sigma_m: float = from_param("gnss_white_sigma_m")
    imu_frd_m: tuple = from_param("imu_position_m", frd)
    baro_frd_m: tuple = from_param("baro_position_m", frd)
    baro_noise_sigma_pa: float = from_param("baro_noise_sigma_pa")
    baro_drift_sigma_pa: float = from_param("baro_drift_sigma_pa")
    baro_drift_time_s: float = from_param("baro_drift_correlation_time_s")
    heading_sigma_rad: float = from_param("heading_sigma_deg", math.radians)
    mag_offsets_frd_t: tuple = from_param("mag_offsets_t", frd)     # the hard iron as calibrated
    declination_deg: float = from_param("mag_declination_deg")
    gate: float = from_param("innovation_gate")                    # on the normalised innovation squared, per update
    initial_sigma: tuple = (3.0, 0.5, 0.05, 1e-3, 0.05)   # p m, v m/s, attitude rad, b_g rad/s, b_a m/s^2 (per axis)
    gravity_mps2: float = G0                    # the model's (the node passes it)
    imu_rate_hz: float = from_param("imu_rate_hz")   # the white noise's bandwidth in the rates' covariance
    altitude_origin_m: float = 0.0


@dataclass
class Innovation:
    """One update's outcome: the innovation, its covariance's diagonal, the test ratio, taken or refused."""
    kind: str
    innovation: np.ndarray
    variance: np.ndarray
    test_ratio: float
    accepted: bool
    gate: float


@dataclass
class FilterCounters:
    """What the filter did and refused: predictions, updates taken and refused by kind, inputs refused."""
    predictions: int = 0
    accepted: dict = field(default_factory=dict)
    rejected: dict = field(default_factory=dict)
    refused_inputs: int = 0                     # non-finite or out-of-order samples


class NavFilter:
    """The filter of one vehicle: ``predict`` with each IMU sample, ``update_*`` with the others.  It aligns on the
    first GNSS fix (position and velocity) with the attitude levelled from the accelerometer and the heading from the
    magnetometer."""

    def __init__(self, config: FilterConfig = FilterConfig()):
        self.config = config
        c = config
        self._white_q = np.array([c.accel_noise_density, c.gyro_noise_density, c.gyro_bias_walk,
                                  c.accel_bias_walk]) ** 2
        self._gnss_q = np.square(np.asarray(c.gnss_error_sigma_m, float))
        self._baro_q = c.baro_drift_sigma_pa ** 2
        self._F, self._scratch = np.empty((ERROR_SIZE, ERROR_SIZE)), np.empty((ERROR_SIZE, ERROR_SIZE))
        self._dt, self._decay = None, None
        imu = np.asarray(c.imu_frd_m, float)     # the navigation point: the filter's p and v are the IMU's
        self._antenna = np.asarray(c.gnss_antenna_frd_m, float) - imu
        self._baro_arm = tuple((np.asarray(c.baro_frd_m, float) - imu).tolist())
        kernels.warm()
        self.counters = FilterCounters()
        self.reset()

    def reset(self):
        self.p, self.v = np.zeros(3), np.zeros(3)
        self.q = np.array([1.0, 0.0, 0.0, 0.0])
        self.bg, self.ba, self.bn, self.bp = np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(1)
        c = self.config
        self.P = np.diag(np.concatenate([np.repeat(np.square(c.initial_sigma), 3), np.square(c.gnss_error_sigma_m),
                                         [c.baro_drift_sigma_pa ** 2]]))
        self.t_s = None
        self.aligned = False
        self.heading_aligned = False         # the heading set from the field (at alignment or the first reading after)
        self.last_accel = None
        self.last_gyro = np.zeros(3)
        self.last_field = None
        self.last_innovations = {}

    # --- alignment --------------------------------------------------------------------------------------------
    def _level(self, accel_frd, field_frd=None):
        """Roll and pitch from the specific force (-g up: f = -R^T g), the heading from the field."""
        f = np.asarray(accel_frd, float)
        roll = math.atan2(-f[1], -f[2])
        pitch = math.atan2(f[0], math.hypot(f[1], f[2]))
        yaw = 0.0
        if field_frd is not None:
            yaw = self._heading_of(field_frd, roll, pitch)
            self.heading_aligned = True
        self.q = frames.quat_from_euler_zyx(roll, pitch, yaw)

    def _heading_of(self, field_frd, roll, pitch) -> float:
        """The heading of a field read in the body frame, its calibrated hard iron taken off and levelled by roll
        and pitch (tilt compensation, m_level = Ry(pitch) Rx(roll) m)."""
        m0, m1, m2 = (float(f) - float(o) for f, o in zip(field_frd, self.config.mag_offsets_frd_t))
        cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
        north = cp * m0 + sp * sr * m1 + sp * cr * m2
        east = cr * m1 - sr * m2
        return math.atan2(-east, north) + math.radians(self.config.declination_deg)

    # --- prediction -------------------------------------------------------------------------------------------
    def predict(self, t_s: float, accel_frd, gyro_frd) -> bool:
        """One IMU sample: the strapdown step over the time since the last one; False (counted) if refused."""
        a, w = np.asarray(accel_frd, float), np.asarray(gyro_frd, float)
        if not (math.isfinite(t_s) and a.shape == w.shape == (3,) and math.isfinite(sum(a.tolist()) + sum(w.tolist()))
                and (self.t_s is None or t_s > self.t_s)):
            self.counters.refused_inputs += 1
            return False
        self.last_accel, self.last_gyro = a, w
        if self.t_s is None or not self.aligned:
            self.t_s = t_s
            return True
        dt = min(t_s - self.t_s, 1.0)
        self.t_s = t_s
        if dt != self._dt:                      # the decays and their process noise, once per sample interval
            c = self.config
            phi_n, phi_p = math.exp(-dt / c.gnss_error_time_s), math.exp(-dt / c.baro_drift_time_s)
            self._dt, self._decay = dt, (phi_n, self._gnss_q * (1.0 - phi_n * phi_n), phi_p,
                                         self._baro_q * (1.0 - phi_p * phi_p))
        phi_n, q_n, phi_p, q_p = self._decay
        kernels.predict(self.p, self.v, self.q, self.bg, self.ba, self.bn, self.bp, self.P, a, w, dt,
                        self.config.gravity_mps2, self._white_q, phi_n, q_n, phi_p, q_p, self._F, self._scratch)
        self.counters.predictions += 1
        return True

    # --- updates ------------------------------------------------------------------------------------------------
    def _update(self, kind, y, H, R_meas) -> Innovation:
        dx, s_diag = np.empty(ERROR_SIZE), np.empty(len(y))
        ratio = float(kernels.kalman_update(self.P, H, y, R_meas, self.config.gate, dx, s_diag))
        ok = bool(math.isfinite(ratio) and ratio <= 1.0)
        result = Innovation(kind, y, s_diag, ratio, ok, self.config.gate)
        self.last_innovations[kind] = result
        counts = self.counters.accepted if ok else self.counters.rejected
        counts[kind] = counts.get(kind, 0) + 1
        if ok:
            kernels.inject(self.p, self.v, self.q, self.bg, self.ba, self.bn, self.bp, dx)
        return result

    def update_gnss(self, position_ned_m, velocity_ned_mps, position_sigma_m, velocity_sigma_mps):
        """A fix (the antenna's position, NED about home) and its velocity; position_sigma_m: (h, h, v).  The first
        fix aligns the filter.  None when refused as input (counted)."""
        z_p, z_v = np.asarray(position_ned_m, float), np.asarray(velocity_ned_mps, float)
        sig = np.broadcast_to(np.asarray(position_sigma_m, float), (3,))
        if not (z_p.shape == z_v.shape == (3,) and math.isfinite(float(z_p @ z_p + z_v @ z_v + sig @ sig))
                and float(sig.min()) > 0):
            self.counters.refused_inputs += 1
            return None
        if not self.aligned:
            if self.last_accel is None:
                return None
            self._level(self.last_accel, self.last_field)
            self.p = z_p - frames.quat_to_matrix(self.q) @ self._antenna
            self.v = z_v.copy()
            self.aligned = True
            return None
        H, y = np.empty((GNSS_ROWS, ERROR_SIZE)), np.empty(GNSS_ROWS)      # position rows, then velocity rows
        kernels.gnss_model(self.p, self.v, self.q, self.bn, self._antenna, self.last_gyro - self.bg, z_p, z_v, H, y)
        white = min(float(sig.min()), self.config.gnss_white_sigma_m)   # the correlated part is the b_n state's
        R_meas = np.diag(np.concatenate([np.full(3, white ** 2), np.full(3, velocity_sigma_mps ** 2)]))
        return self._update("gnss", y, H, R_meas)

    def reset_to_fix(self, position_ned_m, velocity_ned_mps):
        """Position and velocity set to a fix (the antenna's, as update_gnss takes it), the GNSS error state to zero,
        their covariance to the initial one and uncorrelated: after a jump the gate would refuse for ever."""
        R = frames.quat_to_matrix(self.q)
        self.p = np.asarray(position_ned_m, float) - R @ self._antenna
        self.v = np.asarray(velocity_ned_mps, float).copy()
        self.bn = np.zeros(3)
        c = self.config
        for block, sigma in ((P_, c.initial_sigma[0]), (V_, c.initial_sigma[1])):
            self.P[block, :] = 0.0
            self.P[:, block] = 0.0
            self.P[block, block] = np.eye(3) * sigma ** 2
        self.P[BN, :] = 0.0
        self.P[:, BN] = 0.0
        self.P[BN, BN] = np.diag(np.square(c.gnss_error_sigma_m))

    def update_pressure(self, pressure_pa):
        """A barometer reading: the ISA pressure at the barometer's altitude is the prediction; dp/dh = -p g / (R T)."""
        if not (math.isfinite(pressure_pa) and pressure_pa > 0) or not self.aligned:
            if not math.isfinite(pressure_pa) or pressure_pa <= 0:
                self.counters.refused_inputs += 1
            return None
        c = self.config
        w, x, y, z = self.q
        r = self._baro_arm                        # the barometer's depth: p_z + (R r)_z, R's third row
        depth = self.p[2] + 2 * (x * z - w * y) * r[0] + 2 * (y * z + w * x) * r[1] + (1 - 2 * (x * x + y * y)) * r[2]
        altitude = c.altitude_origin_m - float(depth)
        try:
            temperature, predicted = isa_temperature_pressure(altitude)
        except ValueError:
            return None
        dp_dh = -predicted * c.gravity_mps2 / (R_AIR * temperature)
        H = np.zeros((1, ERROR_SIZE))
        H[0, 2] = -dp_dh                         # altitude = h0 - z: dp/dz = -dp/dh
        H[0, BP] = 1.0
        return self._update("baro", np.array([pressure_pa - predicted - self.bp[0]]), H,
                            np.array([[c.baro_noise_sigma_pa ** 2]]))

    def update_heading(self, field_frd_t):
        """A magnetometer reading, used for the heading alone (a hard iron must not tilt the attitude)."""
        m = np.asarray(field_frd_t, float)
        if not (m.shape == (3,) and math.isfinite(float(m @ m)) and float(m @ m) > 0):
            self.counters.refused_inputs += 1
            return None
        self.last_field = m
        if not self.aligned:
            return None
        roll, pitch, yaw = frames.euler_zyx_from_quat(self.q)
        if not self.heading_aligned:              # aligned before the first field: the heading from this one
            self.q = frames.quat_from_euler_zyx(roll, pitch, self._heading_of(m, roll, pitch))
            self.heading_aligned = True
            return None
        y = (self._heading_of(m, roll, pitch) - yaw + math.pi) % (2 * math.pi) - math.pi
        w, x, yq, z = self.q
        H = np.zeros((1, ERROR_SIZE))            # a body-frame rotation dtheta turns the heading by (R dtheta)_z:
        H[0, TH] = (2 * (x * z - w * yq), 2 * (yq * z + w * x), 1 - 2 * (x * x + yq * yq))     # R's third row
        return self._update("heading", np.array([y]), H, np.array([[self.config.heading_sigma_rad ** 2]]))

    # --- what it knows ----------------------------------------------------------------------------------------
    @property
    def hull_position_ned_m(self) -> np.ndarray:
        """The hull centre's position: the navigation point (the IMU) less R r_imu."""
        return self.p - frames.quat_to_matrix(self.q) @ np.asarray(self.config.imu_frd_m, float)

    @property
    def position_sigma_m(self) -> np.ndarray:
        return np.sqrt(np.diag(self.P)[P_])

    @property
    def velocity_sigma_mps(self) -> np.ndarray:
        return np.sqrt(np.diag(self.P)[V_])

    @property
    def attitude_sigma_rad(self) -> np.ndarray:
        return np.sqrt(np.diag(self.P)[TH])
