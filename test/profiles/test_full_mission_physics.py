"""Every sample of a full mission (hovers, vertical climb and descent, the transitions and the cruise) against
momentum theory written in this test (independent_mission.py: eqs. 6-16, ISA density), from the plan's own
kinematics.

The rotor force comes from the KINEMATICS, not from the reported thrust: F = m a + D v / |v| + m g e_up with
the air velocity v = (V cos psi, V sin psi, V_z) rebuilt from the reported horizontal airspeed, heading and
climb rate, and the air-relative acceleration a differentiated here - per mesh interval, the parabola through
its (node, midpoint, node) samples. (The phases are sampled at their mesh nodes and interval midpoints; a
Hermite-Simpson state whose derivative is linear in the interval - controls at the nodes, their mean at the
midpoint - is a parabola, so the derivative is exact up to the solver's tolerance; a model whose force
dropped a term, or reported a force its kinematics do not need, fails.) The reported thrust, pitch, roll and
heading are then checked against that force, and the three power terms against momentum theory with it:
induced kappa T v_i (eq. 10 solved as the quartic by numpy.roots), parasite T V sin(alpha) = F . v (eq. 14 with
alpha between the air stream and the tip-path plane, so it carries the climb and the kinetic power:
D V + m g V_z + m a . v), profile eq. 15 at the sample's ISA density. Wind-rate terms are off (the default,
the paper's): the force sees the air-relative acceleration.
"""

import dataclasses

import numpy as np
import pytest

from evtol_wind_planner.mission import Mission
from evtol_wind_planner.wind import calm, paper_wind

from independent_mission import (differentiate_phase, isa_density, momentum_theory_power, phase_intervals,
                                 rotor_force_N)

KEWR, SOUTH = (40.703869, -74.176071), (40.203523, -74.176071)     # 30 nm due south: NY's headwind route


@pytest.fixture(scope="module")
def plans(config, planner):
    """The calm route between pads at 5 m and 100 m MSL, and the same route in the NY field (eqs. 26-27: a
    ~29 m/s wind over the origin pad, so the pads' air velocity is far from zero); a 300 kWh battery so that
    the windy one (131 kWh + 41 kWh reserve) is an OK plan."""
    b = dataclasses.replace(config.planner.battery, usable_capacity_kWh=300.0)
    out = {}
    for name, m, w in (("calm", Mission.from_degrees(KEWR, SOUTH, origin_elevation_m=5.0,
                                                     destination_elevation_m=100.0), calm()),
                       ("ny", Mission.from_degrees(KEWR, SOUTH), paper_wind("ny"))):
        r = planner.plan(m, w, "wind_optimal", "fixed", profile="full", battery=b)
        assert r.ok, (name, r.message)
        out[name] = r
    return out


def _phase_physics(ac, tr, k):
    """The kinematic rotor force and momentum-theory power terms at the samples of phase k."""
    i = np.flatnonzero(tr.phase_index == k)
    assert np.all(np.diff(i) == 1) and len(phase_intervals(i.size)) >= 1
    t, V, psi, vz = tr.t_s[i], tr.airspeed_mps[i], tr.heading_rad[i], tr.climb_rate_mps[i]
    v = np.stack([V * np.cos(psi), V * np.sin(psi), vz], axis=-1)
    a = np.stack([differentiate_phase(t, v[:, j]) for j in range(3)], axis=-1)
    rho = isa_density(tr.altitude_m[i])
    F = rotor_force_N(ac, rho, v, a)
    return i, v, F, momentum_theory_power(ac, rho, v, F)


# Tolerances, measured on both routes over every phase: the force 3.7e-5 N (of 29 kN), the parasite term
# 1.9e-3 W, the profile term 3e-12 W; the induced term 0.0075 W in the wind and 0.21 W in calm air, where
# hovering with v = 0 meets the NLP's 0.01 m/s airspeed floor (|v| = sqrt(v^2 + floor^2) keeps the NLP
# differentiable; momentum theory gives v_i = v_h (1 - floor^2 / (4 v_h^2) + ...), ~5e-7 of 390 kW).
TOL = {"force_N": 4e-4, "parasite_W": 0.02, "profile_W": 3e-11, "induced_W": {"calm": 2.0, "ny": 0.08}}


@pytest.mark.parametrize("route", ["calm", "ny"])
def test_every_sample_is_momentum_theory_on_its_own_kinematics(config, plans, route):
    from evtol_wind_planner.result import PHASES   # the phase names (they may move with the profiles)

    ac = config.aircraft
    tr = plans[route].trajectory
    assert sorted(np.unique(tr.phase_index)) == list(range(len(PHASES)))
    for k, name in enumerate(PHASES):
        i, v, F, (induced, parasite, profile) = _phase_physics(ac, tr, k)
        # the reported controls are that force: T = |F|, and T, pitch, roll about the heading rebuild it
        T, th, ph, psi = tr.thrust_N[i], tr.pitch_rad[i], tr.roll_rad[i], tr.heading_rad[i]
        fx, fy, fu = T * np.cos(ph) * np.sin(th), T * np.sin(ph), T * np.cos(ph) * np.cos(th)
        F_rep = np.stack([fx * np.cos(psi) - fy * np.sin(psi), fx * np.sin(psi) + fy * np.cos(psi), fu], axis=-1)
        assert np.abs(np.linalg.norm(F, axis=-1) - T).max() < TOL["force_N"], name
        assert np.abs(F - F_rep).max() < TOL["force_N"], name
        # sample by sample, the three terms
        assert np.abs(tr.power_induced_W[i] - induced).max() < TOL["induced_W"][route], name
        assert np.abs(tr.power_parasite_W[i] - parasite).max() < TOL["parasite_W"], name
        assert np.abs(tr.power_profile_W[i] - profile).max() < TOL["profile_W"], name


def test_the_checks_see_climb_drag_and_kinetic_power(config, plans):
    """The terms the check above holds the plan to are not negligible: in the calm vertical climb F . v
    carries m g V_z (~0.15 MW at 5 m/s) and the vertical drag; in the transitions m a . v is tens of kW; over
    the NY pads the air velocity (minus the wind, ~29 m/s) makes the parasite power D V ~17 kW."""
    from evtol_wind_planner.result import PHASES

    ac, g = config.aircraft, 9.80665
    tr = plans["calm"].trajectory
    i, v, F, (_, parasite, _) = _phase_physics(ac, tr, PHASES.index("vertical_climb"))
    assert parasite.max() > 0.9 * ac.mass_kg * g * tr.climb_rate_mps[i].max() > 1e5
    m_a = F - rotor_force_N(ac, isa_density(tr.altitude_m[i]), v, np.zeros_like(v))
    assert np.abs(np.einsum("ij,ij->i", m_a, v)).max() > 1e4        # the climb's start and stop
    i, v, F, _ = _phase_physics(ac, tr, PHASES.index("transition_climb"))
    m_a = F - rotor_force_N(ac, isa_density(tr.altitude_m[i]), v, np.zeros_like(v))
    assert np.abs(np.einsum("ij,ij->i", m_a, v)).max() > 2e4
    tr = plans["ny"].trajectory
    i = np.flatnonzero(tr.phase_index == PHASES.index("takeoff_hover"))
    assert tr.airspeed_mps[i].min() > 20.0 and tr.power_parasite_W[i].min() > 1e4
