"""The vehicle's sensors together (docs/sensors.md §8): each sampled on sim time at its own rate, from its own
random stream (seeded, so a run repeats bit for bit whatever the wall clock does), its faults applied, and its
readings queued until they are due out (a GNSS fix after its latency).  The engine calls ``sample`` when
``next_due_s`` is reached; the node takes the readings with ``take_ready``."""

from __future__ import annotations

import math
from functools import lru_cache
from dataclasses import dataclass, field, fields, replace

import numpy as np

from aerostat_ros.param import defaults_from, from_param

from .baro import Baro, BaroParams
from .faults import FaultKind, SensorFault, stuck_at, with_offset
from .gnss import Gnss, GnssParams
from .imu import Imu, ImuParams
from .kernels import warm
from .mag import Mag, MagParams
from .params import PARAMS
from .truth import Truth

SENSORS = ("imu", "gnss", "baro", "mag")
SEED_DOMAIN = 0x5E5        # the sensors' streams differ from the turbulence's of the same seed


@dataclass(frozen=True)
@defaults_from(PARAMS)
class SensorConfig:
    """Every sensor's figures, which are on, the home position and the seed (home and the seed's defaults are their
    parameters', sensors/params.py)."""
    imu: ImuParams = ImuParams()
    gnss: GnssParams = GnssParams()
    baro: BaroParams = BaroParams()
    mag: MagParams = MagParams()
    enabled: tuple = SENSORS
    home_lat_deg: float
    home_lon_deg: float
    seed: int = from_param("sensor_seed")


@dataclass
class SensorCounters:
    """What one sensor did, for /diagnostics."""
    samples: int = 0           # readings its model made
    dropped: int = 0           # withheld by a dropout
    invalid: int = 0           # withheld because a value was not finite (the model's state or a fault)
    faults: int = 0            # faults injected


@lru_cache(maxsize=None)
def _field_names(cls) -> tuple:
    return tuple(f.name for f in fields(cls))


def finite(reading) -> bool:
    """Every number of a reading finite."""
    for name in _field_names(type(reading)):
        v = getattr(reading, name)
        if isinstance(v, np.ndarray):
            if not math.isfinite(v.sum()):         # a NaN or an infinity anywhere makes the sum one
                return False
        elif isinstance(v, float) and not math.isfinite(v):
            return False
    return True


@dataclass
class _Channel:
    model: object
    period_s: float
    next_due_s: float = 0.0
    fault: SensorFault | None = None
    last_good: object = None
    counters: SensorCounters = field(default_factory=SensorCounters)


class SensorSuite:
    """The sensors of one vehicle whose NED origin is at altitude_origin_m above mean sea level."""

    def __init__(self, config: SensorConfig, altitude_origin_m: float, gravity_mps2: float, t_s: float = 0.0):
        self.altitude_origin_m, self.gravity_mps2 = altitude_origin_m, gravity_mps2
        self.config = config
        warm()                                 # the compiled kernels ready before the first sample
        self.reset(t_s)

    def reset(self, t_s: float = 0.0):
        """Every sensor as new from its seed, first samples at t_s, no faults, an empty queue."""
        c = self.config
        rngs = [np.random.default_rng(s) for s in np.random.SeedSequence((SEED_DOMAIN, c.seed)).spawn(len(SENSORS))]
        models = {"imu": Imu(c.imu, rngs[0]), "gnss": Gnss(c.gnss, rngs[1], c.home_lat_deg, c.home_lon_deg),
                  "baro": Baro(c.baro, rngs[2]),
                  "mag": Mag(c.mag, rngs[3], c.home_lat_deg, self.altitude_origin_m)}
        old = getattr(self, "channels", {})
        self.channels = {name: _Channel(models[name], 1.0 / getattr(c, name).rate_hz, t_s,
                                        counters=old[name].counters if name in old else SensorCounters())
                         for name in SENSORS}
        self.queue = []

    def configure(self, config: SensorConfig, t_s: float):
        """New figures, rates or sensors on; each model's error state carries on (a new seed or home: reset)."""
        old = self.config
        self.config = config
        if (config.seed, config.home_lat_deg, config.home_lon_deg) != (old.seed, old.home_lat_deg, old.home_lon_deg):
            self.reset(t_s)
            return
        for name, ch in self.channels.items():
            params = getattr(config, name)
            if params != getattr(old, name):
                ch.model.configure(params)
                ch.period_s = 1.0 / params.rate_hz
                ch.next_due_s = min(ch.next_due_s, t_s + ch.period_s)
            if name in config.enabled and name not in old.enabled:
                ch.next_due_s = t_s

    # --- faults -------------------------------------------------------------------------------------------
    def inject(self, fault: SensorFault):
        ch = self.channels[fault.sensor]
        ch.fault = fault
        ch.counters.faults += 1

    def clear(self, sensor: str):
        self.channels[sensor].fault = None

    def fault_of(self, sensor: str, t_s: float) -> SensorFault | None:
        """The sensor's fault if it acts at t_s."""
        f = self.channels[sensor].fault
        return f if f is not None and f.active(t_s) else None

    # --- sampling -----------------------------------------------------------------------------------------
    @property
    def next_due_s(self) -> float:
        """When the next sensor is due (inf with every sensor off)."""
        return min((self.channels[n].next_due_s for n in self.config.enabled), default=math.inf)

    def sample(self, t_s: float, x, derivative) -> int:
        """Sample every sensor due at t_s (x: the state; derivative(): its derivative, asked only for the IMU);
        returns how many readings were queued."""
        due = [n for n in self.config.enabled if self.channels[n].next_due_s <= t_s + 1e-9]
        if not due:
            return 0
        if not math.isfinite(x.sum()):                # a state the models cannot read: every reading withheld
            for name in due:
                self._advance(self.channels[name], t_s)
                self.channels[name].counters.samples += 1
                self.channels[name].counters.invalid += 1
            return 0
        x_dot = x * 0.0
        if "imu" in due:
            try:
                x_dot = derivative()
            except Exception:       # noqa: BLE001 - a model fault: the IMU reading is withheld as invalid
                x_dot = np.full_like(x, np.nan)
        truth = Truth.of_state(t_s, x, x_dot, self.altitude_origin_m, self.gravity_mps2)
        queued = 0
        for name in due:
            ch = self.channels[name]
            self._advance(ch, t_s)
            queued += self._read(name, ch, truth)
        return queued

    @staticmethod
    def _advance(ch: _Channel, t_s: float):
        ch.next_due_s += ch.period_s
        if ch.next_due_s <= t_s:                       # a slower rate than the clock has kept: start from now
            ch.next_due_s = t_s + ch.period_s

    def _read(self, name, ch: _Channel, truth: Truth) -> int:
        try:
            reading = ch.model.sample(truth)
        except (ValueError, FloatingPointError):       # e.g. an altitude outside the atmosphere
            reading = None
        ch.counters.samples += 1
        if reading is None or not finite(reading):
            ch.counters.invalid += 1
            return 0
        fault = self.fault_of(name, truth.t_s)
        if fault is not None:
            if fault.kind is FaultKind.DROPOUT:
                ch.counters.dropped += 1
                return 0
            if fault.kind is FaultKind.STUCK:
                reading = stuck_at(reading, ch.last_good) if ch.last_good is not None else reading
            else:
                reading = with_offset(name, reading, fault.offset, (self.config.home_lat_deg,
                                                                     self.config.home_lon_deg, self.altitude_origin_m))
                if not finite(reading):
                    ch.counters.invalid += 1
                    return 0
        if fault is None or fault.kind is not FaultKind.STUCK:
            ch.last_good = reading
        self.queue.append((name, reading))
        return 1

    def take_ready(self, t_s: float) -> list:
        """The queued readings due out by t_s, as (sensor, reading), oldest first."""
        ready = [(n, r) for n, r in self.queue if getattr(r, "ready_s", r.t_s) <= t_s + 1e-9]
        if ready:
            self.queue = [(n, r) for n, r in self.queue if getattr(r, "ready_s", r.t_s) > t_s + 1e-9]
        return ready

    def counters(self, sensor: str) -> SensorCounters:
        return self.channels[sensor].counters


def with_sensor(config: SensorConfig, sensor: str, **changes) -> SensorConfig:
    """The configuration with one sensor's figures changed (e.g. ``with_sensor(c, "imu", rate_hz=200.0)``)."""
    return replace(config, **{sensor: replace(getattr(config, sensor), **changes)})
