"""The typed parameter set of the double-body model, its presets, and YAML loading with validation.

Every field carries its unit in its name and a source tag in its description: [P] the paper, [D] derived,
[L] literature, [A] assumed, [A, cal] assumed and calibrated on the paper's qualitative results
(see docs/model.md).  Fields set to ``None`` are derived from the others (see :class:`Derived`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Optional

import numpy as np

from .added_mass import lamb_factors_oblate, oblate_added_masses
from .aero import CoefficientTable, add_munk_moment, analytic_table, spline_coefficients
from .atmosphere import isa


MAX_MESSAGE_CHARS = 300          # a refusal quotes at most this much of what it was given


def bounded(text: str, limit: int = MAX_MESSAGE_CHARS) -> str:
    """text, or its first ``limit`` characters and how long it was: a refusal (or a log line, nodes/guard.py) never
    echoes unbounded input."""
    text = str(text)
    return text if len(text) <= limit else f"{text[:limit]}... ({len(text)} characters)"


class ParameterError(ValueError):
    """A parameter set that cannot describe a real aerostat; ``key`` names the offending parameter.  The message
    is bounded (``bounded``): it quotes what it was given, which may be anything."""

    def __init__(self, key: str, message: str):
        super().__init__(bounded(f"parameter {bounded(repr(key), 80)}: {message}"))
        self.key = key


def load_yaml(text: str):
    """A YAML document that a user gives (a model file, a spawn's resource_string, a wind file), as
    ``yaml.safe_load`` reads it, except that an alias (``*name``) is refused before anything is built (a few
    hundred bytes of nested aliases expand to gigabytes: the "billion laughs"), and that 1e6 is a number (YAML 1.2;
    YAML 1.1 reads a float without a dot as a string).  yaml.YAMLError for what it refuses."""
    import yaml

    return yaml.load(text, Loader=_user_loader())


_USER_LOADER = None


def _user_loader():
    global _USER_LOADER
    if _USER_LOADER is None:
        import re

        import yaml

        class UserLoader(yaml.SafeLoader):
            def compose_node(self, parent, index):
                if self.check_event(yaml.AliasEvent):
                    event = self.peek_event()
                    raise yaml.composer.ComposerError(None, None, "aliases (*name) are not accepted here",
                                                      event.start_mark)
                return super().compose_node(parent, index)

        UserLoader.add_implicit_resolver(
            "tag:yaml.org,2002:float", re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
            list("-+0123456789"))
        _USER_LOADER = UserLoader
    return _USER_LOADER


def _f(default, unit, doc, *, low=None, high=None, low_open=False, optional=False):
    return field(default=default, metadata=dict(unit=unit, doc=doc, low=low, high=high,
                                                 low_open=low_open, optional=optional))


@dataclass(frozen=True)
class AerostatParams:
    """Parameters of the saucer aerostat with an under-slung nacelle (defaults: preset ``demo_15m``)."""

    # --- environment -------------------------------------------------------------------------------
    altitude_m: float = _f(0.0, "m", "[A] flight altitude; sets the ISA density when air_density_kgpm3 is null",
                           low=-5000.0, high=80000.0)
    air_density_kgpm3: Optional[float] = _f(None, "kg/m^3", "[A] air density; null = ISA at altitude_m",
                                            low=0.0, low_open=True, high=2.0, optional=True)
    gravity_mps2: float = _f(9.80665, "m/s^2", "standard gravity", low=0.0, low_open=True, high=30.0)
    wind_ned_mps: tuple = _f((0.0, 0.0, 0.0), "m/s", "[P] constant wind in the earth frame (NED); paper: zero")

    # --- hull ----------------------------------------------------------------------------------------
    hull_semi_axis_a_m: float = _f(7.5, "m", "[P] equatorial semi-axis a (15 m diameter demo)",
                                   low=0.0, low_open=True, high=500.0)
    hull_semi_axis_c_m: float = _f(3.0, "m", "[A] polar semi-axis c (half thickness), c <= a",
                                   low=0.0, low_open=True, high=500.0)
    main_body_mass_kg: Optional[float] = _f(None, "kg", "[D] main-body mass mB; null = buoyancy equals the "
                                            "total weight: mB = rho Vol - mL", low=0.0, low_open=True,
                                            optional=True)
    hull_inertia_kgm2: Optional[tuple] = _f(None, "kg m^2", "[D] (Ixx, Iyy, Izz) of the main body; null = "
                                            "uniform solid oblate spheroid", optional=True)

    # --- nacelle and sling ---------------------------------------------------------------------------
    nacelle_mass_kg: float = _f(150.0, "kg", "[A] nacelle mass mL (paper's set: 150, 300, 600 kg)",
                                low=0.0, low_open=True)
    sling_length_m: float = _f(1.0, "m", "[A] sling length l (paper: 1, 5, 10 m)", low=0.0, low_open=True,
                               high=200.0)
    nacelle_diameter_m: float = _f(1.0, "m", "[A] nacelle ball diameter d_L", low=0.0, low_open=True, high=50.0)
    nacelle_drag_coefficient: float = _f(0.47, "-", "[A] nacelle sphere drag coefficient C_DL", low=0.0,
                                         high=5.0)

    # --- hull aerodynamics (docs/model.md §6.3) ---------------------------------------------------------------
    drag_coefficient_cd0: float = _f(0.20, "-", "[A, cal] zero-incidence drag CD0 on S_ref", low=0.0, high=5.0)
    normal_force_slope_per_rad: float = _f(2.0, "1/rad", "[A, cal] normal-force slope CN_alpha on S_ref",
                                           low=0.0, high=20.0)
    crossflow_drag_coefficient: float = _f(1.8, "-", "[A, cal] broadside drag CDc on S_ref", low=0.0, high=5.0)
    viscous_moment_slope_per_rad: float = _f(0.0, "1/rad", "[A, cal] viscous pitching-moment slope CM_alpha,v "
                                             "on Vol", low=-20.0, high=20.0)
    aero_table: Optional[CoefficientTable] = _f(None, "-", "a table (alpha_deg, cx, cz, cm) replacing the "
                                                "analytic curves; null = analytic", optional=True)
    munk_moment_in_added_mass: bool = _f(True, "-", "[A, cal] True: the Munk moment comes from the added-mass "
                                         "terms (Convention 1, docs/model.md §7.3); False: it is folded into CM")

    # --- rotational damping (docs/model.md §6.4) --------------------------------------------------------------
    k_omega0_nms_per_rad: float = _f(500.0, "N m s/rad", "[A, cal] still-air pitch/roll damping K_w0", low=0.0)
    k_omegav_nms2_per_radm: float = _f(1000.0, "N m s^2/(rad m)", "[A, cal] airspeed part K_wv", low=0.0)
    k_omega2_nms2_per_rad2: Optional[float] = _f(None, "N m s^2/rad^2", "[D] quadratic damping K_w2; null = "
                                                 "(4/15) rho C_Dn a^5", low=0.0, optional=True)
    damping_normal_drag_coefficient: float = _f(1.0, "-", "[A] C_Dn in the K_w2 estimate", low=0.0, high=5.0)
    k_r0_nms_per_rad: float = _f(100.0, "N m s/rad", "[A] yaw damping K_r0 (numerical)", low=0.0)

    # --- thrusters (docs/model.md §9) and their actuator model --------------------------------------------------
    thruster_arm_m: Optional[float] = _f(None, "m", "[A] radius rT of the thrusters; null = a (on the equator)",
                                         low=0.0, low_open=True, optional=True)
    thrust_max_n: float = _f(100.0, "N", "[A] largest thrust of one thruster", low=0.0, low_open=True)
    tilt_rate_limit_radps: float = _f(1.0, "rad/s", "[A] largest tilt rate of one thruster", low=0.0,
                                      low_open=True)
    thrust_time_constant_s: float = _f(0.2, "s", "[A] first-order lag of the thrust", low=0.0)

    # --- fault thresholds ------------------------------------------------------------------------------
    min_tension_n: float = _f(0.0, "N", "a tension at or below this is a slack cable (fault)")
    min_sling_lz_ratio: float = _f(0.05, "-", "lz/l at or below this is a sling near horizontal (fault)",
                                   low=0.0, low_open=True, high=1.0)

    def __post_init__(self):
        _validate(self)
        self.derived  # noqa: B018  (derive now, so an impossible combination fails at construction)

    @cached_property
    def derived(self) -> "Derived":
        return Derived.of(self)

    def replace(self, **changes) -> "AerostatParams":
        """A copy with some fields changed (validated)."""
        return from_mapping(changes, base=self)

    def to_mapping(self) -> dict:
        """Plain data (YAML-ready), the inverse of :func:`from_mapping`."""
        out = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, CoefficientTable):
                value = {k: list(getattr(value, k)) for k in ("alpha_deg", "cx", "cz", "cm")}
            elif isinstance(value, tuple):
                value = list(value)
            out[f.name] = value
        return out


@dataclass(frozen=True)
class Derived:
    """Quantities that follow from the parameters (docs/model.md §7, §8, §10, §12)."""

    density_kgpm3: float
    volume_m3: float
    s_ref_m2: float
    total_mass_kg: float
    main_body_mass_kg: float
    inertia_kgm2: tuple
    m11_kg: float
    m33_kg: float
    m44_kgm2: float
    lamb_k1: float
    lamb_k3: float
    lamb_k_rot: float
    suspension_point_m: tuple
    nacelle_area_m2: float
    thruster_arm_m: float
    k_omega2_nms2_per_rad2: float
    coefficient_table: CoefficientTable
    spline: np.ndarray = field(repr=False)

    @classmethod
    def of(cls, p: AerostatParams) -> "Derived":
        a, c = p.hull_semi_axis_a_m, p.hull_semi_axis_c_m
        rho = p.air_density_kgpm3 if p.air_density_kgpm3 is not None else isa(p.altitude_m).density_kgpm3
        volume = 4.0 / 3.0 * math.pi * a * a * c
        buoyant_mass = rho * volume
        if p.main_body_mass_kg is None:
            m_b = buoyant_mass - p.nacelle_mass_kg     # paper §3: buoyancy equals the weight of the whole
            if m_b <= 0.0:
                raise ParameterError(
                    "nacelle_mass_kg",
                    f"{p.nacelle_mass_kg} kg leaves no mass for the main body: the hull displaces only "
                    f"{buoyant_mass:.1f} kg of air (rho = {rho:.5f} kg/m^3, Vol = {volume:.1f} m^3)")
        else:
            m_b = p.main_body_mass_kg
        if p.hull_inertia_kgm2 is None:
            i_eq = m_b * (a * a + c * c) / 5.0             # uniform solid spheroid
            inertia = (i_eq, i_eq, 2.0 * m_b * a * a / 5.0)
        else:
            inertia = tuple(float(v) for v in p.hull_inertia_kgm2)
        k = lamb_factors_oblate(a, c)
        am = oblate_added_masses(a, c, rho)
        table = p.aero_table or analytic_table(p.drag_coefficient_cd0, p.normal_force_slope_per_rad,
                                               p.crossflow_drag_coefficient, p.viscous_moment_slope_per_rad)
        if not p.munk_moment_in_added_mass:
            table = add_munk_moment(table, k.k3 - k.k1)     # Convention 2 (§7.3)
        k_w2 = p.k_omega2_nms2_per_rad2
        if k_w2 is None:
            k_w2 = 4.0 / 15.0 * rho * p.damping_normal_drag_coefficient * a ** 5   # docs/model.md §6.4
        return cls(
            density_kgpm3=rho, volume_m3=volume, s_ref_m2=volume ** (2.0 / 3.0),
            total_mass_kg=m_b + p.nacelle_mass_kg, main_body_mass_kg=m_b, inertia_kgm2=inertia,
            m11_kg=am.m11_kg, m33_kg=am.m33_kg, m44_kgm2=am.m44_kgm2,
            lamb_k1=k.k1, lamb_k3=k.k3, lamb_k_rot=k.k_rot,
            suspension_point_m=(0.0, 0.0, c), nacelle_area_m2=math.pi * p.nacelle_diameter_m ** 2 / 4.0,
            thruster_arm_m=p.thruster_arm_m if p.thruster_arm_m is not None else a,
            k_omega2_nms2_per_rad2=k_w2, coefficient_table=table, spline=spline_coefficients(table),
        )


FIELDS = {f.name: f for f in dataclasses.fields(AerostatParams)}
_TRIPLES = ("wind_ned_mps", "hull_inertia_kgm2")


def _number(key, value):
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ParameterError(key, f"expected a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(key, f"must be finite, got {value}")
    return value


def _validate(p: AerostatParams):
    for name, f in FIELDS.items():
        value = getattr(p, name)
        meta = f.metadata
        if value is None:
            if not meta["optional"]:
                raise ParameterError(name, "may not be null")
            continue
        if name == "aero_table":
            if not isinstance(value, CoefficientTable):
                raise ParameterError(name, "expected a table with alpha_deg, cx, cz, cm")
            continue
        if name == "munk_moment_in_added_mass":
            if not isinstance(value, bool):
                raise ParameterError(name, f"expected true or false, got {value!r}")
            continue
        if name in _TRIPLES:
            if len(value) != 3:
                raise ParameterError(name, f"expected 3 values, got {len(value)}")
            values = [_number(name, v) for v in value]
            if name == "hull_inertia_kgm2":
                ixx, iyy, izz = values
                if min(values) <= 0:
                    raise ParameterError(name, f"moments of inertia must be positive, got {values}")
                if ixx + iyy < izz or iyy + izz < ixx or izz + ixx < iyy:
                    raise ParameterError(name, f"{values} violates the triangle inequality of a rigid body")
            continue
        v = _number(name, value)
        low, high = meta["low"], meta["high"]
        if low is not None and (v < low or (meta["low_open"] and v == low)):
            raise ParameterError(name, f"{v} {meta['unit']} is out of range: must be "
                                       f"{'>' if meta['low_open'] else '>='} {low}")
        if high is not None and v > high:
            raise ParameterError(name, f"{v} {meta['unit']} is out of range: must be <= {high}")
    if p.hull_semi_axis_c_m > p.hull_semi_axis_a_m:
        raise ParameterError("hull_semi_axis_c_m", f"{p.hull_semi_axis_c_m} m exceeds hull_semi_axis_a_m = "
                                                   f"{p.hull_semi_axis_a_m} m: the saucer hull is oblate "
                                                   "(thickness at most the diameter)")
    if p.sling_length_m > 10.0 * p.hull_semi_axis_a_m:
        raise ParameterError("sling_length_m", f"{p.sling_length_m} m is longer than ten hull radii "
                                               f"({10.0 * p.hull_semi_axis_a_m} m)")


def from_mapping(mapping: dict, base: Optional[AerostatParams] = None) -> AerostatParams:
    """Parameters from plain data: an optional ``preset`` key, then field overrides.

    An unknown key, a wrong type or an impossible value raises :class:`ParameterError` naming the key.
    """
    if not isinstance(mapping, dict):
        raise ParameterError("<root>", f"expected a mapping of parameter names to values, got {type(mapping).__name__}")
    mapping = dict(mapping)
    preset_name = mapping.pop("preset", None)
    if preset_name is not None:
        base = preset(preset_name)
    base = base or AerostatParams()
    changes = {}
    for key, value in mapping.items():
        if key not in FIELDS:
            raise ParameterError(key, f"unknown parameter; known: {', '.join(FIELDS)}")
        if key == "aero_table" and value is not None and not isinstance(value, CoefficientTable):
            try:
                value = CoefficientTable.from_mapping(value)
            except (ValueError, TypeError, AttributeError) as exc:
                raise ParameterError(key, str(exc)) from None
        elif key in _TRIPLES and value is not None:
            if not isinstance(value, (list, tuple, np.ndarray)):
                raise ParameterError(key, f"expected a list of 3 numbers, got {value!r}")
            value = tuple(value)
        changes[key] = value
    try:
        return dataclasses.replace(base, **changes)
    except ParameterError:
        raise
    except ValueError as exc:          # e.g. the Lamb factors of an impossible hull
        raise ParameterError(next(iter(changes), "<root>"), str(exc)) from None


def load_params(path) -> AerostatParams:
    """Parameters from a YAML file (see config/*.yaml for the format)."""
    import yaml

    text = Path(path).read_text()
    try:
        data = load_yaml(text) or {}
    except yaml.YAMLError as exc:
        raise ParameterError("<file>", f"{path} is not valid YAML: {exc}") from None
    return from_mapping(data)


# --- presets ---------------------------------------------------------------------------------------------

def _demo_15m() -> AerostatParams:
    """The paper's demo aerostat (docs/model.md §12): 15 m diameter, sea-level ISA, 150 kg nacelle on a 1 m sling."""
    return AerostatParams()


STRATOSPHERIC_ALTITUDE_M = 20_000.0


def _stratospheric() -> AerostatParams:
    """The demo hull's shape and masses flown at 20 km ISA (docs/model.md §18).

    Assumptions, stated: the same total mass (865.9 kg), nacelle (150 kg, 1 m ball, 1 m sling) and
    thickness ratio c/a = 0.4 as ``demo_15m``; the hull grows until buoyancy equals the total weight at
    rho(20 km) (a = 17.98 m, 36 m diameter).  Added masses, inertia, S_ref, Vol, K_w2 and the thruster arm
    follow from the geometry and rho.  The calibrated damping coefficients are scaled with their physical
    basis: K_w0 (a still-air fluid inertia effect) as rho a^5, K_wv (a strip-theory estimate) as rho a^4;
    K_r0 stays (numerical only).
    """
    demo = _demo_15m()
    d = demo.derived
    rho = isa(STRATOSPHERIC_ALTITUDE_M).density_kgpm3
    thickness_ratio = demo.hull_semi_axis_c_m / demo.hull_semi_axis_a_m
    a = (3.0 * d.total_mass_kg / (4.0 * math.pi * thickness_ratio * rho)) ** (1.0 / 3.0)
    rho_ratio, a_ratio = rho / d.density_kgpm3, a / demo.hull_semi_axis_a_m
    return demo.replace(
        altitude_m=STRATOSPHERIC_ALTITUDE_M,
        hull_semi_axis_a_m=a,
        hull_semi_axis_c_m=thickness_ratio * a,
        k_omega0_nms_per_rad=demo.k_omega0_nms_per_rad * rho_ratio * a_ratio ** 5,
        k_omegav_nms2_per_radm=demo.k_omegav_nms2_per_radm * rho_ratio * a_ratio ** 4,
    )


PRESETS = {"demo_15m": _demo_15m, "stratospheric": _stratospheric}


def preset(name: str) -> AerostatParams:
    """A named parameter set: ``demo_15m`` (default, the paper's demo) or ``stratospheric``."""
    try:
        return PRESETS[name]()
    except (KeyError, TypeError):
        raise ParameterError("preset", f"unknown preset {name!r}; known: {', '.join(PRESETS)}") from None
