"""Independent truth for the core tests, written from the paper and first principles, sharing nothing with
the package but its configuration (Table 1): momentum-theory power in level (turning) flight, the
paper's wind equations as printed, and the great circle flown with the wind triangle by quadrature.
(A uniquely named helper module: several test folders have a conftest.py.)"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import simpson
from scipy.optimize import brentq

G_MPS2 = 9.80665                 # standard gravity, the g of eq. 18
EARTH_RADIUS_M = 6371008.8       # IUGG mean Earth radius; the path radius is this + the cruise altitude

# eqs. 24-29 as printed (lat, lon in rad; m/s toward north / east)
PAPER_WIND = {
    "dfw": lambda lat, lon: (-16.92 + 0 * lon, 10.83 + 0 * lon),                                   # 24-25
    "ny": lambda lat, lon: (1218 - 691.3 * lat + 539.4 * lon, 380 - 253.5 * lat + 153.9 * lon),   # 26-27
    "dfw-simulated": lambda lat, lon: (-1736.68 * lon - 2931.03, 15 + 0 * lon),                   # 28-29
}


def eq10_induced_velocity(V, sin_alpha, vh):
    """Eq. 10 as printed, v_i = v_h^2 / sqrt((V cos a)^2 + (V sin a + v_i)^2), solved by bracketing
    (scipy.optimize.brentq) - not the quartic the package solves."""
    cos_alpha = math.sqrt(1.0 - sin_alpha ** 2)
    f = lambda v: v - vh ** 2 / math.hypot(V * cos_alpha, V * sin_alpha + v)  # noqa: E731
    return brentq(f, 1e-12, vh, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)


def momentum_theory(ac, rho, V, bank_rad):
    """Level, unaccelerated flight at airspeed V in a coordinated bank phi, from first principles.

    Trim: horizontal force D along the flight path, vertical m g, and the centripetal force of the turn,
    F_y = tan(phi) sqrt(D^2 + (m g)^2); T = sqrt(D^2 + (m g)^2) / cos(phi). The air stream meets the
    thrust axis at sin(alpha) = D / T (its component along the axis). P = kappa T v_i + T V sin(alpha)
    + profile (eqs. 12-16), T V sin(alpha) = D V.
    """
    m = ac.mass_kg
    D = ac.drag_area_m2 * 0.5 * rho * V ** 2
    horiz = math.hypot(D, m * G_MPS2)
    T = horiz / math.cos(bank_rad)
    sin_alpha = D / T
    vh = math.sqrt(T / ac.rotor_count / (2.0 * rho * ac.rotor_disk_area_m2))
    vi = eq10_induced_velocity(V, sin_alpha, vh)
    omega_R = ac.rotor_speed_radps * ac.rotor_radius_m
    profile = (rho * ac.rotor_disk_area_m2 * omega_R ** 3 * ac.solidity * ac.mean_blade_drag_coefficient
               * ac.profile_power_factor / 8.0)
    out = {"induced_W": ac.induced_power_factor * T * vi, "parasite_W": T * V * sin_alpha, "profile_W": profile}
    out["total_W"] = sum(out.values())
    turn_rate = math.tan(bank_rad) * horiz / (m * V)   # F_y = m V dpsi/dt (eq. 2)
    return out, dict(T=T, sin_alpha=sin_alpha, vh=vh, vi=vi, D=D, turn_rate=turn_rate)


def great_circle_by_quadrature(ac, rho, origin_deg, destination_deg, wind, V, n=4001):
    """(energy J, duration s) of the geodesic flown at airspeed V in a steady ``wind(lat, lon)`` field:
    course from the geodesic's tangent, heading from the wind triangle, dE/ds = P / V_GS and
    dt/ds = 1 / V_GS by Simpson's rule over n points; P from :func:`momentum_theory` with the bank that
    turns the heading as fast as the path needs (tan phi = V dpsi/dt / sqrt(D^2 + (m g)^2))."""
    def unit(lat_deg, lon_deg):
        la, lo = math.radians(lat_deg), math.radians(lon_deg)
        return np.array([math.cos(la) * math.cos(lo), math.cos(la) * math.sin(lo), math.sin(la)])

    p1, p2 = unit(*origin_deg), unit(*destination_deg)
    theta = math.atan2(np.linalg.norm(np.cross(p1, p2)), p1 @ p2)
    f = np.linspace(0.0, 1.0, n)[:, None]
    p = (np.sin((1 - f) * theta) * p1 + np.sin(f * theta) * p2) / math.sin(theta)      # slerp
    dp = (-theta * np.cos((1 - f) * theta) * p1 + theta * np.cos(f * theta) * p2) / math.sin(theta)
    lat, lon = np.arcsin(p[:, 2]), np.arctan2(p[:, 1], p[:, 0])
    north = np.stack([-np.sin(lat) * np.cos(lon), -np.sin(lat) * np.sin(lon), np.cos(lat)], -1)
    east = np.stack([-np.sin(lon), np.cos(lon), 0 * lon], -1)
    course = np.arctan2(np.sum(dp * east, -1), np.sum(dp * north, -1))
    wn, we = wind(lat, lon)
    w_along = wn * np.cos(course) + we * np.sin(course)
    w_cross = -wn * np.sin(course) + we * np.cos(course)
    crab = -np.arcsin(w_cross / V)
    vgs = V * np.cos(crab) + w_along
    s = f[:, 0] * theta * (EARTH_RADIUS_M + ac.cruise_altitude_m)
    heading = np.unwrap(course + crab)
    turn_rate = np.gradient(heading, s) * vgs
    D = ac.drag_area_m2 * 0.5 * rho * V ** 2
    bank = np.arctan(V * turn_rate / math.hypot(D, ac.mass_kg * G_MPS2))
    P = np.array([momentum_theory(ac, rho, V, b)[0]["total_W"] for b in bank])
    return float(simpson(P / vgs, x=s)), float(simpson(1.0 / vgs, x=s))


def level_power_W(ac, rho, V):
    """Total power (W) of straight, level, unaccelerated flight at airspeeds ``V`` (array): the same
    momentum theory as :func:`momentum_theory`, vectorised, eq. 10 solved by bisection (100 halvings of
    [0, v_h]: machine precision)."""
    V = np.asarray(V, float)
    D = ac.drag_area_m2 * 0.5 * rho * V ** 2
    T = np.hypot(D, ac.mass_kg * G_MPS2)
    sa = D / T
    ca = np.sqrt(1.0 - sa ** 2)
    vh = np.sqrt(T / ac.rotor_count / (2.0 * rho * ac.rotor_disk_area_m2))
    lo, hi = np.zeros_like(V), vh.copy()
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        above = mid - vh ** 2 / np.hypot(V * ca, V * sa + mid) > 0
        lo, hi = np.where(above, lo, mid), np.where(above, mid, hi)
    vi = 0.5 * (lo + hi)
    omega_R = ac.rotor_speed_radps * ac.rotor_radius_m
    profile = (rho * ac.rotor_disk_area_m2 * omega_R ** 3 * ac.solidity * ac.mean_blade_drag_coefficient
               * ac.profile_power_factor / 8.0)
    return ac.induced_power_factor * T * vi + D * V + profile
