"""The wind as a climbing or descending flight meets it, and the one wind-rate term of eqs. 1-2.

:class:`HeightBlend`: the wind of a phase that changes height - piecewise linear in height h through the
fields at ascending knots (the pad's height, every level of the forecast strictly between, the cruise
altitude), held beyond the ends: a multi-level field's own definition (``GridWind.at_altitude`` is linear
between its levels). :func:`phase_wind` evaluates a phase's wind block (one field, or a blend) in CasADi.

:func:`wind_rate_mps2`: dW/dt along the flight, the total derivative the rotors must supply when the
wind-rate terms are modelled (``model.include_wind_rate_terms``): W's partials in lat, lon, t (and, in a
blend, h) times the ground track's rates. The cruise OCP, the mission's phases and both re-simulations
take it from here.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .wind import WindField

__all__ = ["HeightBlend", "blend_heights", "wind_block_size", "phase_wind", "wind_rate_mps2"]


@dataclass(frozen=True)
class HeightBlend:
    """The wind of a climbing or descending phase: piecewise linear in height h through ``fields`` at the
    ascending ``heights_m`` (the pad's height, every level of the forecast strictly between, the cruise
    altitude), held beyond the ends - a multi-level field's own definition (``GridWind.at_altitude`` is linear
    between its levels). A field without levels is the same at every knot (no change); with two knots it is
    the straight line between the pad's and the cruise's field."""

    fields: tuple
    heights_m: tuple

    def __post_init__(self):
        if len(self.fields) != len(self.heights_m) or len(self.fields) < 2:
            raise ValueError(f"HeightBlend: {len(self.fields)} fields for {len(self.heights_m)} heights (>= 2 each)")
        if any(b <= a for a, b in zip(self.heights_m[:-1], self.heights_m[1:])):
            raise ValueError(f"HeightBlend: heights_m {self.heights_m!r} not strictly ascending")

    @property
    def knots(self) -> int:
        return len(self.fields)

    def parameter_vector(self) -> np.ndarray:
        return np.concatenate([f.parameter_vector() for f in self.fields] + [np.asarray(self.heights_m, float)])

    def replace_fields(self, fn) -> "HeightBlend":
        return HeightBlend(tuple(fn(f) for f in self.fields), self.heights_m)


def blend_heights(levels_m, h_pad_m: float, h_cruise_m: float) -> tuple:
    """Knots of a :class:`HeightBlend` between a pad and the cruise: both heights and the field's levels
    strictly between them (m MSL; ascending)."""
    lo, hi = sorted((float(h_pad_m), float(h_cruise_m)))
    inside = [] if levels_m is None else [float(z) for z in np.ravel(levels_m) if lo < z < hi]
    return tuple(sorted({lo, hi, *inside}))


def wind_block_size(template: WindField, knots: int) -> int:
    """Length of a phase's wind parameter block (see :func:`phase_wind`); ``knots`` 0: not blended."""
    n = len(template.parameter_vector())
    return (n + 1) * knots if knots else n


def phase_wind(template: WindField, knots: int, lat, lon, t, h, pw):
    """The wind of a phase at (lat, lon, t) and height h (CasADi), from the template's field with the block
    ``pw`` (a blended phase's block, ``knots`` > 0, is a :class:`HeightBlend`'s parameter vector):
    ``(w, dw_dh)`` - ``w`` as :attr:`WindField.function` gives it (W_N, W_E and their partial derivatives
    in lat, lon, t) and ``dw_dh`` (dW_N/dh, dW_E/dh; m/s per m), zero outside a blend's knots."""
    if not knots:
        return template.function(lat, lon, t, pw), ca.DM.zeros(2)
    n = len(template.parameter_vector())
    f = [template.function(lat, lon, t, pw[j * n:(j + 1) * n]) for j in range(knots)]
    z = pw[knots * n:]
    out, dh = f[0], ca.DM.zeros(2)
    for j in range(knots - 1):        # each segment adds its change, ramped in over its height interval
        span = ca.fmax(z[j + 1] - z[j], 1e-3)
        lam = ca.fmin(ca.fmax((h - z[j]) / span, 0.0), 1.0)
        out = out + lam * (f[j + 1] - f[j])
        dh = dh + ca.if_else(ca.logic_and(h > z[j], h < z[j + 1]), 1.0 / span, 0.0) * (f[j + 1][:2] - f[j][:2])
    return out, dh


def wind_rate_mps2(wind, lat_dot, lon_dot, dw_dh=None, climb_rate_mps=0.0):
    """(dW_N/dt, dW_E/dt): the wind's total rate of change along the flight (m/s^2; the eqs. 1-2 terms),
    from the partials of :attr:`WindField.function` (``wind`` rows 2-4 and 5-7: d/dlat, d/dlon, d/dt) and the
    ground track's rates (lat, lon in rad/s), plus ``dw_dh`` (:func:`phase_wind`) times the climb rate (m/s)
    in a blend. CasADi expressions."""
    rates = ca.vertcat(lat_dot, lon_dot, 1.0)
    dwn, dwe = ca.dot(wind[2:5], rates), ca.dot(wind[5:8], rates)
    if dw_dh is None:
        return dwn, dwe
    return dwn + dw_dh[0] * climb_rate_mps, dwe + dw_dh[1] * climb_rate_mps
