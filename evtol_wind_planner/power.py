"""Rotor power of the quadrotor, eqs. 7-16 of the paper, written once.

Every function takes a maths backend (:data:`NUMPY` or :data:`CASADI`): the same formulas give floats /
arrays for tests and the independent checks, and CasADi expressions for the optimizer.

Conventions
-----------
* The rotor angle of attack alpha of eqs. 10 and 14 is, as the paper's nomenclature defines it, the angle
  of the air stream relative to the rotor tip-path plane (eq. 10: "angle of attack (alpha) between the
  air-stream and the rotor disk"). The functions take sin(alpha): the free stream's component along the
  thrust axis (the disk's normal) divided by V, positive when the disk is tilted into the free stream.
  In level flight the free stream is -V along the heading and the thrust axis is
  (cos phi sin theta, sin phi, cos phi cos theta) in (forward, right, up) axes, so
  sin(alpha) = cos(phi) sin(theta) (:func:`level_flight_sin_alpha`); by eq. 1 at dV/dt = 0 (no wind-rate
  terms) this is D / T, and eq. 14 gives T V sin(alpha) = D V in a turn as in straight flight.
  (alpha = theta, the tip-path-plane pitch alone, holds only for phi = 0: in a 30 deg bank at V_cruise it
  overstates the parasite power by 1 / cos(phi), 103.6 kW against 89.7 kW.)
* ``thrust_N`` is the net thrust T of all rotors (eq. 6: T = n T_rotor, rotors identical).
* Induced power (eq. 13) sums over the rotors: kappa * n * T_rotor * v_i = kappa T v_i.
* Profile power is eq. 15/16 exactly as printed: rho A_rotor (Omega R)^3 sigma C_d F_P / 8, a single
  rotor disk area and no sum over rotors (6.10 kW for Table 1). The paper sums eq. 13 over the rotors
  but not eq. 15; we keep the printed form and say so rather than correct it silently.

Induced velocity (eq. 10) is the root of the quartic
    v_i^4 + 2 V sin(alpha) v_i^3 + V^2 v_i^2 - v_h^4 = 0
that is real, positive and below v_h. :func:`induced_velocity_exact` finds it with ``numpy.roots``;
:func:`induced_velocity` is a differentiable form (the closed-form alpha = 0 root refined by a fixed
number of Newton steps, unrolled so CasADi can differentiate it) that agrees to < 1e-13 m/s in the
planner's envelope (:data:`NEWTON_STEPS`).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import casadi as ca
import numpy as np

from .atmosphere import STANDARD_GRAVITY_MPS2
from .config import AircraftConfig

NUMPY = SimpleNamespace(sqrt=np.sqrt, sin=np.sin, cos=np.cos, atan2=np.arctan2, log=np.log, exp=np.exp,
                        fmax=np.fmax, name="numpy")
CASADI = SimpleNamespace(sqrt=ca.sqrt, sin=ca.sin, cos=ca.cos, atan2=ca.atan2, log=ca.log, exp=ca.exp,
                         fmax=ca.fmax, name="casadi")

# Newton steps from the alpha = 0 root. Over the planner's default envelope (trim at V 15-95 m/s, |dV/dt| <= 1 m/s^2,
# turn rates to 0.2 rad/s: sin(alpha) = cos(phi) sin(theta) in -0.1..0.3) 3 steps are exact to < 1e-13 m/s
# (test_power; measured 2e-14 m/s); each step is ~20 % of the NLP's Hessian. Outside it they are less exact:
# 1e-10 m/s at V 15 with an effective |dV/dt| of 3 (wind-rate terms add to it), 4e-5 m/s at V 5-10
# decelerating, 1e-6 at sin(alpha) 0.5.
NEWTON_STEPS = 3


def drag_N(airspeed_mps, rho_kgpm3: float, ac: AircraftConfig):
    """Parasite drag D = f q, q = rho V^2 / 2 (eqs. 7-8); f = 1.1984 m^2."""
    return ac.drag_area_m2 * 0.5 * rho_kgpm3 * airspeed_mps ** 2


def hover_induced_velocity_mps(thrust_N, rho_kgpm3: float, ac: AircraftConfig, be=NUMPY):
    """v_h = sqrt(T_rotor / (2 rho A_rotor)) (eq. 9), T_rotor = T / n (eq. 6)."""
    return be.sqrt(thrust_N / ac.rotor_count / (2.0 * rho_kgpm3 * ac.rotor_disk_area_m2))


def level_flight_sin_alpha(pitch_rad, roll_rad, be=NUMPY):
    """sin(alpha) = cos(phi) sin(theta): the horizontal free stream's component along the thrust axis of a
    tip-path plane pitched by theta and rolled by phi, over V (see the module docstring)."""
    return be.cos(roll_rad) * be.sin(pitch_rad)


def induced_velocity(airspeed_mps, sin_alpha, vh_mps, be=NUMPY, steps: int = NEWTON_STEPS):
    """Forward-flight induced velocity (m/s), differentiable form of eq. 10; ``sin_alpha`` = sin(alpha).

    ``sin_alpha`` is the air stream's component along the thrust axis divided by V (see
    :func:`level_flight_sin_alpha`). In units of v_h (w = v_i/v_h, mu = V/v_h) the quartic is
    w^4 + 2 mu s w^3 + mu^2 w^2 - 1 = 0 with s = sin(alpha). For alpha = 0 its positive root is
    w0^2 = 2 / (mu^2 + sqrt(mu^4 + 4)) (written without cancellation); Newton steps from w0 converge
    monotonically to the root of eq. 10 for alpha >= 0.
    """
    mu = airspeed_mps / vh_mps
    s = sin_alpha
    w = be.sqrt(2.0 / (mu ** 2 + be.sqrt(mu ** 4 + 4.0)))
    for _ in range(steps):
        g = w ** 4 + 2 * mu * s * w ** 3 + mu ** 2 * w ** 2 - 1.0
        dg = 4 * w ** 3 + 6 * mu * s * w ** 2 + 2 * mu ** 2 * w
        w = w - g / dg
    return w * vh_mps


def induced_velocity_residual(airspeed_mps, sin_alpha, vh_mps, induced_ratio):
    """Eq. 10 in units of v_h at w = v_i / v_h: w^4 + 2 mu s w^3 + mu^2 w^2 - 1 (mu = V / v_h, s = sin(alpha));
    zero on the root. The implicit form of :func:`induced_velocity`: an NLP with w as a variable holds this
    residual at 0 (``full_mission.induced_velocity: implicit``) instead of unrolling Newton steps."""
    mu = airspeed_mps / vh_mps
    w = induced_ratio
    return w ** 4 + 2 * mu * sin_alpha * w ** 3 + mu ** 2 * w ** 2 - 1.0


def induced_velocity_exact(airspeed_mps: float, sin_alpha: float, vh_mps: float) -> float:
    """The root of the quartic (eq. 10) on the momentum-theory branch, via ``numpy.roots``.

    For sin(alpha) >= 0 (level flight, climb) the root that is real, positive and not above v_h (exactly
    one, Descartes' rule of signs). In descent (sin(alpha) < 0) the quartic may have three positive roots;
    the branch continuous with hover (the normal working state) is the largest, above v_h. Below the VRS
    limits of :func:`vrs_descent_margin_mps` it is the only one.
    """
    V, s = float(airspeed_mps), float(sin_alpha)
    roots = np.roots([1.0, 2 * V * s, V * V, 0.0, -vh_mps ** 4])
    real = roots[np.abs(roots.imag) <= 1e-9 * max(1.0, vh_mps)].real
    if s < 0:
        ok = real[real > 0]
        if ok.size == 0:
            raise ArithmeticError(f"eq. 10 has no positive real root for V={V}, sin(alpha)={s}: {roots}")
        return float(ok.max())
    ok = real[(real > 0) & (real <= vh_mps * (1 + 1e-12))]
    if ok.size != 1:
        raise ArithmeticError(f"eq. 10 has {ok.size} real roots in (0, v_h] for V={V}, sin(alpha)={s}: {roots}")
    return float(ok[0])


def profile_power_W(rho_kgpm3: float, ac: AircraftConfig) -> float:
    """rho A_rotor (Omega R)^3 sigma C_d_mean F_P / 8 (eq. 15, as printed in eq. 16)."""
    return (rho_kgpm3 * ac.rotor_disk_area_m2 * ac.tip_speed_mps ** 3 * ac.solidity
            * ac.mean_blade_drag_coefficient * ac.profile_power_factor / 8.0)


@dataclass(frozen=True)
class PowerTerms:
    """The three terms of eq. 12 (W) and the induced velocity (m/s); with a given v_i / v_h (the implicit form)
    also eq. 10's residual there (:func:`induced_velocity_residual`; None otherwise)."""

    induced_W: object
    parasite_W: object
    profile_W: object
    induced_velocity_mps: object
    eq10_residual: object = None

    @property
    def total_W(self):
        return self.induced_W + self.parasite_W + self.profile_W


def power_terms(airspeed_mps, thrust_N, sin_alpha, rho_kgpm3: float, ac: AircraftConfig, be=NUMPY,
                steps: int = NEWTON_STEPS, induced_ratio=None) -> PowerTerms:
    """Power required (eq. 16) for net thrust T, rotor angle of attack sin(alpha) and airspeed V.

    ``sin_alpha``: the free stream's component along the thrust axis over V, positive when the disk is
    tilted into the free stream (level flight: :func:`level_flight_sin_alpha`).

    induced  = kappa T v_i              (eqs. 11, 13)
    parasite = T V sin(alpha)           (eq. 14)
    profile  = eq. 15 (a constant at fixed altitude)

    ``induced_ratio``: v_i / v_h given (an NLP variable, the implicit form of eq. 10) instead of solved for;
    the terms then carry eq. 10's residual at it.
    """
    vh = hover_induced_velocity_mps(thrust_N, rho_kgpm3, ac, be)
    residual = None
    if induced_ratio is None:
        vi = induced_velocity(airspeed_mps, sin_alpha, vh, be, steps)
    else:
        vi = induced_ratio * vh
        residual = induced_velocity_residual(airspeed_mps, sin_alpha, vh, induced_ratio)
    induced = ac.induced_power_factor * thrust_N * vi
    parasite = thrust_N * airspeed_mps * sin_alpha
    profile = profile_power_W(rho_kgpm3, ac) + 0 * airspeed_mps  # broadcast to the shape of V
    return PowerTerms(induced, parasite, profile, vi, residual)


@dataclass(frozen=True)
class Trim:
    """Quasi-steady controls: net thrust (N), tip-path-plane pitch and roll (rad)."""

    thrust_N: object
    pitch_rad: object
    roll_rad: object


def quasi_steady_trim(airspeed_mps, turn_rate_radps, rho_kgpm3: float, ac: AircraftConfig, be=NUMPY,
                      wind_rate_along_mps2=0.0, wind_rate_across_mps2=0.0, acceleration_mps2=0.0) -> Trim:
    """Controls (T, theta, phi) that satisfy eqs. 1, 2 and 18 for a given dV/dt (zero: quasi-steady cruise).

    With F_x = D + m (dV/dt + dW_N/dt cos psi + dW_E/dt sin psi)   (eq. 1; ``wind_rate_along``)
         F_y = m (V dpsi/dt - dW_N/dt sin psi + dW_E/dt cos psi)   (eq. 2; ``-wind_rate_across`` term)
         F_z = m g                                         (eq. 18)
    the thrust components are T cos(phi) sin(theta) = F_x, T sin(phi) = F_y, T cos(phi) cos(theta) = F_z,
    hence T = |F|, theta = atan2(F_x, F_z), phi = atan2(F_y, sqrt(F_x^2 + F_z^2)). This is the exact
    elimination of T and theta by the two algebraic constraints, not an approximation.

    ``wind_rate_along_mps2`` is dW_N/dt cos psi + dW_E/dt sin psi and ``wind_rate_across_mps2`` is
    dW_N/dt sin psi - dW_E/dt cos psi (total derivatives along the flight; zero in the paper).
    """
    m = ac.mass_kg
    fx = drag_N(airspeed_mps, rho_kgpm3, ac) + m * (acceleration_mps2 + wind_rate_along_mps2)
    fy = m * (airspeed_mps * turn_rate_radps - wind_rate_across_mps2)
    fz = m * STANDARD_GRAVITY_MPS2
    horiz = be.sqrt(fx ** 2 + fz ** 2)
    return Trim(thrust_N=be.sqrt(fx ** 2 + fy ** 2 + fz ** 2), pitch_rad=be.atan2(fx, fz),
                roll_rad=be.atan2(fy, horiz))


def cruise_power_W(airspeed_mps, turn_rate_radps, rho_kgpm3: float, ac: AircraftConfig, be=NUMPY,
                   wind_rate_along_mps2=0.0, wind_rate_across_mps2=0.0, acceleration_mps2=0.0):
    """(PowerTerms, Trim) in level flight at airspeed V turning at dpsi/dt (accelerating at dV/dt)."""
    trim = quasi_steady_trim(airspeed_mps, turn_rate_radps, rho_kgpm3, ac, be,
                             wind_rate_along_mps2, wind_rate_across_mps2, acceleration_mps2)
    sin_alpha = level_flight_sin_alpha(trim.pitch_rad, trim.roll_rad, be)
    return power_terms(airspeed_mps, trim.thrust_N, sin_alpha, rho_kgpm3, ac, be), trim


def wind_rate_along_across(dwn_dt_mps2, dwe_dt_mps2, heading_rad, be=NUMPY):
    """The wind's total rate of change along the flight (dW_N/dt, dW_E/dt; m/s^2) projected on the heading psi:
    (along, across) = (dW_N/dt cos psi + dW_E/dt sin psi, dW_N/dt sin psi - dW_E/dt cos psi), the
    ``wind_rate_along_mps2`` / ``wind_rate_across_mps2`` of :func:`quasi_steady_trim` (eqs. 1-2)."""
    return (dwn_dt_mps2 * be.cos(heading_rad) + dwe_dt_mps2 * be.sin(heading_rad),
            dwn_dt_mps2 * be.sin(heading_rad) - dwe_dt_mps2 * be.cos(heading_rad))


# Steps of :func:`induced_velocity` in climbing and descending flight (mission_ocp.py, profiles/full.py): the climb/descent
# envelope (|V_z| <= 0.7 v_h, V 0-95 m/s) converges to < 1e-12 m/s in 6 (test_power).
FLIGHT_NEWTON_STEPS = 6
# Steps in the full mission's NLP (mission_ocp.py; the re-simulation keeps FLIGHT_NEWTON_STEPS): inside the envelope
# the VRS rows allow (descent <= 0.25 v_h at low speed) 4 steps are within 2e-10 v_h of the root (3: 1e-5);
# the paper's routes plan the same energies to 1e-11 with ~1/4 less plan time (fewer Hessian operations).
NLP_FLIGHT_NEWTON_STEPS = 4


def force_power_W(v_n_mps, v_e_mps, v_z_mps, a_n_mps2, a_e_mps2, a_z_mps2, rho_kgpm3, ac: AircraftConfig, be=NUMPY,
                  airspeed_floor_mps=0.0, steps: int = FLIGHT_NEWTON_STEPS, induced_ratio=None):
    """(PowerTerms, (F_n, F_e, F_up)) for an air-relative velocity v and acceleration a in any horizontal frame.

    The point mass (drag D = f q against the air-relative velocity, q = rho |v|^2 / 2; the air mass has no
    vertical motion) needs the rotor force F = m a + (D / |v|) v + m g e_up, so T = |F|. The rotor angle of
    attack alpha is the angle between the air stream and the tip-path plane (it includes the flight-path
    angle): V sin(alpha) = F . v / T, the air stream's component along the thrust axis. Eq. 10 with this
    alpha gives v_i and eq. 14 the climb + parasite power T V sin(alpha) = F . v; in steady flight
    D |v| + m g V_z, i.e. "D V + m g V_z". Hover (v = 0) is the limit: v_i = v_h, P = kappa T v_h + profile.

    ``airspeed_floor_mps`` (> 0 in an NLP) smooths |v| = sqrt(|v|^2 + floor^2) so the expression stays
    differentiable in hover; the product V sin(alpha) = F . v / T stays exact. ``induced_ratio``: v_i / v_h
    given (:func:`power_terms`).
    """
    m, g = ac.mass_kg, STANDARD_GRAVITY_MPS2
    V = be.sqrt(v_n_mps ** 2 + v_e_mps ** 2 + v_z_mps ** 2 + airspeed_floor_mps ** 2)
    d_over_v = ac.drag_area_m2 * 0.5 * rho_kgpm3 * V        # D / |v|
    fn = d_over_v * v_n_mps + m * a_n_mps2
    fe = d_over_v * v_e_mps + m * a_e_mps2
    fu = d_over_v * v_z_mps + m * (g + a_z_mps2)
    T = be.sqrt(fn ** 2 + fe ** 2 + fu ** 2)
    sin_alpha = (fn * v_n_mps + fe * v_e_mps + fu * v_z_mps) / (T * be.fmax(V, 1e-300))   # F.v / (T V); 0 in hover
    return power_terms(V, T, sin_alpha, rho_kgpm3, ac, be, steps, induced_ratio), (fn, fe, fu)


def flight_power_W(airspeed_mps, climb_rate_mps, turn_rate_radps, rho_kgpm3, ac: AircraftConfig, be=NUMPY,
                   wind_rate_along_mps2=0.0, wind_rate_across_mps2=0.0, acceleration_mps2=0.0,
                   vertical_acceleration_mps2=0.0, airspeed_floor_mps=0.0, steps: int = FLIGHT_NEWTON_STEPS):
    """(PowerTerms, Trim) in climbing, descending or hovering flight, the same momentum theory as cruise.

    ``airspeed_mps`` is the horizontal airspeed V_h along the heading, ``climb_rate_mps`` the vertical
    airspeed V_z (positive up). This is :func:`force_power_W` in the heading frame (x along the heading,
    y to its right, up): v = (V_h, 0, V_z), a = (dV_h/dt + dW/dt along, V_h dpsi/dt - dW/dt across,
    dV_z/dt), i.e. the point-mass balance of eqs. 1, 2 and 18 with the vertical acceleration and the vertical
    drag added; T = |F|, theta = atan2(F_x, F_z), phi = atan2(F_y, sqrt(F_x^2 + F_z^2)) as in level flight.
    """
    terms, (fx, fy, fz) = force_power_W(
        airspeed_mps, 0.0 * airspeed_mps, climb_rate_mps, acceleration_mps2 + wind_rate_along_mps2,
        airspeed_mps * turn_rate_radps - wind_rate_across_mps2, vertical_acceleration_mps2, rho_kgpm3, ac, be,
        airspeed_floor_mps, steps)
    return terms, heading_frame_trim(fx, fy, fz, 0.0 * airspeed_mps, be)   # the heading frame: psi = 0


def heading_frame_trim(f_n_N, f_e_N, f_up_N, heading_rad, be=NUMPY) -> Trim:
    """The rotor force (north, east, up) as thrust, tip-path-plane pitch and roll about a heading psi:
    F_x = F_n cos psi + F_e sin psi (along the heading), F_y = -F_n sin psi + F_e cos psi (to its right),
    theta = atan2(F_x, F_up), phi = atan2(F_y, sqrt(F_x^2 + F_up^2)) - the inverse of
    :func:`trim_force_N`."""
    fx = f_n_N * be.cos(heading_rad) + f_e_N * be.sin(heading_rad)
    fy = -f_n_N * be.sin(heading_rad) + f_e_N * be.cos(heading_rad)
    return Trim(thrust_N=be.sqrt(fx ** 2 + fy ** 2 + f_up_N ** 2), pitch_rad=be.atan2(fx, f_up_N),
                roll_rad=be.atan2(fy, be.sqrt(fx ** 2 + f_up_N ** 2)))


def trim_force_N(thrust_N, pitch_rad, roll_rad, heading_rad, be=NUMPY):
    """(F_n, F_e, F_up) of a thrust T on a tip-path plane pitched by theta and rolled by phi about heading psi:
    cos(phi) sin(theta) along the heading, sin(phi) to its right, cos(phi) cos(theta) up."""
    fx = thrust_N * be.cos(roll_rad) * be.sin(pitch_rad)
    fy = thrust_N * be.sin(roll_rad)
    fu = thrust_N * be.cos(roll_rad) * be.cos(pitch_rad)
    return (fx * be.cos(heading_rad) - fy * be.sin(heading_rad), fx * be.sin(heading_rad) + fy * be.cos(heading_rad),
            fu)


def vrs_descent_margin_mps(airspeed_mps, climb_rate_mps, vh_mps, max_descent_rate_vh: float,
                           clear_forward_speed_vh: float, descent_rate_slope: float, smoothing_mps: float,
                           be=NUMPY):
    """Allowed descent rate minus the actual one (m/s); >= 0 keeps the flight out of the vortex-ring state.

    Momentum theory has no valid solution in axial descent between V_z = 0 and -2 v_h (the vortex-ring and
    turbulent-wake states; Leishman, Principles of Helicopter Aerodynamics, 2nd ed. 2006, Sec. 2.13);
    forward speed sweeps the wake away: Johnson, Model for Vortex Ring State Influence on Rotorcraft Flight
    Dynamics, NASA/TP-2005-213477 (2005), Table 4 - VRS inflow from a descent of 0.2 v_h, unstable at about
    0.45-1.5 v_h, none at an edgewise speed >= 0.95 v_h (see the README's model section). The allowed descent
    rate is ``max_descent_rate_vh`` v_h (below the VRS onset) up to ``clear_forward_speed_vh`` v_h of
    forward speed, then grows by ``descent_rate_slope`` per m/s of forward speed beyond it (a softplus of
    width ``smoothing_mps`` joins the two lines, so the constraint is smooth).
    """
    x = (airspeed_mps - clear_forward_speed_vh * vh_mps) / smoothing_mps
    softplus = smoothing_mps * be.log(1 + be.exp(x))
    return max_descent_rate_vh * vh_mps + descent_rate_slope * softplus + climb_rate_mps
