"""The two projections that had copies (one source each now): the great-circle plane normal (geodesy) and
the wind rate projected on the heading (power), against vector algebra done here with numpy."""

import math

import casadi as ca
import numpy as np
import pytest

from evtol_wind_planner import geodesy
from evtol_wind_planner.power import CASADI, wind_rate_along_across


def _ecef_unit(lat_deg, lon_deg):
    la, lo = math.radians(lat_deg), math.radians(lon_deg)
    return np.array([math.cos(la) * math.cos(lo), math.cos(la) * math.sin(lo), math.sin(la)])


def test_great_circle_normal_hand_cases():
    r = math.radians
    # along the equator eastwards: the normal is the north pole axis
    np.testing.assert_allclose(geodesy.great_circle_normal(0.0, 0.0, 0.0, r(90)), [0, 0, 1], atol=1e-15)
    # along the prime meridian northwards: (1,0,0) x (cos45, 0, sin45) = (0, -sin45, 0) -> (0, -1, 0)
    np.testing.assert_allclose(geodesy.great_circle_normal(0.0, 0.0, r(45), 0.0), [0, -1, 0], atol=1e-15)


def test_great_circle_normal_is_perpendicular_to_both_ends_and_oriented():
    o, d = (40.703869, -74.176071), (41.204171, -73.2)
    n = geodesy.great_circle_normal(*map(math.radians, o), *map(math.radians, d))
    assert np.linalg.norm(n) == pytest.approx(1.0, abs=1e-15)
    p1, p2 = _ecef_unit(*o), _ecef_unit(*d)
    assert abs(n @ p1) < 1e-15 and abs(n @ p2) < 1e-15
    np.testing.assert_allclose(n, np.cross(p1, p2) / np.linalg.norm(np.cross(p1, p2)), atol=1e-15)


@pytest.mark.parametrize("psi_deg", [0.0, 30.0, 90.0, 200.0, -45.0])
def test_wind_rate_along_across_is_the_rate_in_the_heading_frame(psi_deg):
    dwn, dwe = 0.013, -0.007                       # m/s^2
    psi = math.radians(psi_deg)
    h = np.array([math.cos(psi), math.sin(psi), 0.0])   # heading unit vector in (north, east, -)
    rate = np.array([dwn, dwe, 0.0])
    along_ref = float(rate @ h)
    across_ref = float(np.cross(rate, h)[2])        # rate x heading: positive when the rate points to the left
    along, across = wind_rate_along_across(dwn, dwe, psi)
    assert along == pytest.approx(along_ref, abs=1e-17) and across == pytest.approx(across_ref, abs=1e-17)
    a_c, c_c = wind_rate_along_across(ca.DM(dwn), ca.DM(dwe), ca.DM(psi), CASADI)
    assert float(a_c) == pytest.approx(along_ref, abs=1e-17) and float(c_c) == pytest.approx(across_ref, abs=1e-17)


def test_wind_rate_hand_cases():
    assert wind_rate_along_across(1.0, 2.0, 0.0) == (1.0, -2.0)          # heading north
    along, across = wind_rate_along_across(1.0, 2.0, math.pi / 2)         # heading east
    assert along == pytest.approx(2.0, abs=1e-15) and across == pytest.approx(1.0, abs=1e-15)
