"""surfaces.surface_margin_m, the NLP's approach/departure surface row, against the surface written by hand:
h - elev - clip(d - R_fato, 0, extent - R_fato) / slope (14 CFR 77.23(d)(2): 1 in slope from the FATO's edge
out to the extent, flat at its top beyond). The row may only be conservative: never above the hand margin, and
below it by no more than its rounding: within the extent (15 + 6.2) m of rise / slope at the FATO's edge,
beyond it the top raised by up to (30 + 6.2) m / slope (the cap's rounding)."""

import casadi as ca
import numpy as np
import pytest

from evtol_wind_planner.surfaces import surface_margin_m

ELEV, FATO, EXTENT = 12.0, 15.0, 1219.2


def rounded_margin(d_m, h_m, slope, bearing_rad=0.7):
    """The row at ground distance d from the pad along a bearing, in a route frame of 1 m per unit."""
    xi_n, xi_e, h = ca.SX.sym("n"), ca.SX.sym("e"), ca.SX.sym("h")
    q = ca.DM([0.0, 0.0, ELEV, FATO, slope, EXTENT])
    f = ca.Function("m", [xi_n, xi_e, h], [surface_margin_m(xi_n, xi_e, h, 1.0, q)])
    return np.array([float(f(d * np.cos(bearing_rad), d * np.sin(bearing_rad), hh)) for d, hh in zip(d_m, h_m)])


def hand_margin(d_m, h_m, slope):
    return h_m - ELEV - np.clip(d_m - FATO, 0.0, EXTENT - FATO) / slope


@pytest.mark.parametrize("slope", [2.0, 8.0, 22.0])
def test_the_row_is_never_above_the_surface_written_by_hand_and_close_to_it(slope):
    d = np.concatenate([np.linspace(0.0, 60.0, 61), np.linspace(60.0, 3000.0, 295)])
    h = ELEV + 20.0 + 0.1 * d
    rounded, exact = rounded_margin(d, h, slope), hand_margin(d, h, slope)
    assert np.all(rounded <= exact + 1e-9)
    inside = d <= EXTENT
    assert np.max((exact - rounded)[inside]) <= 22.0 / slope     # 15 m + 6.2 m + the centre's 0.4 m, in rise
    assert np.max(exact - rounded) <= 36.3 / slope               # 30 m + 6.2 m at the top, beyond the extent
    # between the kinks the lift remains: 30 (sqrt 2 - 1) / 2 = 6.21 m of rise, give or take the kinks' tails
    # (w^2 / 4 over the distance to each: < 0.6 m from 300 to 900 m)
    mid = (d > 300.0) & (d < 900.0)
    assert exact[mid] - rounded[mid] == pytest.approx(np.full(mid.sum(), 6.213 / slope), abs=0.6 / slope)


def test_the_row_does_not_depend_on_the_bearing():
    d, h = np.array([5.0, 200.0, 1500.0]), np.array([30.0, 60.0, 500.0])
    a, b = rounded_margin(d, h, 8.0, 0.0), rounded_margin(d, h, 8.0, 2.5)
    assert a == pytest.approx(b, abs=1e-9)
