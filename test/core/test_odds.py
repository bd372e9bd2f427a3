"""The plan's odds in an ensemble (issue 21): the statistics by hand, and a plan flown in members of uniform winds.

Truth: the route due north along a meridian at the fixed cruise airspeed V; members with uniform north winds
W_N = -10, -5, 0, +5, +10 m/s, whose mean is calm. Each member flies the arc d in d / (V + W_N) at the power
P(V) of straight level flight (momentum theory written in test/core/independent_flight.py), so its energy is
P(V) d / (V + W_N); the value at risk, CVaR and the battery's verdicts follow by hand below."""

import dataclasses
import math
import re

import numpy as np
import pytest
from independent_flight import EARTH_RADIUS_M, level_power_W

from evtol_wind_planner.atmosphere import density_kgpm3
from evtol_wind_planner.config import BatteryConfig, ConfigError
from evtol_wind_planner.ensemble import EnsembleWind
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.odds import cvar, report_values, value_at_risk
from evtol_wind_planner.wind import GridWind

ORIGIN, DESTINATION = (40.0, -74.0), (40.5, -74.0)        # 30 nm due north
LAT = np.linspace(39.8, 40.7, 10)
LON = np.linspace(-74.3, -73.7, 7)
W_NORTH = (-10.0, -5.0, 0.0, 5.0, 10.0)
J_PER_KWH = 3.6e6


def uniform_member(wn, we=0.0, name=None):
    shape = (LAT.size, LON.size)
    return GridWind(LAT, LON, np.full(shape, wn), np.full(shape, we), name=name or f"uniform {wn:+g}")


def ensemble(winds=W_NORTH, east=None):
    east = east or (0.0,) * len(winds)
    return EnsembleWind(tuple(uniform_member(n, e) for n, e in zip(winds, east)), tuple(range(len(winds))),
                        name="uniform")


@pytest.fixture(scope="module")
def hand(config):
    """d, V, P(V) and each member's duration and energy, by hand."""
    ac = config.aircraft
    V = ac.cruise_airspeed_mps
    d = math.radians(DESTINATION[0] - ORIGIN[0]) * (EARTH_RADIUS_M + ac.cruise_altitude_m)
    P = float(level_power_W(ac, density_kgpm3(ac.cruise_altitude_m), np.array([V]))[0])
    T = np.array([d / (V + w) for w in W_NORTH])
    return {"d": d, "V": V, "P": P, "T": T, "E": P * T}


# -- the statistics ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("n", [5, 20, 31, 100])
def test_value_at_risk_and_cvar_of_1_to_n(n):
    """x = 1..n shuffled: VaR_0.95 is the ceil(0.95 n)-th value; CVaR the mean of the worst 5 % of the
    probability mass - whole members of mass 1/n and the share of the VaR member that fills the 5 %."""
    x = np.random.default_rng(n).permutation(np.arange(1.0, n + 1))
    k = {5: 5, 20: 19, 31: 30, 100: 95}[n]            # ceil(4.75), 19 exactly, ceil(29.45), 95 exactly
    assert value_at_risk(x) == k
    tail = 0.05                                        # the mass of the worst 5 %
    whole = n - k                                      # members wholly above the VaR, each of mass 1/n
    cv = (sum(range(k + 1, n + 1)) / n + k * (tail - whole / n)) / tail
    assert cvar(x) == pytest.approx(cv, rel=1e-13)
    # Rockafellar-Uryasev: the minimum over c of c + sum (x - c)+ / (n 0.05), a piecewise linear function
    # of c with its kinks at the samples: brute force over them
    ru = min(c + np.sum(np.maximum(x - c, 0)) / (n * tail) for c in x)
    assert cvar(x) == pytest.approx(ru, rel=1e-13)


def test_cvar_of_31_members_by_the_formula_in_the_docstring():
    x = np.arange(1.0, 32.0)
    assert cvar(x) == pytest.approx((31 + 0.55 * 30) / 1.55, rel=1e-14)


def test_infinite_outcomes_decide_the_tail():
    x = np.array([1.0, 2.0, 3.0, np.inf] + [0.5] * 27)                  # 31 values, one infinite
    assert value_at_risk(x) == 3.0 and math.isinf(cvar(x))               # VaR: the 30th; CVaR sees the inf
    x[0] = np.inf
    assert math.isinf(value_at_risk(x))                                  # two infinite: the 30th is inf


# -- a plan in uniform members ---------------------------------------------------------------------------
def test_each_member_flies_the_arc_at_its_ground_speed(planner, config, hand):
    r = planner.plan(Mission.from_degrees(ORIGIN, DESTINATION), ensemble(), "great_circle", "fixed")
    assert r.status == "OK", r.message
    o = r.details["ensemble_odds"]
    # the nominal (the member mean: calm) plan, and every member's flight
    assert r.summary.energy_MJ * 1e6 == pytest.approx(hand["P"] * hand["d"] / hand["V"], rel=1e-7)
    np.testing.assert_allclose(o.duration_s, hand["T"], rtol=1e-8)
    np.testing.assert_allclose(o.energy_J, hand["E"], rtol=1e-8)
    v = report_values(r)
    E = hand["E"] / 1e6
    assert v["ensemble_members"] == 5 and v["ensemble_members_failed"] == 0
    assert v["energy_mean_MJ"] == pytest.approx(E.mean(), rel=1e-8)
    # N = 5: ceil(0.95 * 5) = 5, so the p95 is the largest energy (W_N = -10) and so is the CVaR
    assert v["energy_p95_MJ"] == pytest.approx(E[0], rel=1e-8)
    assert v["energy_max_MJ"] == pytest.approx(E[0], rel=1e-8)
    assert v["energy_cvar95_MJ"] == pytest.approx(E[0], rel=1e-8)
    assert v["duration_p95_s"] == pytest.approx(hand["T"][0], rel=1e-8)
    b = config.planner.battery
    cap = b.usable_capacity_kWh * J_PER_KWH
    assert v["soc_at_landing_p05"] == pytest.approx((cap * b.initial_soc - hand["E"][0]) / cap, rel=1e-8)
    assert v["ensemble_nominal"] == "mean" and v["ensemble_risk"] == "p95" and v["ensemble_plan"] == "nominal"
    assert abs(v["reflight_energy_rel"]) < 1e-9          # calm: the plan re-flown in its own field


@pytest.fixture(scope="module")
def between(config, hand):
    """A battery (reserve: 20 % of its capacity C) between the mean member's need and the worst member's:
    E + 0.2 C <= C holds for the mean energy, not for the worst: C in (E_mean / 0.8, E_worst / 0.8)."""
    lo, hi = hand["E"].mean() / 0.8, hand["E"].max() / 0.8
    C = 0.5 * (lo + hi)
    return BatteryConfig(usable_capacity_kWh=C / J_PER_KWH, initial_soc=1.0, reserve_policy="energy_fraction",
                         reserve_fraction=0.2), C


@pytest.mark.parametrize("risk, status", [("mean", "OK"), ("p95", "INSUFFICIENT_ENERGY"),
                                          ("worst", "INSUFFICIENT_ENERGY")])
def test_the_battery_verdict_follows_the_risk_measure(planner, hand, between, risk, status):
    battery, C = between
    r = planner.plan(Mission.from_degrees(ORIGIN, DESTINATION), ensemble(), "great_circle", "fixed",
                     battery=battery, ensemble={"risk": risk})
    assert r.status == status, r.message
    short = hand["E"] + 0.2 * C - C                       # > 0: the member lands below the reserve
    failing = int(np.sum(short > 0))
    assert report_values(r)["reserve_held_members"] == 5 - failing
    need = hand["E"].mean() if risk == "mean" else hand["E"].max()
    assert r.details["battery"].shortfall_kWh == pytest.approx((need + 0.2 * C - C) / J_PER_KWH, rel=1e-7)
    if status == "OK":
        # the members that land below the reserve are named in a warning
        assert any(f"{failing} of 5 ensemble members land below the reserve" in w for w in r.warnings)
        return
    m = re.search(r"exceeds the usable ([\d.]+) kWh by ([\d.]+) kWh; (\d) of 5 members fail the reserve", r.message)
    assert m, r.message
    assert float(m.group(1)) == pytest.approx(C / J_PER_KWH, abs=0.006)
    assert float(m.group(2)) == pytest.approx((hand["E"].max() + 0.2 * C - C) / J_PER_KWH, abs=0.006)
    assert int(m.group(3)) == failing
    assert r.summary.solver_status == status


def test_a_member_that_cannot_fly_the_track_is_named(planner, config):
    """A member with a 60 m/s crosswind (above V = 50.41 m/s) and one with a 50 m/s headwind (0.41 m/s of
    ground speed, below limits.min_along_track_speed_mps): failures of those members, not exceptions."""
    ens = ensemble(winds=(0.0, 5.0, -50.0, 0.0, 0.0), east=(0.0, 0.0, 0.0, 60.0, 0.0))
    m = Mission.from_degrees(ORIGIN, DESTINATION)
    r = planner.plan(m, ens, "great_circle", "fixed")       # cruise, no battery: no verdict, a warning
    assert r.status == "OK", r.message
    o = r.details["ensemble_odds"]
    assert [n for _, n, _ in o.failures] == [2, 3]
    why = dict((n, text) for _, n, text in o.failures)
    assert re.match(r"headwind 50\.00 m/s leaves a ground speed of 0\.41 m/s \(below "
                    r"limits\.min_along_track_speed_mps 1\) at airspeed 50\.41 m/s at 0\.00 km", why[2])
    assert re.match(r"crosswind 60\.00 m/s reaches the airspeed 50\.41 m/s at 0\.00 km", why[3])
    assert np.isinf(o.energy_J[[2, 3]]).all() and np.isfinite(o.energy_J[[0, 1, 4]]).all()
    v = report_values(r)
    assert v["ensemble_members_failed"] == 2 and math.isinf(v["energy_max_MJ"]) and v["reserve_held_members"] == 3
    assert any("the track cannot be flown in 2 of 5 ensemble members: member 2: headwind" in w for w in r.warnings)
    # battery-checked: p95 tolerates N - ceil(0.95 N) = 0 members that cannot fly: WIND_INFEASIBLE
    r = planner.plan(m, ens, "great_circle", "fixed", battery=config.planner.battery)
    assert r.status == "WIND_INFEASIBLE"
    assert r.message.startswith("ensemble.risk p95: the track cannot be flown in 2 of 5 members (p95 tolerates 0): "
                                "member 2: headwind")


def test_the_nominal_choice(planner, hand):
    """The control (member number 0, here W_N = +5) or a member index as the planning field; the odds are
    the same flights (great circle, fixed speed), the plan's own energy that of its field."""
    ens = EnsembleWind(tuple(uniform_member(w) for w in (5.0, -10.0, -5.0, 0.0, 10.0)), (0, 1, 2, 3, 4))
    m = Mission.from_degrees(ORIGIN, DESTINATION)
    for choice, w in (("control", 5.0), ("1", -10.0), (4, 10.0)):
        r = planner.plan(m, ens, "great_circle", "fixed", ensemble={"nominal": choice})
        assert r.ok, r.message
        assert r.summary.duration_s == pytest.approx(hand["d"] / (hand["V"] + w), rel=1e-7)
        np.testing.assert_allclose(np.sort(r.details["ensemble_odds"].duration_s), np.sort(hand["T"]), rtol=1e-8)
    assert report_values(r)["ensemble_nominal"] == "member 4 (index 4)"
    r = planner.plan(m, ens, "great_circle", "fixed", ensemble={"nominal": 5})
    assert r.status == "INVALID_MISSION" and "member index 5 out of range: 5 members" in r.message
    with pytest.raises(ConfigError, match=r"ensemble\.nominal: value 'median' not allowed; must be 'mean', 'control'"):
        planner.plan(m, ens, "great_circle", "fixed", ensemble={"nominal": "median"})


def test_robust_keeps_the_candidate_of_lowest_risk(planner, hand):
    """wind_optimal at free speed in uniform winds: each candidate flies the great circle at the airspeed best
    for its own wind, so the candidates differ; robust picks the one whose worst member needs least. The
    table carries every candidate with its mean, p95 and max. By hand: a candidate at airspeed V_c needs
    P(V_c) d / (V_c + W_N) in member W_N, most in the headwind member W_N = -10, where the plan made for that
    member (the airspeed best against 10 m/s of headwind) needs least: risk worst keeps member 0."""
    m = Mission.from_degrees(ORIGIN, DESTINATION)
    r = planner.plan(m, ensemble(), "wind_optimal", "free", ensemble={"plan": "robust", "risk": "worst"})
    assert r.ok, r.message
    table = r.details["ensemble_candidates"]
    assert [c["candidate"] for c in table] == ["mean"] + [f"member {n}" for n in range(5)]
    assert all(c["status"] == "OK" and c["members_failed"] == 0 for c in table)
    worst = [c["energy_max_MJ"] for c in table]
    chosen = report_values(r)["ensemble_nominal"]
    assert chosen == table[int(np.argmin(worst))]["candidate"] == "member 0"
    assert report_values(r)["energy_max_MJ"] == pytest.approx(min(worst), rel=1e-12)
    # the choice is no worse than the nominal plan's worst member, which is the first row's
    assert min(worst) <= worst[0]
    for c in table:    # mean <= p95 <= max, and N = 5: p95 is the max
        assert c["energy_mean_MJ"] < c["energy_p95_MJ"] == c["energy_max_MJ"]


def test_a_bad_choice_is_named(config):
    with pytest.raises(ConfigError, match=r"ensemble\.risk: value 'p99' not allowed; choose one of \['mean', 'p95', "
                                          r"'worst'\]"):
        config.planner.ensemble.with_choices(risk="p99")
    with pytest.raises(ConfigError, match=r"ensemble\.plan: value 'best' not allowed"):
        config.planner.ensemble.with_choices(plan="best")
    assert dataclasses.replace(config.planner.ensemble, nominal="7").nominal_choice() == 7


def test_the_full_profile_is_judged_on_the_risk_not_on_its_own_energy(planner, config):
    """profile: full is battery-checked by default; in an ensemble its own verdict is deferred and taken on the
    risk measure: a battery between the members' mean need and the worst member's (each + the reserve, from the
    plan's odds) is OK under risk mean and INSUFFICIENT_ENERGY under worst, the mission summary keeping the
    battery figures of the plan as planned (its own energy)."""
    m = Mission.from_degrees(ORIGIN, DESTINATION)
    first = planner.plan(m, ensemble(), "great_circle", "fixed", profile="full", ensemble={"risk": "mean"})
    o = first.details["ensemble_odds"]
    lo, hi = o.energy_J.mean() + o.reserve_J, o.energy_J.max() + o.reserve_J
    C = 0.5 * (lo + hi)
    b = dataclasses.replace(config.planner.battery, usable_capacity_kWh=C / J_PER_KWH)
    for risk, status in (("mean", "OK"), ("worst", "INSUFFICIENT_ENERGY")):
        r = planner.plan(m, ensemble(), "great_circle", "fixed", profile="full", battery=b, ensemble={"risk": risk})
        assert r.status == status, r.message
        ms = r.details["mission_summary"]
        assert ms["battery_used_kWh"] == pytest.approx(r.summary.energy_MJ / 3.6, rel=1e-12)
        need = o.energy_J.mean() if risk == "mean" else o.energy_J.max()
        assert r.details["battery"].used_kWh == pytest.approx(need / J_PER_KWH, rel=1e-9)
