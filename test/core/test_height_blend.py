"""height_blend.py: the wind of a climbing phase, piecewise linear in height, and the wind's rate along a flight.

Truth: numpy's ``interp`` (piecewise linear, held beyond the ends) through the knots' values, its slopes on the
segments; the wind's total derivative along a path as a central finite difference of the wind sampled along it.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from evtol_wind_planner.height_blend import HeightBlend, blend_heights, phase_wind, wind_block_size, wind_rate_mps2
from evtol_wind_planner.wind import LinearWind, WindField, uniform

LAT, LON = math.radians(40.6), math.radians(-74.1)


class SwirlWind(WindField):
    """A smooth wind varying in lat, lon and t (written here, as any WindField subclass may be)."""

    kind = "test-swirl"

    def __init__(self, amp_n=12.0, amp_e=7.0, growth_per_s=1e-3):
        self.p = np.array([amp_n, amp_e, growth_per_s])

    def structure_key(self):
        return ("test-swirl",)

    def parameter_vector(self):
        return self.p

    def symbolic(self, lat, lon, t, p):
        return (p[0] * ca.sin(40 * lat + 25 * lon) * (1 + p[2] * t),
                p[1] * ca.cos(30 * lat - 50 * lon) - 2e-3 * t)

    def max_speed_mps(self):
        return 20.0


def _phase_fn(template, knots):
    lat, lon, t, h = (ca.SX.sym(k) for k in ("lat", "lon", "t", "h"))
    pw = ca.SX.sym("pw", wind_block_size(template, knots))
    w, dh = phase_wind(template, knots, lat, lon, t, h, pw)
    return ca.Function("pw", [lat, lon, t, h, pw], [w, dh])


def test_blended_wind_is_piecewise_linear_in_height_and_held_beyond_the_knots():
    fields = (LinearWind(1.0, 2.0, 0.5, 2.0, -1.0, 0.0), LinearWind(3.0, 2.0, 0.5, -1.0, -1.0, 0.0),
              LinearWind(7.0, 2.0, 0.5, 0.0, -1.0, 0.0))
    heights = (10.0, 120.0, 487.68)
    blend = HeightBlend(fields, heights)
    assert blend.knots == 3
    pv = blend.parameter_vector()
    assert pv.size == wind_block_size(fields[0], 3) == 3 * 6 + 3
    f = _phase_fn(fields[0], 3)
    at_knots_n = [float(fl.wind_mps(LAT, LON)[0]) for fl in fields]
    at_knots_e = [float(fl.wind_mps(LAT, LON)[1]) for fl in fields]
    for h in (-50.0, 10.0, 60.0, 119.9, 120.0, 300.0, 487.68, 900.0):
        w, dh = (np.ravel(v) for v in f(LAT, LON, 0.0, h, pv))
        assert w[0] == pytest.approx(np.interp(h, heights, at_knots_n), abs=1e-12)
        assert w[1] == pytest.approx(np.interp(h, heights, at_knots_e), abs=1e-12)
        # the partial derivatives in lat, lon blend the same way (here equal in every field)
        assert (w[2], w[3], w[5]) == pytest.approx((2.0, 0.5, -1.0), abs=1e-12)
    # dW/dh: each segment's slope inside it, zero beyond the knots
    for h, seg in ((50.0, 0), (119.0, 0), (121.0, 1), (400.0, 1)):
        _, dh = (np.ravel(v) for v in f(LAT, LON, 0.0, h, pv))
        slope = [(at_knots_n[seg + 1] - at_knots_n[seg]) / (heights[seg + 1] - heights[seg]),
                 (at_knots_e[seg + 1] - at_knots_e[seg]) / (heights[seg + 1] - heights[seg])]
        np.testing.assert_allclose(dh, slope, rtol=1e-12)
    for h in (0.0, 600.0):
        np.testing.assert_array_equal(np.ravel(f(LAT, LON, 0.0, h, pv)[1]), [0.0, 0.0])


def test_dw_dh_is_the_derivative_of_the_blended_wind():
    """Between the knots, dW/dh equals a central difference of W in h (the climb term of the wind rate)."""
    fields = (uniform(1.0, 4.0), uniform(-2.0, 6.0), uniform(5.0, 5.0))
    blend = HeightBlend(fields, (0.0, 200.0, 450.0))
    f = _phase_fn(fields[0], 3)
    pv = blend.parameter_vector()
    for h in (37.0, 210.0, 449.0):
        w = lambda x: np.ravel(f(LAT, LON, 0.0, x, pv)[0])[:2]  # noqa: E731
        fd = (w(h + 0.5) - w(h - 0.5)) / 1.0
        np.testing.assert_allclose(np.ravel(f(LAT, LON, 0.0, h, pv)[1]), fd, rtol=1e-12, atol=1e-15)


def test_an_unblended_phase_is_the_field_itself():
    wind = SwirlWind()
    f = _phase_fn(wind, 0)
    w, dh = (np.ravel(v) for v in f(LAT, LON, 100.0, 300.0, wind.parameter_vector()))
    np.testing.assert_allclose(w, np.ravel(wind.evaluate(LAT, LON, 100.0)), rtol=0, atol=0)
    np.testing.assert_array_equal(dh, [0.0, 0.0])
    assert wind_block_size(wind, 0) == 3


def test_blend_heights_and_the_blends_validation():
    assert blend_heights(None, 10.0, 487.68) == (10.0, 487.68)
    assert blend_heights(np.array([0.0, 100.0, 300.0, 487.68, 900.0]), 10.0, 487.68) == (10.0, 100.0, 300.0, 487.68)
    assert blend_heights([200.0, 50.0], 487.68, 30.0) == (30.0, 50.0, 200.0, 487.68)     # ascending whatever the order
    with pytest.raises(ValueError, match="not strictly ascending"):
        HeightBlend((uniform(0, 0), uniform(1, 1)), (100.0, 100.0))
    with pytest.raises(ValueError, match=">= 2"):
        HeightBlend((uniform(0, 0),), (100.0,))


@pytest.mark.parametrize("t0", [0.0, 5000.0])
def test_wind_rate_is_the_derivative_of_the_wind_along_the_flown_path(t0):
    """A straight path lat = lat0 + a t, lon = lon0 + b t through a field that changes in lat, lon and t: dW/dt
    along it is the central difference of the wind sampled along the path."""
    wind = SwirlWind()
    a, b = 6.0e-6, -4.0e-6                                       # rad/s (~40 m/s north, ~20 m/s west)
    lat, lon, t = ca.SX.sym("lat"), ca.SX.sym("lon"), ca.SX.sym("t")
    rate = ca.Function("r", [lat, lon, t], [ca.vertcat(*wind_rate_mps2(wind.function(lat, lon, t, wind.parameter_vector()),
                                                                       a, b))])

    def along(tt):
        return np.array(wind.wind_mps(LAT + a * tt, LON + b * tt, t0 + tt)).ravel()

    dt = 0.01
    for tt in (0.0, 30.0, 250.0):
        fd = (along(tt + dt) - along(tt - dt)) / (2 * dt)
        got = np.ravel(rate(LAT + a * tt, LON + b * tt, t0 + tt))
        np.testing.assert_allclose(got, fd, rtol=3e-8, atol=1e-12)    # central difference: measured 3e-9 relative
    # the time term alone (a hovering aircraft): dW_E/dt = -2e-3 m/s^2
    still = ca.Function("s", [lat, lon, t], [ca.vertcat(*wind_rate_mps2(wind.function(lat, lon, t, wind.parameter_vector()),
                                                                        0.0, 0.0))])
    assert float(still(LAT, LON, t0)[1]) == pytest.approx(-2e-3, rel=1e-12)


def test_wind_rate_in_a_climb_through_a_blend_adds_dw_dh_times_the_climb_rate():
    """Climbing at 5 m/s while moving through a blend of two swirl fields: the rate is the difference quotient
    of the blended wind along (lat(t), lon(t), t, h(t))."""
    lower = SwirlWind()
    blend = HeightBlend((lower, SwirlWind(-9.0, 3.0, 2e-4)), (0.0, 400.0))
    f = _phase_fn(lower, 2)
    pv = blend.parameter_vector()
    a, b, vz, h0, t0 = 3.0e-6, 2.0e-6, 5.0, 50.0, 1000.0
    lat, lon, t, h = (ca.SX.sym(k) for k in ("lat", "lon", "t", "h"))
    w, dh = f(lat, lon, t, h, pv)
    rate = ca.Function("r", [lat, lon, t, h], [ca.vertcat(*wind_rate_mps2(w, a, b, dh, vz))])

    def along(tt):
        return np.ravel(f(LAT + a * tt, LON + b * tt, t0 + tt, h0 + vz * tt, pv)[0])[:2]

    dt = 0.01
    for tt in (0.0, 20.0, 60.0):                                  # heights 50 .. 350 m: inside the blend
        fd = (along(tt + dt) - along(tt - dt)) / (2 * dt)
        got = np.ravel(rate(LAT + a * tt, LON + b * tt, t0 + tt, h0 + vz * tt))
        np.testing.assert_allclose(got, fd, rtol=3e-8, atol=1e-12)
    # without the climb term the difference is dW/dh x V_z
    no_climb = ca.Function("n", [lat, lon, t, h], [ca.vertcat(*wind_rate_mps2(w, a, b))])
    diff = np.ravel(rate(LAT, LON, t0, 200.0)) - np.ravel(no_climb(LAT, LON, t0, 200.0))
    np.testing.assert_allclose(diff, vz * np.ravel(f(LAT, LON, t0, 200.0, pv)[1]), rtol=1e-12)
    assert np.all(np.abs(diff) > 1e-4)
