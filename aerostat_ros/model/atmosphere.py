"""ISA atmosphere, through the `ambiance` package (ICAO standard atmosphere 1993)."""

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
