"""N flights of one task stepped together (no ROS, no Gymnasium): their arrays, each episode's draw of conditions,
the action's meaning, and a control step through the compiled kernels (gym/kernels.py).  The single environment
is a batch of one and the vector environment a batch of N, so both run the same code (docs/gym.md)."""

from __future__ import annotations

import math
from dataclasses import fields, replace

import numpy as np

from aerostat_ros.energy.array import hull_array
from aerostat_ros.energy.battery import BC_CAPACITY_AH, BS_CHARGE_AH, BS_SIZE, BT_SIZE
from aerostat_ros.energy.propulsion import electrical_power_w
from aerostat_ros.energy.sun import NODE_SPACING_S, horizon_dip_rad, sun_table
from aerostat_ros.energy.system import (F_DISC_AREA_M2, R_SIZE, R_SOLAR_W, R_THRUST_CAP_N, R_THRUST_SCALE,
                                        SUN_TABLE_SPAN_S, battery_of, pack_figures)
from aerostat_ros.frames import ned_to_geodetic
from aerostat_ros.model import kernel
from aerostat_ros.model.atmosphere import isa_temperature_pressure
from aerostat_ros.model.allocation import REQUEST_SCALE_LIMIT, ZERO_THRUST_N, ConstrainedAllocator
from aerostat_ros.model.dynamics import Model, pack
from aerostat_ros.model.params import preset
from aerostat_ros.model.state import (POSITION, PSI, STATE_SIZE, TAU_L, TAU_M, TAU_N, TAU_X, TAU_Y, TAU_Z,
                                      WRENCH_SIZE, X_N, Y_E, Z_D)
from aerostat_ros.model.thrusters import THRUSTER_COUNT
from aerostat_ros.model.turbulence import (MAX_FILTER_STATES, REFERENCE_SPEED_FLOOR_MPS, DrydenTurbulence,
                                           filter_output, turbulence_axes_to_ned)
from aerostat_ros.studies.envelope import nacelle_mass_for_ratio

from . import kernels as K
from .task import TaskConfig

# the wrench actions' components (FRD), each in [-1, 1] of its reach: "wrench" asks L = M = 0 of the allocator
WRENCH_AXES = {"wrench": ("X", "Y", "Z", "N"), "wrench6": ("X", "Y", "Z", "L", "M", "N")}
WRENCH_INDEX = {"wrench": [TAU_X, TAU_Y, TAU_Z, TAU_N], "wrench6": [TAU_X, TAU_Y, TAU_Z, TAU_L, TAU_M, TAU_N]}
FAULT_NAMES = {kernel.OK: "", kernel.FAULT_NONFINITE_STATE: "non-finite state",
               kernel.FAULT_NONFINITE_INPUT: "non-finite input", kernel.FAULT_SLACK_CABLE: "slack cable",
               kernel.FAULT_SLING_HORIZONTAL: "sling horizontal"}
FAULT_LABELS = np.array([FAULT_NAMES.get(code, f"fault {code}") for code in range(max(FAULT_NAMES) + 1)],
                        dtype=object)            # indexed by a status code
ALIGN_TIMEOUT_S = 60.0                      # observe="estimate": the estimator must align within this at reset
PATH_ROWS = 5                               # a square circuit, closed
SECONDS_PER_DAY = 86400.0
# The allocator's projected-gradient iterations for a request it cannot meet: capped at 50 (the node's 2000 buys
# nothing here: on random wrench actions the residual at 50 iterations is within 1e-12 of the one at 2000)
ALLOCATION_ITERATIONS = 50


def observation_names(config: TaskConfig) -> tuple:
    """The observation's components in order (docs/gym.md gives each one's scale)."""
    names = ["target_x", "target_y", "target_z", "u", "v", "w", "sin_roll", "cos_roll", "sin_pitch", "cos_pitch",
             "sin_yaw", "cos_yaw", "p", "q", "r", "swing_x", "swing_y", "swing_rate_x", "swing_rate_y",
             "target_u", "target_v", "target_w"]
    names += [f"last_{a}" for a in action_names(config)]
    if config.wind_observation:
        names += ["wind_x", "wind_y", "wind_z"]
    if config.energy_observation:
        names += list(ENERGY_OBSERVATION)
    return tuple(names)


# energy_observation's components, after the others: the state of charge (0..1), the local mean solar time as an
# angle (a day round the circle: noon at (0, -1)), and the unit vector toward the sun, body frame (FRD)
ENERGY_OBSERVATION = ("state_of_charge", "sin_time_of_day", "cos_time_of_day", "sun_x", "sun_y", "sun_z")


def action_names(config: TaskConfig) -> tuple:
    if config.action_mode in WRENCH_AXES:
        return WRENCH_AXES[config.action_mode]
    return tuple(f"thrust_{i + 1}" for i in range(THRUSTER_COUNT)) + tuple(
        f"tilt_{i + 1}" for i in range(THRUSTER_COUNT))


def scaled_noise(sensor_config, scale: float):
    """A SensorConfig with every noise and sigma figure of every sensor times ``scale``."""
    parts = {}
    for name in ("imu", "gnss", "baro", "mag"):
        part = getattr(sensor_config, name)
        changes = {f.name: getattr(part, f.name) * scale for f in fields(part)
                   if ("noise" in f.name or "sigma" in f.name) and isinstance(getattr(part, f.name), float)}
        parts[name] = replace(part, **changes)
    return replace(sensor_config, **parts)


def wrench_reach(params) -> np.ndarray:
    """What one unit of each wrench action component asks (FRD; N and N m): X and Y the two thrusters that can push
    that way at full thrust, Z all four, L and M a pair at full thrust in opposite directions, N all four
    tangential, at the thruster arm."""
    f_max, arm = params.thrust_max_n, params.derived.thruster_arm_m
    return np.array([2.0 * f_max, 2.0 * f_max, 4.0 * f_max, 2.0 * f_max * arm, 2.0 * f_max * arm,
                     4.0 * f_max * arm])


class FlightBatch:
    """The state of N flights and what they do in one control step.  ``reset(j, rng)`` starts flight j's episode
    with conditions drawn from ``rng``; ``step(actions, active)`` advances the active flights and fills ``obs``,
    ``reward``, ``terminated``, ``truncated`` and the info arrays."""

    def __init__(self, config: TaskConfig, n: int):
        self.config = config
        self.n = int(n)
        # one flight: the kernels without threads (kernels.serial_twin: the process can fork after it)
        serial = self.n == 1
        self._advance_kernel = K.advance_serial if serial else K.advance
        self._power_kernel = K.power_batch_serial if serial else K.power_batch
        self._allocate_kernel = K.allocate_batch_serial if serial else K.allocate_batch
        self._observe_kernel = K.observe_serial if serial else K.observe
        self.base = preset(config.preset)
        self.model = Model(self.base)
        self.spline = self.model.spline
        self.dt = 1.0 / config.physics_rate_hz
        self.n_sub = config.steps_per_action
        self.control_dt = self.n_sub * self.dt
        self.n_act = len(action_names(config))
        self.obs_dim = len(observation_names(config))
        n, p = self.n, self.base
        self.x = np.zeros((n, STATE_SIZE))
        self.thrust = np.zeros((n, THRUSTER_COUNT))
        self.tilt = np.zeros((n, THRUSTER_COUNT))
        self.cmd_thrust = np.zeros((n, THRUSTER_COUNT))
        self.cmd_tilt = np.zeros((n, THRUSTER_COUNT))
        self.act = np.zeros((n, K.ACT_SIZE))
        self.prm = np.tile(self.model.packed, (n, 1))
        self.wind_mean = np.zeros((n, 3))
        self.gust = np.zeros((n, K.GUST_SIZE))
        self.turb_on = np.zeros(n, dtype=np.bool_)
        self.turb_state = np.zeros((n, 3, MAX_FILTER_STATES))
        self.turb_phi = np.zeros((n, 3, MAX_FILTER_STATES, MAX_FILTER_STATES))
        self.turb_root = np.zeros_like(self.turb_phi)
        self.turb_c = np.zeros((n, 3, MAX_FILTER_STATES))
        self.turb_axes = np.tile(np.eye(3), (n, 1, 1))
        self.turb_now = np.zeros((n, 3))
        self.noise_key = np.zeros(n, dtype=np.uint64)
        self.noise_counter = np.zeros(n, dtype=np.uint64)
        self.t_s = np.zeros(n)
        self.t_start_s = np.zeros(n)
        self.status = np.zeros(n, dtype=np.int64)
        self.power_sum = np.zeros(n)
        self.steps = np.zeros(n, dtype=np.int64)
        self.path_rows = np.zeros((n, PATH_ROWS, 3))
        self.path_cum = np.zeros((n, PATH_ROWS))
        self.path_info = np.zeros((n, 3))
        self.last_action = np.zeros((n, self.n_act))
        self.x_obs = np.zeros((n, STATE_SIZE))
        self.obs = np.zeros((n, self.obs_dim))
        self.reward = np.zeros(n)
        self.distance_m = np.zeros(n)
        self.outside = np.zeros(n, dtype=np.bool_)
        self.terminated = np.zeros(n, dtype=np.bool_)
        self.truncated = np.zeros(n, dtype=np.bool_)
        self.power_w = np.zeros(n)
        # the allocator's constants (one vehicle geometry) and each flight's last tilts
        self.allocator = ConstrainedAllocator(p, max_iterations=ALLOCATION_ITERATIONS)
        self.alloc_tilt = np.zeros((n, THRUSTER_COUNT))
        self.alloc_achieved = np.zeros((n, WRENCH_SIZE))
        a = self.allocator
        self.thrust_max = np.full(n, a.thrust_max_n)
        self.request_limit = np.full(n, REQUEST_SCALE_LIMIT * a.reach)
        f_max = p.thrust_max_n
        self.wrench_reach = wrench_reach(p)[WRENCH_INDEX.get(config.action_mode, [])]
        self.thrust_cap = np.full(n, math.inf)       # the energy left's cap on each thrust (energy=True)
        # the thrusters' electrical power (energy/propulsion.py), and all four's at full thrust in still air
        e = config.energy_params
        self.figures = pack_figures(e, self.model.params.derived.density_kgpm3, f_max)
        full_w = THRUSTER_COUNT * electrical_power_w(f_max, self.model.params.derived.density_kgpm3,
                                                     self.figures[F_DISC_AREA_M2], 0.0, e.chain_efficiency)
        self.power_fraction_per_w = 1.0 / full_w
        if config.energy:
            self._energy_arrays(e)
        # the sensors and the estimator, per flight (observe="estimate")
        estimating = config.observe == "estimate"
        self.record_x = np.zeros((n, self.n_sub if estimating else 0, STATE_SIZE))
        self.record_xd = np.zeros_like(self.record_x)
        self.record_t = np.zeros((n, self.n_sub if estimating else 0))
        self.sensors = [None] * n
        self.estimators = [None] * n
        self.aligned = np.ones(n, dtype=np.bool_)
        self.drawn = [None] * n        # each flight's episode conditions, for the info and the evaluation

    def _energy_arrays(self, e):
        """The power system of each flight (energy=True): one battery, array and air for all (the preset's hull at
        its altitude), each flight's charge, sun table and figures."""
        n, p = self.n, self.base
        self.battery_model = battery_of(e)
        self.array = hull_array(p.hull_semi_axis_a_m, p.hull_semi_axis_c_m, e.solar_array_coverage)
        self.air_temperature_k, self.air_pressure_pa = isa_temperature_pressure(p.altitude_m)
        self.dip_rad = horizon_dip_rad(p.altitude_m)
        self.battery_state = np.zeros((n, BS_SIZE))
        self.battery_tally = np.zeros((n, BT_SIZE))
        self.power_out = np.zeros((n, R_SIZE))
        self.power_work = np.zeros((n, K.POWER_WORK_SIZE))
        self.sun_frd = np.zeros((n, 3))
        self.inflow = np.zeros((n, THRUSTER_COUNT))
        nodes = int(math.ceil(SUN_TABLE_SPAN_S / NODE_SPACING_S)) + 1
        self.sun_unix = np.zeros((n, nodes))
        self.sun_enu = np.zeros((n, nodes, 3))
        self.sun_distance = np.ones((n, nodes))
        self.unix_start = np.zeros(n)
        self.unix_s = np.zeros(n)
        self.wanted_thrust = np.zeros((n, THRUSTER_COUNT))
        self.empty = np.zeros(n, dtype=np.bool_)

    def _tabulate_sun(self, j: int):
        """Flight j's sun table: an hour from its time now, where it is (as the sim's PowerSystem does)."""
        lat, lon, _ = ned_to_geodetic(self.x[j, POSITION], self.config.home_lat_deg, self.config.home_lon_deg,
                                      self.base.altitude_m)
        t = sun_table(float(self.unix_s[j]), SUN_TABLE_SPAN_S, lat, lon, self.base.altitude_m, self.air_pressure_pa,
                      self.air_temperature_k)
        self.sun_unix[j], self.sun_enu[j], self.sun_distance[j] = t.unix_s, t.enu, t.distance_au

    def _power(self, active):
        """The power system's step of the active flights at their state now, over the control step to come: the
        battery, the sun's direction, the thrust scale held over it and the allocator's cap."""
        self.unix_s[active] = (self.unix_start + self.t_s - self.t_start_s)[active]
        for j in np.flatnonzero(active & (self.unix_s > self.sun_unix[:, -1])):
            self._tabulate_sun(j)
        b, a = self.battery_model, self.array
        self._power_kernel(active, self.x, self.thrust, self.tilt, self.wanted_thrust, self.prm, self.figures,
                      a.direct_response, a.total_area_m2, a.normal_sum_frd, b.constants, b.soc_nodes, b.cell_v_nodes,
                      self.battery_state, self.battery_tally, self.sun_unix, self.sun_enu, self.sun_distance,
                      self.unix_s, self.dip_rad, self.air_pressure_pa, self.air_temperature_k, self.control_dt,
                      self.inflow, self.sun_frd, self.power_work, self.power_out)
        self.thrust_cap[active] = self.power_out[active, R_THRUST_CAP_N]
        self.empty[active] = self.battery_state[active, BS_CHARGE_AH] <= 0.0

    @property
    def state_of_charge(self) -> np.ndarray:
        """Each flight's battery, 0..1 (energy=True)."""
        return self.battery_state[:, BS_CHARGE_AH] / self.battery_model.constants[BC_CAPACITY_AH]

    @property
    def solar_w(self) -> np.ndarray:
        """Each flight's array power over the control step to come (energy=True)."""
        return self.power_out[:, R_SOLAR_W]

    # --- an episode's start -------------------------------------------------------------------------------------
    def reset(self, j: int, rng: np.random.Generator):
        """Flight j's new episode: its conditions drawn from rng (always the same number of draws, in one order:
        docs/gym.md), the vehicle at rest at its start, the actuators idle."""
        c, r = self.config, self.config.randomization
        u = rng.random(16)
        key = int(rng.integers(0, 2 ** 63))
        sensor_seed = int(rng.integers(0, 2 ** 31))

        def pick(bounds, k):
            return bounds[0] + u[k] * (bounds[1] - bounds[0])

        params = self.base
        if r.mass_ratio is not None:
            params = params.replace(nacelle_mass_kg=nacelle_mass_for_ratio(params, pick(r.mass_ratio, 0)))
        self.prm[j] = pack(params)
        speed, to_rad = pick(r.wind_speed_mps, 1), 2.0 * math.pi * u[2]
        mean = np.array([speed * math.cos(to_rad), speed * math.sin(to_rad), 0.0])
        self.wind_mean[j] = mean
        v_ref = max(speed, REFERENCE_SPEED_FLOOR_MPS)
        self.noise_key[j] = np.uint64(key)
        self.noise_counter[j] = np.uint64(0)
        sigma = pick(r.turbulence_sigma_mps, 3)
        self.turb_on[j] = sigma > 0.0
        self.turb_now[j] = 0.0
        self.turb_state[j] = 0.0
        if sigma > 0.0:
            scale = pick(r.turbulence_scale_m, 4)
            turb = DrydenTurbulence((sigma,) * 3, (scale,) * 3, v_ref, self.control_dt,
                                    averaging_length_m=2.0 * params.hull_semi_axis_a_m)
            self.turb_phi[j], self.turb_root[j], self.turb_c[j] = turb.phi, turb.root, turb.c
            self.turb_axes[j] = turbulence_axes_to_ned(mean)
            normals = np.empty(3 * MAX_FILTER_STATES + 1)
            self.noise_counter[j] = K.fill_normals(self.noise_key[j], self.noise_counter[j], normals)
            self.turb_state[j] = turb.stationary_state(normals[:3 * MAX_FILTER_STATES])
            filter_output(self.turb_state[j], self.turb_c[j], self.turb_axes[j], self.turb_now[j])
        amplitude = pick(r.gust_amplitude_mps, 5)
        gust_to = 2.0 * math.pi * u[8]
        self.gust[j] = (pick((0.0, c.episode_s), 7), pick(r.gust_length_m, 6) / v_ref, amplitude,
                        math.cos(gust_to), math.sin(gust_to), 0.0)
        # the start: offset in a direction drawn on the sphere, the heading drawn or north
        radius, azimuth, z = pick(r.start_offset_m, 9), 2.0 * math.pi * u[10], 2.0 * u[11] - 1.0
        horizontal = math.sqrt(max(1.0 - z * z, 0.0))
        x = np.zeros(STATE_SIZE)
        x[X_N], x[Y_E], x[Z_D] = (radius * horizontal * math.cos(azimuth), radius * horizontal * math.sin(azimuth),
                                  radius * z)
        x[PSI] = (2.0 * u[12] - 1.0) * math.pi if r.start_heading else 0.0
        self.x[j] = x
        self._path(j, 2.0 * math.pi * u[13])
        self.thrust[j] = self.tilt[j] = self.cmd_thrust[j] = self.cmd_tilt[j] = self.alloc_tilt[j] = 0.0
        decay = math.exp(-self.dt / params.thrust_time_constant_s) if params.thrust_time_constant_s > 0 else 0.0
        self.act[j] = (params.thrust_max_n, decay, params.tilt_rate_limit_radps * self.dt,
                       params.derived.thruster_arm_m)
        self.t_s[j] = self.t_start_s[j] = 0.0
        self.steps[j] = 0
        self.status[j] = kernel.OK
        self.power_sum[j] = 0.0
        self.last_action[j] = 0.0
        self._hold_wind(j)
        noise = pick(r.sensor_noise_scale, 14)
        delay_h = pick(r.start_delay_h, 15)
        drawn = dict(mass_ratio=params.nacelle_mass_kg / params.derived.main_body_mass_kg, wind_speed_mps=speed,
                     wind_to_deg=math.degrees(to_rad) % 360.0, turbulence_sigma_mps=sigma,
                     gust_amplitude_mps=amplitude, start_offset_m=radius, sensor_noise_scale=noise)
        if c.energy:
            drawn["start_delay_h"] = delay_h
        self.drawn[j] = {k: float(v) for k, v in drawn.items()}
        self.thrust_cap[j] = math.inf
        if self.config.observe == "estimate":
            self._start_estimator(j, params, sensor_seed, noise)
        only = np.arange(self.n) == j
        if c.energy:
            e = c.energy_params
            self.unix_start[j] = e.start_unix_s + 3600.0 * delay_h
            self.unix_s[j] = self.unix_start[j]
            self._tabulate_sun(j)
            self.battery_state[j] = (self.battery_model.constants[BC_CAPACITY_AH] * e.battery_initial_soc, 0.0)
            self.wanted_thrust[j] = 0.0
            self._power(only)
        self.terminated[j] = self.truncated[j] = False
        self._observe(only)

    def _path(self, j: int, heading_rad: float):
        """Station keeping: the station at the origin.  Path following: a square of path_side_m from the origin,
        its first leg along heading_rad, flown clockwise at path_speed_mps, round and round."""
        c = self.config
        rows = np.zeros((PATH_ROWS, 3))
        if c.task == "path_following":
            s = c.path_side_m
            ahead = np.array([math.cos(heading_rad), math.sin(heading_rad), 0.0])
            right = np.array([-math.sin(heading_rad), math.cos(heading_rad), 0.0])
            rows[:] = [0.0 * ahead, s * ahead, s * (ahead + right), s * right, 0.0 * ahead]
            cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(rows, axis=0), axis=1))])
            self.path_info[j] = (cum[-1], c.path_speed_mps, PATH_ROWS)
        else:
            cum = np.zeros(PATH_ROWS)
            self.path_info[j] = (0.0, 0.0, 1)
        self.path_rows[j], self.path_cum[j] = rows, cum

    def _hold_wind(self, j: int):
        """prm's wind: the wind acting on flight j now (the outputs and the wind observation read it)."""
        g = K.gust_speed(self.gust[j], self.t_s[j])
        self.prm[j, kernel.P_WIND_N:kernel.P_WIND_D + 1] = (self.wind_mean[j] + self.turb_now[j]
                                                           + g * self.gust[j, K.G_DN:K.G_DD + 1])
        self.prm[j, kernel.P_WIND_AN:kernel.P_WIND_AD + 1] = 0.0

    def _start_estimator(self, j, params, seed, noise_scale):
        """The flight's sensors and estimator, and the physics run with the thrusters idle until the estimator is
        aligned (the episode's clock starts there)."""
        from aerostat_ros.estimation.ekf import FilterConfig
        from aerostat_ros.estimation.estimator import Estimator
        from aerostat_ros.sensors.suite import SensorConfig, SensorSuite

        sensor_config = scaled_noise(SensorConfig(seed=seed), noise_scale)
        self.sensors[j] = SensorSuite(sensor_config, params.altitude_m, params.gravity_mps2)
        self.estimators[j] = Estimator(FilterConfig(gravity_mps2=params.gravity_mps2,
                                                    altitude_origin_m=params.altitude_m,
                                                    imu_rate_hz=sensor_config.imu.rate_hz))
        only = np.arange(self.n) == j
        self.aligned[j] = False
        while not self.aligned[j]:
            if self.t_s[j] > ALIGN_TIMEOUT_S or self.status[j] != kernel.OK:
                raise RuntimeError(f"the estimator did not align within {ALIGN_TIMEOUT_S:g} s at reset "
                                   f"(flight {j}: {FAULT_NAMES.get(int(self.status[j]), 'fault')})")
            self._advance(only)
            self._estimate(j)
        self.t_start_s[j] = self.t_s[j]
        self.gust[j, K.G_START] += self.t_s[j]
        self.power_sum[j] = 0.0

    # --- a control step ---------------------------------------------------------------------------------------
    def commands(self, actions: np.ndarray, active: np.ndarray):
        """The thruster commands of the active flights' actions (each component in [-1, 1]): a wrench through the
        constrained allocator (X, Y, Z, N times their reach and L = M = 0, or all six), or thrusts
        (-1..1 -> 0..f_max) and tilts
        (-1..1 -> -pi..pi)."""
        if self.config.action_mode in WRENCH_INDEX:
            requests = np.zeros((self.n, WRENCH_SIZE))
            requests[:, WRENCH_INDEX[self.config.action_mode]] = actions * self.wrench_reach
            a = self.allocator
            radius = np.where(a.failed[None, :], 0.0, np.minimum(a.thrust_max_n, self.thrust_cap)[:, None])
            self._allocate_kernel(active, requests, self.alloc_tilt, radius, a.thruster_weights, a.B, a.B_pinv, a.Q,
                             a.lipschitz, self.thrust_max, ZERO_THRUST_N, self.request_limit,
                             a.tilt_rate_limit_radps * self.control_dt, a.max_iterations, a.arm_m,
                             self.cmd_thrust, self.cmd_tilt, self.alloc_achieved)
            self.alloc_tilt[active] = self.cmd_tilt[active]
        else:
            f_max = self.act[:, K.A_FMAX:K.A_FMAX + 1]
            self.cmd_thrust[active] = ((actions[:, :THRUSTER_COUNT] + 1.0) * 0.5 * f_max)[active]
            self.cmd_tilt[active] = (actions[:, THRUSTER_COUNT:] * math.pi)[active]

    def step(self, actions: np.ndarray, active: np.ndarray):
        """One control step of the active flights with actions (n, n_act), checked finite and within [-1, 1].  With
        energy, the thrusts are those the last power step allows, and the power system steps at the end, over the
        next control step (as the sim's engine steps it at power_rate_hz)."""
        c = self.config
        self.commands(actions, active)
        if c.energy:
            self.wanted_thrust[active] = self.cmd_thrust[active]
            self.cmd_thrust[active] *= self.power_out[active, R_THRUST_SCALE][:, None]
        self.last_action[active] = actions[active]
        self._advance(active)
        self.steps[active] += 1
        if c.observe == "estimate":
            for j in np.flatnonzero(active):
                self._estimate(j)
        if c.energy:
            self._power(active & (self.status == kernel.OK))
        self._observe(active)
        faulted = self.status != kernel.OK
        done = active & (faulted | self.outside | (self.empty if c.energy else False))
        self.terminated[active] = done[active]
        self.reward[done] -= self.config.termination_penalty
        self.truncated[active] = (active & ~done & (self.steps >= self.config.max_steps))[active]

    def _advance(self, active):
        self._advance_kernel(active, self.x, self.thrust, self.tilt, self.cmd_thrust, self.cmd_tilt, self.act, self.prm,
                  self.spline, self.dt, self.n_sub, self.wind_mean, self.gust, self.turb_on, self.turb_state,
                  self.turb_phi, self.turb_root, self.turb_c, self.turb_axes, self.turb_now, self.noise_key,
                  self.noise_counter, self.t_s, self.status, self.figures, self.power_sum, self.record_x,
                  self.record_xd, self.record_t)

    def _estimate(self, j: int):
        """Flight j's sensors sampled at the physics steps they fall due, their readings fused, and its observed
        state the estimate (the nacelle's swing, which the vehicle measures at its sling, the truth's)."""
        from aerostat_ros.sim.closed_loop import state_of_estimate

        suite, estimator = self.sensors[j], self.estimators[j]
        for k in range(self.record_t.shape[1]):
            t = float(self.record_t[j, k])
            if suite.next_due_s <= t + 1e-9:
                suite.sample(t, self.record_x[j, k], lambda k=k: self.record_xd[j, k])
        for sensor, reading in suite.take_ready(float(self.t_s[j])):
            estimator.add(sensor, reading)
        estimate = estimator.estimate()
        self.aligned[j] = estimate is not None
        self.x_obs[j] = state_of_estimate(estimate, self.x[j]) if estimate is not None else self.x[j]

    def _observe(self, active):
        c = self.config
        if c.observe == "truth":
            self.x_obs[active] = self.x[active]
        which = np.flatnonzero(active)
        self._observe_kernel(which, self.x_obs, self.x, self.prm, self.path_rows, self.path_cum, self.path_info,
                  self.t_s - self.t_start_s, self.last_action, c.wind_observation, self.prm, c.radius_m, c.cliff,
                  c.half_life_m, c.fence_m, c.power_weight, self.power_fraction_per_w, self.power_sum,
                  self.n_sub, self.obs, self.reward, self.distance_m, self.outside)
        self.power_w[which] = self.power_sum[which] / self.n_sub
        if c.energy_observation:
            first = self.obs_dim - len(ENERGY_OBSERVATION)
            local_s = self.unix_s[which] + c.home_lon_deg / 360.0 * SECONDS_PER_DAY
            angle = 2.0 * math.pi * (local_s % SECONDS_PER_DAY) / SECONDS_PER_DAY
            self.obs[which, first] = self.state_of_charge[which]
            self.obs[which, first + 1] = np.sin(angle)
            self.obs[which, first + 2] = np.cos(angle)
            self.obs[which, first + 3:first + 6] = self.sun_frd[which]

    def fault_names(self) -> np.ndarray:
        """Each flight's fault as words ('' for none; 'battery empty' where that ended it)."""
        names = FAULT_LABELS[self.status]
        if self.config.energy:
            names = np.where((self.status == kernel.OK) & self.empty, "battery empty", names).astype(object)
        return names


def warm():
    """Compile (or load) the batch's kernels, parallel and serial: two flights and one, with the energy models,
    reset and stepped once with the wrench action."""
    for n in (2, 1):
        batch = FlightBatch(TaskConfig(energy=True), n)
        rng = np.random.default_rng(0)
        for j in range(batch.n):
            batch.reset(j, rng)
        batch.step(np.zeros((batch.n, batch.n_act)), np.ones(batch.n, dtype=np.bool_))
