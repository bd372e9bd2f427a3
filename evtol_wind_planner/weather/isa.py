"""ISA pressure altitude: the height of an isobaric level when a file has no geopotential height (gh).

The standard atmosphere of ICAO Doc 7488/3 (*Manual of the ICAO Standard Atmosphere*, 3rd ed., 1993),
identical to ISO 2533:1975 and to the U.S. Standard Atmosphere 1976 up to 32 km: layers of constant
lapse rate in geopotential altitude H, with (Doc 7488 eqs. for the hydrostatic layers)

    H = H_b + (T_b / L_b) * ((p / p_b) ** (-R L_b / g0) - 1)     (L_b != 0)
    H = H_b + (R T_b / g0) * ln(p_b / p)                           (L_b == 0)

from the sea-level values T0 = 288.15 K, p0 = 101325 Pa, R = 287.05287 J/(kg K), g0 = 9.80665 m/s^2
(:mod:`evtol_wind_planner.atmosphere`) and the layer lapse rates below; the base temperature and pressure
of each layer follow from the layer beneath. The result is a geopotential altitude, the quantity that
GRIB's gh holds, so the two are interchangeable in the vertical interpolation. The altimeter's "pressure
altitude" is the same function.
"""

from __future__ import annotations

import numpy as np

from ..atmosphere import (GAS_CONSTANT_JPKGK, LAPSE_RATE_KPM, SEA_LEVEL_PRESSURE_PA, SEA_LEVEL_TEMPERATURE_K,
                          STANDARD_GRAVITY_MPS2, TROPOPAUSE_M)

__all__ = ["pressure_altitude_m", "ISA_LAYERS"]

# (base geopotential altitude m, temperature gradient K/m) of the ICAO/US-1976 layers up to 80 km
_GRADIENTS = ((0.0, -LAPSE_RATE_KPM), (TROPOPAUSE_M, 0.0), (20000.0, 0.001), (32000.0, 0.0028),
              (47000.0, 0.0), (51000.0, -0.0028), (71000.0, -0.002))
_TOP_M = 80000.0


def _layers():
    """(H_b m, L_b K/m, T_b K, p_b Pa) of every layer, the bases integrated upward from sea level."""
    out, T, p = [], SEA_LEVEL_TEMPERATURE_K, SEA_LEVEL_PRESSURE_PA
    for i, (h, lapse) in enumerate(_GRADIENTS):
        out.append((h, lapse, T, p))
        top = _GRADIENTS[i + 1][0] if i + 1 < len(_GRADIENTS) else _TOP_M
        dh = top - h
        if lapse == 0.0:
            p = p * np.exp(-STANDARD_GRAVITY_MPS2 * dh / (GAS_CONSTANT_JPKGK * T))
        else:
            p = p * ((T + lapse * dh) / T) ** (-STANDARD_GRAVITY_MPS2 / (GAS_CONSTANT_JPKGK * lapse))
        T = T + lapse * dh
    return tuple(out)


ISA_LAYERS = _layers()
_P_TOP = ISA_LAYERS[-1][3] * ((ISA_LAYERS[-1][2] + ISA_LAYERS[-1][1] * (_TOP_M - ISA_LAYERS[-1][0]))
                              / ISA_LAYERS[-1][2]) ** (-STANDARD_GRAVITY_MPS2 / (GAS_CONSTANT_JPKGK * ISA_LAYERS[-1][1]))


def pressure_altitude_m(pressure_Pa):
    """ISA geopotential altitude (m) of static pressure ``pressure_Pa`` (Pa), element-wise.

    Valid from sea-level pressure p0 (and below sea level down to 1100 hPa, the troposphere formula
    extended) to 80 km (~0.89 Pa); outside that range a ValueError names the value."""
    p = np.asarray(pressure_Pa, float)
    if not np.all(np.isfinite(p)) or np.any(p < _P_TOP) or np.any(p > 110000.0):
        bad = p[~(np.isfinite(p) & (p >= _P_TOP) & (p <= 110000.0))].ravel()[0]
        raise ValueError(f"pressure_Pa={bad!r} outside the ISA range [{_P_TOP:.3g}, 110000] Pa (0..80 km)")
    h = np.empty_like(p)
    for hb, lapse, Tb, pb in ISA_LAYERS:
        sel = p <= pb if hb > 0 else np.ones(p.shape, bool)
        if lapse == 0.0:
            hh = hb + GAS_CONSTANT_JPKGK * Tb / STANDARD_GRAVITY_MPS2 * np.log(pb / p[sel])
        else:
            hh = hb + Tb / lapse * ((p[sel] / pb) ** (-GAS_CONSTANT_JPKGK * lapse / STANDARD_GRAVITY_MPS2) - 1.0)
        h[sel] = hh   # higher layers overwrite: the last layer whose base pressure is >= p wins
    return h if h.ndim else float(h)
