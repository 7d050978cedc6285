"""ISA atmosphere, through the `ambiance` package (ICAO standard atmosphere 1993)."""

import math
from dataclasses import dataclass

ISA_MAX_ALTITUDE_M = 81_020.0  # upper limit of ambiance's model
ISA_MIN_ALTITUDE_M = -5_004.0


@dataclass(frozen=True)
class AirState:
    """The ISA air at an altitude: density, temperature, pressure."""
    altitude_m: float
    density_kgpm3: float
    temperature_k: float
    pressure_pa: float


def isa(altitude_m: float) -> AirState:
    """ISA density, temperature and pressure at a geometric altitude (m)."""
    from ambiance import Atmosphere  # imported here: it costs ~0.5 s and only parameter building needs it

    if not (ISA_MIN_ALTITUDE_M <= altitude_m <= ISA_MAX_ALTITUDE_M):
        raise ValueError(
            f"altitude_m = {altitude_m} is outside the ISA model range "
            f"[{ISA_MIN_ALTITUDE_M}, {ISA_MAX_ALTITUDE_M}] m"
        )
    atm = Atmosphere(altitude_m)
    return AirState(
        altitude_m=float(altitude_m),
        density_kgpm3=float(atm.density[0]),
        temperature_k=float(atm.temperature[0]),
        pressure_pa=float(atm.pressure[0]),
    )


# --- the same atmosphere in closed form, cheap enough for a barometer sampled at tens of hertz ------------------
R_AIR = 287.05287               # specific gas constant of dry air, J/(kg K) (ICAO)
G0 = 9.80665                    # m/s^2
EARTH_RADIUS_M = 6_356_766.0    # the radius that converts geometric to geopotential altitude (ICAO)
# ICAO layers below 71 km: base geopotential altitude (m), base temperature (K), lapse rate (K/m)
_LAYERS = ((-5_000.0, 320.65, -0.0065), (11_000.0, 216.65, 0.0), (20_000.0, 216.65, 0.001),
           (32_000.0, 228.65, 0.0028), (47_000.0, 270.65, 0.0), (51_000.0, 270.65, -0.0028),
           (71_000.0, 214.65, -0.002))
CLOSED_FORM_MAX_ALTITUDE_M = 80_000.0


def _layer_base_pressures():
    p = [101_325.0 * (320.65 / 288.15) ** (G0 / (R_AIR * 0.0065))]      # at -5 km, from sea level's 101325 Pa
    for (h0, t0, lapse), (h1, _, _) in zip(_LAYERS, _LAYERS[1:]):
        p.append(_pressure_in_layer(p[-1], t0, lapse, h1 - h0))
    return tuple(p)


def _pressure_in_layer(p0, t0, lapse, dh):
    if lapse == 0.0:
        return p0 * math.exp(-G0 * dh / (R_AIR * t0))                       # isothermal: p0 exp(-g0 dH / (R T))
    return p0 * (1.0 + lapse * dh / t0) ** (-G0 / (R_AIR * lapse))          # p0 (T / T0)^(-g0 / (R L))


def geopotential_altitude_m(altitude_m: float) -> float:
    """H = r h / (r + h)."""
    return EARTH_RADIUS_M * altitude_m / (EARTH_RADIUS_M + altitude_m)


def isa_temperature_pressure(altitude_m: float) -> tuple:
    """(temperature K, pressure Pa) of the ISA at a geometric altitude, -5 km to 80 km, in closed form (layer by
    layer: linear temperature in geopotential altitude, hydrostatic pressure)."""
    if not (ISA_MIN_ALTITUDE_M <= altitude_m <= CLOSED_FORM_MAX_ALTITUDE_M):
        raise ValueError(f"altitude_m = {altitude_m} is outside [{ISA_MIN_ALTITUDE_M}, "
                         f"{CLOSED_FORM_MAX_ALTITUDE_M}] m")
    h = geopotential_altitude_m(altitude_m)
    i = len(_LAYERS) - 1
    while i > 0 and h < _LAYERS[i][0]:
        i -= 1
    h0, t0, lapse = _LAYERS[i]
    return t0 + lapse * (h - h0), _pressure_in_layer(_BASE_PRESSURES[i], t0, lapse, h - h0)


_BASE_PRESSURES = _layer_base_pressures()
