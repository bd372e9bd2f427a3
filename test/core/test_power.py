"""The power model against hand calculations (Table 1, ISA at 1600 ft) and across backends."""

import math

import casadi as ca
import numpy as np
import pytest

from evtol_wind_planner import atmosphere, power
from evtol_wind_planner.config import load_config
from evtol_wind_planner.power import CASADI, NUMPY

from independent_flight import eq10_induced_velocity, momentum_theory

# Hand calculation, level unaccelerated flight at V = 50.41 m/s, ISA 487.68 m (printed to 4 figures; the
# tests below redo it in double precision with `momentum_theory`):
#   T/T0 = (288.15 - 0.0065*487.68)/288.15, rho = 1.225 (T/T0)^4.2559 = 1.1687 kg/m^3
#   q = rho V^2 / 2 = 1484.9 Pa, D = 1.1984 q = 1779.5 N, parasite = D V = 89.70 kW
#   T = sqrt((m g)^2 + D^2) = 28886 N; T_rotor = 7221.6 N; v_h = sqrt(T_rotor/(2 rho A)) = 7.840 m/s
#   sin(alpha) = D/T = 0.06160; root of eq. 10 -> v_i = 1.2174 m/s
#   induced = kappa T v_i = 1.75 * 28886 * 1.2174 = 61.54 kW
#   profile = rho A (Omega R)^3 sigma Cd F_P / 8 = 1.1687*50.26*120.48^3*0.055*0.0089*0.97/8 = 6.097 kW
HAND_kW = {"induced_W": 61.54, "parasite_W": 89.70, "profile_W": 6.10, "total_W": 157.34}
# the reference below is the same arithmetic in double precision; power.py agrees with it to 4.4e-16
# (measured: 2 ulp, rounding only). 1e-14 is ~20 x that, room for other libm builds, and ~1e-11 of the
# smallest effect it must catch (dropping eq. 10's 2 V sin(alpha) v_i^3 term moves v_i by 1.5e-3 rel).
EXACT_REL = 1e-14
G = atmosphere.STANDARD_GRAVITY_MPS2


@pytest.fixture(scope="module")
def ac(config):
    return config.aircraft


@pytest.fixture(scope="module")
def rho(ac):
    return atmosphere.density_kgpm3(ac.cruise_altitude_m)


def test_isa_density_matches_the_1976_table():
    # US Standard Atmosphere 1976: 500 m -> 1.1673 kg/m^3, 0 m -> 1.2250, 1000 m -> 1.1117
    assert atmosphere.density_kgpm3(0.0) == pytest.approx(1.2250, abs=1e-4)
    assert atmosphere.density_kgpm3(500.0) == pytest.approx(1.1673, abs=1e-4)
    assert atmosphere.density_kgpm3(1000.0) == pytest.approx(1.1117, abs=1e-4)
    with pytest.raises(ValueError, match="altitude_m"):
        atmosphere.density_kgpm3(20000.0)


def test_cruise_power_terms_match_hand_calculation(ac, rho):
    ref, r = momentum_theory(ac, rho, 50.41, 0.0)
    for name, kW in HAND_kW.items():   # the printed hand calculation, to its 4 figures
        assert ref[name] / 1e3 == pytest.approx(kW, abs=0.006), name
    terms, trim = power.cruise_power_W(50.41, 0.0, rho, ac)
    for name, expected in ref.items():
        assert getattr(terms, name) == pytest.approx(expected, rel=EXACT_REL), name
    assert terms.induced_velocity_mps == pytest.approx(r["vi"], rel=EXACT_REL)
    assert trim.roll_rad == 0.0
    assert trim.thrust_N == pytest.approx(r["T"], rel=EXACT_REL)
    assert trim.thrust_N * math.cos(trim.pitch_rad) == pytest.approx(ac.mass_kg * G, rel=EXACT_REL)


@pytest.mark.parametrize("bank_deg, total_kW", [(0.0, 157.34), (15.0, 161.75), (30.0, 177.84)])
def test_power_in_a_banked_turn_follows_momentum_theory(ac, rho, bank_deg, total_kW):
    """A level turn at V_cruise: the rotor's angle of attack is that of the air stream on the tilted
    disk, sin(alpha) = cos(phi) sin(theta) = D/T, so the parasite power stays D V = 89.70 kW in any bank
    (taking alpha = theta gave D V / cos(phi): 191.7 kW in total at 30 deg)."""
    V = ac.cruise_airspeed_mps
    ref, r = momentum_theory(ac, rho, V, math.radians(bank_deg))
    assert ref["total_W"] / 1e3 == pytest.approx(total_kW, abs=0.006)   # the numbers quoted in the README
    assert ref["parasite_W"] == pytest.approx(r["D"] * V, rel=1e-15)
    terms, trim = power.cruise_power_W(V, r["turn_rate"], rho, ac)
    assert math.degrees(trim.roll_rad) == pytest.approx(bank_deg, abs=1e-12)
    for name, expected in ref.items():
        assert getattr(terms, name) == pytest.approx(expected, rel=EXACT_REL), name
    # the same through the CasADi backend
    w = ca.SX.sym("w")
    sym, _ = power.cruise_power_W(V, w, rho, ac, CASADI)
    assert float(ca.Function("p", [w], [sym.total_W])(r["turn_rate"])) == pytest.approx(ref["total_W"], rel=EXACT_REL)


def test_trim_satisfies_eqs_1_2_18(ac, rho):
    V, omega, accel = 60.0, 0.01, 0.3
    trim = power.quasi_steady_trim(V, omega, rho, ac, acceleration_mps2=accel)
    T, th, ph = trim.thrust_N, trim.pitch_rad, trim.roll_rad
    m, g = ac.mass_kg, atmosphere.STANDARD_GRAVITY_MPS2
    D = power.drag_N(V, rho, ac)
    assert (T * math.cos(ph) * math.sin(th) - D) / m == pytest.approx(accel, rel=1e-12)   # eq. 1
    assert T * math.sin(ph) / m == pytest.approx(V * omega, rel=1e-12)                   # eq. 2
    assert T * math.cos(ph) * math.cos(th) == pytest.approx(m * g, rel=1e-12)           # eq. 18


@pytest.mark.parametrize("alpha", [0.0, 0.02, 0.0616, 0.2, 0.5])
def test_quartic_root_exact_and_differentiable_agree(alpha):
    vh, s = 7.84, math.sin(alpha)
    for V in np.linspace(0.0, 90.0, 91):
        exact = power.induced_velocity_exact(V, s, vh)
        assert 0 < exact <= vh * (1 + 1e-12)
        # exact is the root of eq. 10 as printed
        assert exact == pytest.approx(eq10_induced_velocity(V, s, vh), rel=1e-14, abs=1e-15)   # measured 1.4e-15
        assert abs(power.induced_velocity(V, s, vh, steps=4) - exact) < 1e-12


@pytest.mark.parametrize("accel", [-1.0, -0.3, 0.0, 0.5, 1.0])
def test_default_newton_steps_are_exact_over_the_planners_envelope(ac, rho, accel):
    # trimmed flight at every airspeed the NLP allows, accelerating and decelerating (negative pitch), turning;
    # the rotor sees sin(alpha) = cos(phi) sin(theta), which is smaller in magnitude than sin(theta)
    lim = load_config().planner.limits
    assert (lim.min_airspeed_mps, lim.max_acceleration_mps2, lim.max_turn_rate_radps) == (15.0, 1.0, 0.2), \
        "the envelope changed: check power.NEWTON_STEPS against it"
    worst = 0.0
    for V in np.linspace(lim.min_airspeed_mps, lim.max_airspeed_mps, 81):
        for omega in (0.0, 0.05, lim.max_turn_rate_radps):
            tr = power.quasi_steady_trim(V, omega, rho, ac, acceleration_mps2=accel)
            vh = float(power.hover_induced_velocity_mps(tr.thrust_N, rho, ac))
            s = math.cos(tr.roll_rad) * math.sin(tr.pitch_rad)
            ref = eq10_induced_velocity(V, s, vh)
            worst = max(worst, abs(power.induced_velocity(V, s, vh) - ref))
    assert worst < 1e-13   # measured 2.0e-14 m/s (see power.NEWTON_STEPS)


def test_numpy_and_casadi_evaluations_agree(ac, rho):
    V, T, sa = ca.SX.sym("V"), ca.SX.sym("T"), ca.SX.sym("sin_alpha")
    sym = power.power_terms(V, T, sa, rho, ac, CASADI)
    f = ca.Function("p", [V, T, sa], [sym.induced_W, sym.parasite_W, sym.profile_W])
    rng = np.random.default_rng(1)
    for _ in range(50):
        v, t, a = rng.uniform(0, 90), rng.uniform(2.5e4, 4e4), rng.uniform(0, 0.4)
        num = power.power_terms(v, t, a, rho, ac, NUMPY)
        got = [float(x) for x in f(v, t, a)]
        assert got == pytest.approx([num.induced_W, num.parasite_W, num.profile_W], rel=1e-12)


def test_level_flight_sin_alpha_is_the_air_streams_component_on_the_thrust_axis():
    # the thrust axis of a disk pitched by theta then rolled by phi, in (forward, right, up) axes, is the
    # third column of R_x(phi) R_y(theta) applied to "up"; the air stream is -V forward
    for theta, phi in ((0.06, 0.0), (0.06, math.radians(30)), (-0.2, 0.4), (0.3, -0.7)):
        ry = np.array([[math.cos(theta), 0, math.sin(theta)], [0, 1, 0], [-math.sin(theta), 0, math.cos(theta)]])
        rx = np.array([[1, 0, 0], [0, math.cos(phi), -math.sin(phi)], [0, math.sin(phi), math.cos(phi)]])
        axis = ry @ rx @ np.array([0.0, 0.0, 1.0])
        assert axis == pytest.approx([math.cos(phi) * math.sin(theta), -math.sin(phi), math.cos(phi) * math.cos(theta)])
        stream = np.array([-1.0, 0.0, 0.0])
        assert power.level_flight_sin_alpha(theta, phi) == pytest.approx(-stream @ axis, rel=1e-15, abs=1e-17)


def test_differentiable_root_has_the_implicit_derivative():
    # d v_i / dV from the implicit function theorem on the quartic vs CasADi's derivative of the Newton form
    V, s, vh = ca.SX.sym("V"), math.sin(0.06), 7.84
    dvi = ca.Function("d", [V], [ca.jacobian(power.induced_velocity(V, s, vh, CASADI), V)])
    for v in (5.0, 30.0, 50.41, 80.0):
        u = power.induced_velocity_exact(v, s, vh)
        g_u = 4 * u ** 3 + 6 * v * s * u ** 2 + 2 * v ** 2 * u
        g_v = 2 * s * u ** 3 + 2 * v * u ** 2
        assert float(dvi(v)) == pytest.approx(-g_v / g_u, rel=1e-8)


@pytest.mark.parametrize("bank_deg", [0.0, 15.0, 30.0])
def test_resimulation_power_in_a_steady_turn_follows_momentum_theory(config, ac, rho, bank_deg):
    """The re-simulation (eqs. 1-4 integrated by CVODES) in a steady level turn at V_cruise, controls held
    at the trim of momentum theory: airspeed constant, energy = P t. A constant integrand is integrated
    exactly (measured 6e-16), so 1e-12 only allows for rounding over the steps."""
    from evtol_wind_planner.simulate import Resimulator
    from evtol_wind_planner.wind import calm

    V, phi, duration_s = ac.cruise_airspeed_mps, math.radians(bank_deg), 120.0
    ref, r = momentum_theory(ac, rho, V, phi)
    theta = math.asin(r["sin_alpha"] / math.cos(phi))     # cos(phi) sin(theta) = D / T
    sim = Resimulator(np.array([0.0, 0.5, 1.0]), [np.array([0, 1, 2])], calm(), config)
    out = sim.run(np.full(3, r["T"]), np.full(3, theta), np.full(3, phi), 0.0, duration_s, 0.7, -1.3, V, 0.0,
                  calm(), 0.7, -1.29, 1.0)
    assert out.final_airspeed_mps == pytest.approx(V, abs=1e-9)
    assert out.energy_J == pytest.approx(ref["total_W"] * duration_s, rel=1e-12)


@pytest.mark.parametrize("alpha", [-0.3, 0.0, 0.0616, 0.5])
def test_induced_velocity_residual_vanishes_on_the_root_and_power_terms_take_a_given_ratio(ac, rho, alpha):
    """full_mission.induced_velocity: implicit - eq. 10's residual in units of v_h is zero on the explicit root,
    and power_terms with that v_i / v_h given is the explicit power_terms."""
    s, T = math.sin(alpha), 3.0e4
    vh = float(power.hover_induced_velocity_mps(T, rho, ac))
    for V in (0.5, 10.0, 50.0, 90.0):
        vi = power.induced_velocity_exact(V, s, vh)
        assert abs(power.induced_velocity_residual(V, s, vh, vi / vh)) < 1e-12
        assert power.induced_velocity_residual(V, s, vh, 1.01 * vi / vh) > 0      # increasing through the root
        given = power.power_terms(V, T, s, rho, ac, induced_ratio=vi / vh)
        assert given.total_W == pytest.approx(power.power_terms(V, T, s, rho, ac, steps=8).total_W, rel=1e-12)
        assert abs(given.eq10_residual) < 1e-12
