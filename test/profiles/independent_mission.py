"""Independent truth for the full-mission tests (test/profiles), written from the paper (eqs. 6-16) and first
principles; it imports nothing from the package. A uniquely named helper module (several test folders have a
conftest.py).

* ISA troposphere density (ISO 2533: T0 288.15 K, p0 101325 Pa, L 6.5 K/km, R 287.05287 J/(kg K), g0).
* The rotor force of a point mass flying at air-relative velocity v with air-relative acceleration a:
  F = m a + D v / |v| + m g e_up, D = f rho |v|^2 / 2 (eqs. 7-8, the drag along the air velocity).
* Momentum theory with that force: T = |F|, the air stream's component along the thrust axis
  V sin(alpha) = F . v / T (alpha between the air stream and the tip-path plane, as eq. 10 defines it, here
  including the flight-path angle), eq. 9 v_h = sqrt(T / n / (2 rho A)), eq. 10 solved as the quartic
  v_i^4 + 2 V sin(alpha) v_i^3 + V^2 v_i^2 - v_h^4 = 0 by numpy.roots, then
  induced = kappa T v_i (eqs. 11, 13), parasite = T V sin(alpha) (eq. 14; = F . v: D V + m g V_z + m a . v
  once the flight is not level and steady), profile = rho A (Omega R)^3 sigma C_d F_P / 8 (eq. 15 as printed).
"""

from __future__ import annotations

import math

import numpy as np

G0 = 9.80665            # m/s^2
R_AIR = 287.05287       # J/(kg K)


def isa_density(h_m):
    """ISA density (kg/m^3) at geopotential altitude h (m), troposphere."""
    h_m = np.asarray(h_m, float)
    T = 288.15 - 0.0065 * h_m
    p = 101325.0 * (T / 288.15) ** (G0 / (R_AIR * 0.0065))
    return p / (R_AIR * T)


def eq10_root(V, V_sin_alpha, vh):
    """v_i (m/s) from the quartic of eq. 10 by numpy.roots. With V sin(alpha) >= 0 exactly one root is real,
    positive and not above v_h (Descartes); in a descent (V sin(alpha) < 0, outside the vortex-ring state the
    plans keep out of) the momentum-theory branch continuous with hover is the largest real positive root."""
    r = np.roots([1.0, 2.0 * V_sin_alpha, V * V, 0.0, -vh ** 4])
    real = r[np.abs(r.imag) <= 1e-8 * vh].real
    real = real[real > 0]
    if V_sin_alpha >= 0:
        real = real[real <= vh * (1 + 1e-12)]
        assert real.size == 1, (V, V_sin_alpha, vh, r)
        return float(real[0])
    return float(real.max())


def rotor_force_N(ac, rho, v_air, a_air):
    """F = m a + D v / |v| + m g e_up (north, east, up), arrays (..., 3) of air velocity and acceleration."""
    v_air, a_air = np.asarray(v_air, float), np.asarray(a_air, float)
    speed = np.linalg.norm(v_air, axis=-1)
    d_over_v = ac.drag_area_m2 * 0.5 * np.asarray(rho) * speed      # D / |v|
    F = ac.mass_kg * a_air + d_over_v[..., None] * v_air
    F[..., 2] += ac.mass_kg * G0
    return F


def momentum_theory_power(ac, rho, v_air, F):
    """(induced, parasite, profile) W, each an array over the samples, for rotor force F at air velocity v."""
    v_air, F = np.atleast_2d(v_air), np.atleast_2d(F)
    rho = np.broadcast_to(np.asarray(rho, float), (v_air.shape[0],))
    T = np.linalg.norm(F, axis=-1)
    V = np.linalg.norm(v_air, axis=-1)
    V_sin_alpha = np.einsum("ij,ij->i", F, v_air) / T
    vh = np.sqrt(T / ac.rotor_count / (2.0 * rho * ac.rotor_disk_area_m2))
    vi = np.array([eq10_root(a, b, c) for a, b, c in zip(V, V_sin_alpha, vh)])
    omega_R = ac.rotor_speed_radps * ac.rotor_radius_m
    profile = rho * ac.rotor_disk_area_m2 * omega_R ** 3 * ac.solidity * ac.mean_blade_drag_coefficient \
        * ac.profile_power_factor / 8.0
    return ac.induced_power_factor * T * vi, T * V_sin_alpha, profile


def level_flight_power_W(ac, rho, V):
    """Straight, level, unaccelerated flight at airspeed V: the same momentum theory with a = 0, v = (V, 0, 0)."""
    v = np.array([[float(V), 0.0, 0.0]])
    F = rotor_force_N(ac, np.array([rho]), v, np.zeros((1, 3)))
    return float(sum(np.sum(x) for x in momentum_theory_power(ac, rho, v, F)))


def quadratic_derivative(t, y):
    """dy/dt at three samples (t0, t1, t2) from the parabola through them (exact for a quadratic)."""
    t0, t1, t2 = t
    y0, y1, y2 = y
    c01, c12 = (y1 - y0) / (t1 - t0), (y2 - y1) / (t2 - t1)
    curv = (c12 - c01) / (t2 - t0)                # half the second derivative
    d1 = c01 + curv * (t1 - t0)                   # the parabola's slope at t1
    return np.array([d1 - 2 * curv * (t1 - t0), d1, d1 + 2 * curv * (t2 - t1)])


def phase_intervals(n_samples):
    """(node, midpoint, node) index triples of a phase sampled as nodes and interval midpoints, in time order."""
    if n_samples < 3 or n_samples % 2 == 0:
        raise ValueError(f"{n_samples} samples are not nodes and midpoints (2 N + 1)")
    return [np.arange(2 * i, 2 * i + 3) for i in range((n_samples - 1) // 2)]


def differentiate_phase(t, y):
    """dy/dt at every sample of a phase (nodes and midpoints): per interval the parabola through its node,
    midpoint and node; at a node shared by two intervals the mean of both (the two agree where the
    acceleration is continuous)."""
    t, y = np.asarray(t, float), np.asarray(y, float)
    out, count = np.zeros_like(y), np.zeros(t.size)
    for idx in phase_intervals(t.size):
        out[idx] += quadratic_derivative(t[idx], y[idx])
        count[idx] += 1
    return out / count


def great_circle_course_rad(lat1, lon1, lat2, lon2):
    """Initial course (rad, clockwise from north) of the great circle from point 1 to point 2 (rad)."""
    return math.atan2(math.sin(lon2 - lon1) * math.cos(lat2),
                      math.cos(lat1) * math.sin(lat2) - math.sin(lat1) * math.cos(lat2) * math.cos(lon2 - lon1))
