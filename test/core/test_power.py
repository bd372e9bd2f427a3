"""The power model against hand calculations (Table 1, ISA at 1600 ft) and across backends."""

import math

import casadi as ca
import numpy as np
import pytest

from evtol_wind_planner import atmosphere, power
from evtol_wind_planner.config import load_config
from evtol_wind_planner.power import CASADI, NUMPY

# Hand calculation, level unaccelerated flight at V = 50.41 m/s, ISA 487.68 m:
#   T/T0 = (288.15 - 0.0065*487.68)/288.15, rho = 1.225 (T/T0)^4.2559 = 1.1687 kg/m^3
#   q = rho V^2 / 2 = 1484.9 Pa, D = 1.1984 q = 1779.5 N, parasite = D V = 89.70 kW
#   T = sqrt((m g)^2 + D^2) = 28886 N; T_rotor = 7221.6 N; v_h = sqrt(T_rotor/(2 rho A)) = 7.840 m/s
#   alpha = atan(D/(m g)) = 0.06164 rad; fixed point of eq. 10 -> v_i = 1.2174 m/s
#   induced = kappa T v_i = 1.75 * 28886 * 1.2174 = 61.54 kW
#   profile = rho A (Omega R)^3 sigma Cd F_P / 8 = 1.1687*50.26*120.48^3*0.055*0.0089*0.97/8 = 6.097 kW
HAND = {"induced_W": 61.5e3, "parasite_W": 89.7e3, "profile_W": 6.10e3, "total_W": 157.3e3}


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
    terms, trim = power.cruise_power_W(50.41, 0.0, rho, ac)
    for name, expected in HAND.items():
        got = getattr(terms, name)
        assert got == pytest.approx(expected, rel=5e-3), name
    assert trim.roll_rad == 0.0
    assert trim.thrust_N * math.cos(trim.pitch_rad) == pytest.approx(ac.mass_kg * atmosphere.STANDARD_GRAVITY_MPS2)


def test_hover_induced_velocity(ac, rho):
    # eq. 9 with T_rotor = m g / 4: sqrt(7207.9 / (2 * 1.1687 * 50.26)) = 7.833 m/s (7.840 at cruise thrust)
    vh = power.hover_induced_velocity_mps(ac.mass_kg * atmosphere.STANDARD_GRAVITY_MPS2, rho, ac)
    assert vh == pytest.approx(7.84, rel=5e-3)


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
    vh = 7.84
    for V in np.linspace(0.0, 90.0, 91):
        exact = power.induced_velocity_exact(V, math.sin(alpha), vh)
        assert 0 < exact <= vh * (1 + 1e-12)
        # exact is a root of eq. 10
        assert exact == pytest.approx(vh ** 2 / math.hypot(V * math.cos(alpha), V * math.sin(alpha) + exact), abs=1e-12)
        assert abs(power.induced_velocity(V, math.sin(alpha), vh, steps=4) - exact) < 1e-12


@pytest.mark.parametrize("accel", [-1.0, -0.3, 0.0, 0.5, 1.0])
def test_default_newton_steps_are_exact_over_the_planners_envelope(ac, rho, accel):
    # trimmed flight at every airspeed the NLP allows, accelerating and decelerating (negative pitch), turning
    lim = load_config().planner.limits
    assert (lim.min_airspeed_mps, lim.max_acceleration_mps2, lim.max_turn_rate_radps) == (15.0, 1.0, 0.2), \
        "the envelope changed: check power.NEWTON_STEPS against it"
    for V in np.linspace(lim.min_airspeed_mps, lim.max_airspeed_mps, 81):
        for omega in (0.0, 0.05, lim.max_turn_rate_radps):
            tr = power.quasi_steady_trim(V, omega, rho, ac, acceleration_mps2=accel)
            vh = float(power.hover_induced_velocity_mps(tr.thrust_N, rho, ac))
            s_a = math.cos(tr.roll_rad) * math.sin(tr.pitch_rad)
            ref = float(power.induced_velocity(V, s_a, vh, steps=40))
            s = s_a
            assert abs(ref ** 4 + 2 * V * s * ref ** 3 + V * V * ref ** 2 - vh ** 4) < 1e-9 * vh ** 4   # a root of eq. 10
            assert abs(power.induced_velocity(V, s_a, vh) - ref) < 1e-12


def test_numpy_and_casadi_evaluations_agree(ac, rho):
    V, T, th = ca.SX.sym("V"), ca.SX.sym("T"), ca.SX.sym("th")
    sym = power.power_terms(V, T, th, rho, ac, CASADI)
    f = ca.Function("p", [V, T, th], [sym.induced_W, sym.parasite_W, sym.profile_W])
    rng = np.random.default_rng(1)
    for _ in range(50):
        v, t, a = rng.uniform(0, 90), rng.uniform(2.5e4, 4e4), rng.uniform(0, 0.4)
        num = power.power_terms(v, t, a, rho, ac, NUMPY)
        got = [float(x) for x in f(v, t, a)]
        assert got == pytest.approx([num.induced_W, num.parasite_W, num.profile_W], rel=1e-12)


def test_differentiable_root_has_the_implicit_derivative():
    # d v_i / dV from the implicit function theorem on the quartic vs CasADi's derivative of the Newton form
    V, a, vh = ca.SX.sym("V"), 0.06, 7.84
    dvi = ca.Function("d", [V], [ca.jacobian(power.induced_velocity(V, math.sin(a), vh, CASADI), V)])
    for v in (5.0, 30.0, 50.41, 80.0):
        u = power.induced_velocity_exact(v, math.sin(a), vh)
        s = math.sin(a)
        g_u = 4 * u ** 3 + 6 * v * s * u ** 2 + 2 * v ** 2 * u
        g_v = 2 * s * u ** 3 + 2 * v * u ** 2
        assert float(dvi(v)) == pytest.approx(-g_v / g_u, rel=1e-8)
