"""Lambert conformal projection and the grid-to-earth rotation against independent constructions."""

import numpy as np
import pytest

from evtol_wind_planner.weather.lambert import (LambertConformal, cone_constant, earth_to_grid, grid_to_earth,
                                                rotation_angle_rad)

RAP = LambertConformal(np.radians(-95.0), np.radians(25.0), np.radians(25.0))


def test_cone_constant_tangent_and_secant():
    assert cone_constant(np.radians(25), np.radians(25)) == pytest.approx(np.sin(np.radians(25)), abs=1e-15)
    # secant cone (Snyder's worked example 15a: latin 33, 45 deg -> n = 0.6304777)
    assert cone_constant(np.radians(33), np.radians(45)) == pytest.approx(0.6304777, abs=1e-6)


def test_forward_inverse_roundtrip():
    lat = np.radians(np.array([25.0, 33.0, 40.7, 47.0]))
    lon = np.radians(np.array([-120.0, -97.2, -74.2, -70.0]))
    x, y = RAP.forward(lat, lon)
    la, lo = RAP.inverse(x, y)
    assert np.allclose(la, lat, atol=1e-12) and np.allclose(lo, lon, atol=1e-12)


@pytest.mark.parametrize("lat_deg,lon_deg", [(40.7, -74.18), (32.9, -97.19), (45.0, -120.0), (30.0, -95.0)])
def test_rotation_angle_equals_meridian_direction(lat_deg, lon_deg):
    """n*(lon-LoV) is the angle between grid +y and the projected meridian (finite differences)."""
    lat, lon = np.radians(lat_deg), np.radians(lon_deg)
    x0, y0 = RAP.forward(lat, lon)
    x1, y1 = RAP.forward(lat + 1e-6, lon)
    alpha_fd = np.arctan2(-(x1 - x0), y1 - y0)  # north leans toward -x east of LoV
    assert RAP.rotation_angle_rad(lon) == pytest.approx(alpha_fd, abs=1e-7)


def test_rotation_roundtrip_and_due_north():
    a = rotation_angle_rad(np.radians(-74.18), np.radians(-95.0), np.sin(np.radians(25)))
    assert np.degrees(a) == pytest.approx(0.42262 * 20.82, abs=1e-3)  # 8.80 deg at KEWR
    ug, vg = earth_to_grid(0.0, 20.0, a)    # due north 20 m/s
    assert ug == pytest.approx(-20 * np.sin(a)) and vg == pytest.approx(20 * np.cos(a))
    ue, vn = grid_to_earth(ug, vg, a)
    assert ue == pytest.approx(0.0, abs=1e-12) and vn == pytest.approx(20.0, abs=1e-12)
