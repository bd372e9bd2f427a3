"""International Standard Atmosphere (ISO 2533 / US 1976), troposphere only (0-11 km geopotential).

The paper evaluates rho "as a function of altitude" (eq. 8) without naming a model; ISA is the usual
choice and gives rho = 1.1687 kg/m^3 at the cruise altitude of 1600 ft (487.68 m).
"""

from __future__ import annotations

SEA_LEVEL_TEMPERATURE_K = 288.15
SEA_LEVEL_PRESSURE_PA = 101325.0
LAPSE_RATE_KPM = 0.0065            # K/m, troposphere
GAS_CONSTANT_JPKGK = 287.05287     # specific gas constant of dry air, J/(kg K)
STANDARD_GRAVITY_MPS2 = 9.80665    # g0, also the g of eq. 18
TROPOPAUSE_M = 11000.0


def temperature_K(altitude_m: float) -> float:
    """ISA temperature (K) at geopotential altitude ``altitude_m`` (m)."""
    _check(altitude_m)
    return SEA_LEVEL_TEMPERATURE_K - LAPSE_RATE_KPM * altitude_m


def pressure_Pa(altitude_m: float) -> float:
    """ISA static pressure (Pa)."""
    exponent = STANDARD_GRAVITY_MPS2 / (GAS_CONSTANT_JPKGK * LAPSE_RATE_KPM)
    return SEA_LEVEL_PRESSURE_PA * (temperature_K(altitude_m) / SEA_LEVEL_TEMPERATURE_K) ** exponent


def density_kgpm3(altitude_m: float) -> float:
    """ISA air density (kg/m^3): rho = p / (R T)."""
    _check(altitude_m)
    return density_expression(altitude_m)


def density_expression(altitude_m):
    """The ISA density formula without the range check, for CasADi expressions (altitude bounded by the
    caller's NLP bounds) and arrays."""
    T = SEA_LEVEL_TEMPERATURE_K - LAPSE_RATE_KPM * altitude_m
    exponent = STANDARD_GRAVITY_MPS2 / (GAS_CONSTANT_JPKGK * LAPSE_RATE_KPM)
    return SEA_LEVEL_PRESSURE_PA * (T / SEA_LEVEL_TEMPERATURE_K) ** exponent / (GAS_CONSTANT_JPKGK * T)


def _check(altitude_m: float) -> None:
    if not (-610.0 <= altitude_m <= TROPOPAUSE_M):
        raise ValueError(f"altitude_m={altitude_m!r} outside the ISA troposphere model [-610, 11000] m")
