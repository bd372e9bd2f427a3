"""profile: full - vertiport to vertiport as one NLP (profiles/full.py, mission_ocp.py), checked against first principles."""

import dataclasses
import math

import numpy as np
import pytest

from evtol_wind_planner.config import load_config
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.result import PHASES
from evtol_wind_planner.planner import Planner
from evtol_wind_planner.wind import calm

G = 9.80665
KEWR = (40.703869, -74.176071)
SOUTH = (40.203523, -74.176071)      # 30 nm due south


def _isa_rho(h):
    T = 288.15 - 0.0065 * h
    return 101325.0 * (T / 288.15) ** (G / (287.05287 * 0.0065)) / (287.05287 * T)


@pytest.fixture(scope="module")
def planner():
    return Planner(load_config())


@pytest.fixture(scope="module")
def mission():
    return Mission.from_degrees(KEWR, SOUTH, origin_elevation_m=5.0, destination_elevation_m=100.0)


@pytest.fixture(scope="module")
def full_fixed(planner, mission):
    r = planner.plan(mission, calm(), "wind_optimal", "fixed", profile="full")
    assert r.ok, r.message
    return r


def test_profile_cruise_is_the_default_and_unchanged(planner, mission):
    a = planner.plan(mission, calm(), "wind_optimal", "fixed")
    b = planner.plan(mission, calm(), "wind_optimal", "fixed", profile="cruise")
    assert a.summary.energy_MJ == b.summary.energy_MJ and "mission_summary" not in a.details


def test_phases_sum_to_the_mission_and_bound_it_below(planner, mission, full_fixed):
    s = full_fixed.summary_dict()
    ph = s["phases"]
    assert [p["name"] for p in ph] == list(PHASES)
    tr = full_fixed.trajectory
    # Each phase's reported energy and duration against the trajectory's own samples (not against the sums,
    # which hold by construction). A phase is sampled at its mesh nodes and interval midpoints (2 N + 1
    # samples); Simpson's rule on each (node, midpoint, node) triple of the reported power over the reported
    # time stamps is the energy of the collocation's quadrature: measured within 7e-14 (relative) of the
    # reported phase energies, so 1e-12. A trapezoid on the same samples is 1e-4 .. 4e-3 off (measured): it
    # could not tell a missing term from its own error.
    ends, energies = [], []
    for k, name in enumerate(PHASES):
        i = np.flatnonzero(tr.phase_index == k)
        assert i.size % 2 == 1 and np.all(np.diff(i) == 1), name          # contiguous, 2 N + 1 samples
        t, P = tr.t_s[i], tr.power_W[i]
        simpson = sum((t[j + 2] - t[j]) / 6 * (P[j] + 4 * P[j + 1] + P[j + 2]) for j in range(0, i.size - 1, 2))
        assert simpson / 1e6 == pytest.approx(ph[k]["energy_MJ"], rel=1e-12), name
        # the phase lasts from its first sample to its last: measured 2e-13 s
        assert t[-1] - t[0] == pytest.approx(ph[k]["duration_s"], abs=2e-12), name
        ends.append((t[0], t[-1]))
        energies.append(simpson)
    assert sum(energies) / 1e6 == pytest.approx(s["mission_energy_MJ"], rel=1e-12)
    assert sum(energies) / 1e6 == pytest.approx(full_fixed.summary.energy_MJ, rel=1e-12)
    # each phase starts where the previous ends (measured: the same time stamp), the mission's duration is
    # first to last sample
    assert all(b[0] == pytest.approx(a[1], abs=1e-9) for a, b in zip(ends[:-1], ends[1:]))
    assert tr.t_s[-1] - tr.t_s[0] == pytest.approx(full_fixed.summary.duration_s, abs=2e-12)
    cruise = planner.plan(mission, calm(), "wind_optimal", "fixed")
    h_c = 487.68
    bound = cruise.summary.energy_MJ + 2940.0 * G * (h_c - 5.0) / 1e6    # potential energy from the origin pad
    assert s["mission_energy_MJ"] >= bound
    assert s["cruise_altitude_m"] == pytest.approx(h_c, abs=1e-6)
    # altitudes: the pads at the mission's elevations, the cruise at 1600 ft
    assert tr.altitude_m[0] == pytest.approx(5.0, abs=1e-9) and tr.altitude_m[-1] == pytest.approx(100.0, abs=1e-9)
    k = tr.phase_index == PHASES.index("cruise")
    assert np.allclose(tr.altitude_m[k], h_c, atol=1e-6)


def test_hover_power_is_momentum_theory(full_fixed):
    tr = full_fixed.trajectory
    k = tr.phase_index == PHASES.index("takeoff_hover")
    rho = _isa_rho(5.0)
    T = 2940.0 * G
    vh = math.sqrt(T / 4 / (2 * rho * 50.26))
    hover = 1.75 * T * vh + rho * 50.26 * (30.12 * 4) ** 3 * 0.055 * 0.0089 * 0.97 / 8
    assert np.allclose(tr.power_W[k], hover, rtol=1e-6)   # the NLP's airspeed floor 0.01 m/s: < 1e-7
    assert full_fixed.summary_dict()["phases"][0]["duration_s"] == pytest.approx(15.0, rel=1e-6)  # hover_min_s


def test_resimulation_miss_and_energy(full_fixed):
    # r.ok already means the miss is within 0.1 % of the route (55 m) and the energy within 1e-3: assert what
    # the re-simulation (CVODES on the reported controls) measures instead - 0.14 m and +1.4e-5 on this
    # route - with ~7x margins, so a re-simulated flight that drifts by metres (a drag or force model the NLP
    # and the re-simulation no longer share) fails here while the plan is still accepted
    assert 0.0 <= full_fixed.summary.resim_miss_m < 1.0
    assert abs(full_fixed.summary.resim_energy_rel) < 1e-4


def test_descent_stays_out_of_the_vortex_ring_state(full_fixed):
    fm = load_config().planner.full_mission
    tr = full_fixed.trajectory
    rho = np.array([_isa_rho(h) for h in tr.altitude_m])
    vh = np.sqrt(2940.0 * G / 4 / (2 * rho * 50.26))
    V, vz = tr.airspeed_mps, tr.climb_rate_mps
    slow = V < fm.vrs_clear_forward_speed_vh * vh - 3 * fm.vrs_smoothing_mps
    assert slow.sum() > 10
    # below the clearing forward speed the descent rate stays under r0 v_h (softplus adds < 0.025 m/s here)
    assert np.all(-vz[slow] <= fm.vrs_max_descent_rate_vh * vh[slow] + 0.025)
    # and the limit binds: the vertical descent runs at it
    k = tr.phase_index == PHASES.index("vertical_descent")
    assert np.max(-vz[k]) == pytest.approx(fm.vrs_max_descent_rate_vh * vh[k].max(), rel=0.01)


@pytest.mark.slow
def test_without_the_vrs_limit_the_descent_would_enter_it(planner, mission, full_fixed):
    # the check above can fail: with the limit lifted the vertical descent goes faster than r0 v_h
    fm = planner.config.planner.full_mission
    loose = Planner(planner.config.with_planner(full_mission=dataclasses.replace(
        fm, vrs_max_descent_rate_vh=1.9, vrs_clear_forward_speed_vh=0.1)))
    r = loose.plan(mission, calm(), "wind_optimal", "fixed", profile="full")
    assert r.ok, r.message
    tr = r.trajectory
    k = tr.phase_index == PHASES.index("vertical_descent")
    vh = math.sqrt(2940.0 * G / 4 / (2 * _isa_rho(100.0) * 50.26))
    assert np.max(-tr.climb_rate_mps[k]) > 1.5 * fm.vrs_max_descent_rate_vh * vh
    assert r.summary.energy_MJ < full_fixed.summary.energy_MJ     # the limit costs energy


@pytest.mark.slow
def test_free_speed_is_not_pinned_at_the_cruise_ends(planner, mission):
    r = planner.plan(mission, calm(), "wind_optimal", "free", profile="full")
    assert r.ok, r.message
    tr = r.trajectory
    k = tr.phase_index == PHASES.index("cruise")
    V = tr.airspeed_mps[k]
    assert abs(V[0] - 50.41) > 1.0 and abs(V[-1] - 50.41) > 1.0
    # no re-acceleration spike at the end of the cruise: the cruise's power stays within 2 % of its median
    P = tr.power_W[k]
    assert P.max() < 1.02 * np.median(P)
    cruise_only = planner.plan(mission, calm(), "wind_optimal", "free")
    assert cruise_only.trajectory.power_W.max() > 1.1 * np.median(cruise_only.trajectory.power_W)


def _reserve_kWh(cfg, altitude_m):
    """The configured reserve policy written out (planner.yaml: 20 minutes at the best-endurance power, the
    minimum over the airspeed limits of level-flight momentum theory; independent_flight, eq. 10 by
    bisection), minimised here by scipy's bounded Brent."""
    from scipy.optimize import minimize_scalar

    from independent_flight import level_power_W

    b, lim = cfg.planner.battery, cfg.planner.limits
    assert b.reserve_policy == "best_endurance_minutes"
    best = minimize_scalar(lambda V: float(level_power_W(cfg.aircraft, _isa_rho(altitude_m), V)),
                           bounds=(lim.min_airspeed_mps, lim.max_airspeed_mps), method="bounded",
                           options={"xatol": 1e-8})
    assert lim.min_airspeed_mps + 1 < best.x < lim.max_airspeed_mps - 1      # an interior minimum (~33 m/s)
    return best.fun * 60.0 * b.reserve_minutes / 3.6e6


def test_battery_of_a_full_mission(full_fixed):
    s = full_fixed.summary_dict()
    cfg = load_config()
    b = cfg.planner.battery
    tr = full_fixed.trajectory
    # the energy drawn: the reported power over the reported time, Simpson per (node, midpoint, node) of each
    # phase (see above; measured 7e-14 of the phases' quadrature)
    used_J = 0.0
    for k in range(len(PHASES)):
        i = np.flatnonzero(tr.phase_index == k)
        t, P = tr.t_s[i], tr.power_W[i]
        used_J += sum((t[j + 2] - t[j]) / 6 * (P[j] + 4 * P[j + 1] + P[j + 2]) for j in range(0, i.size - 1, 2))
    used = used_J / 3.6e6
    assert s["battery_used_kWh"] == pytest.approx(used, rel=1e-12)
    # the reserve computed here: 41.47 kWh, measured equal to the reported one to 2e-16 (relative). Not 10x
    # that: two minimisers stop within their xatol of a flat minimum, where the power error is second order
    # in the airspeed error (< 1e-12 relative at xatol 1e-6); 1e-11 allows another minimiser, not another model
    reserve = _reserve_kWh(cfg, 487.68)
    assert s["reserve_kWh"] == pytest.approx(reserve, rel=1e-11)
    available = b.initial_soc * b.usable_capacity_kWh
    assert s["soc_at_landing"] == pytest.approx((available - used) / b.usable_capacity_kWh, rel=1e-12)
    # 150 kWh hold the mission (56.7 kWh) and the reserve with ~52 kWh to spare: OK, negative shortfall
    assert s["battery_shortfall_kWh"] == pytest.approx(used + reserve - available, rel=1e-11)
    assert full_fixed.status == "OK" and s["battery_shortfall_kWh"] < -50.0


@pytest.mark.slow
def test_mesh_converged(planner, mission):
    # the dynamics' mesh convergence, without the approach surfaces: with them the two meshes settle in
    # different local optima of the descent (257 s against 300 s, 0.13 % apart; measured) - a property of the
    # nonconvex surface rows, not of the mesh (test_surfaces.py tests the surfaces)
    c = planner.config
    fm, tc = dataclasses.replace(c.planner.full_mission, surfaces=False), c.planner.transcription
    coarse = Planner(c.with_planner(full_mission=fm))
    fine = Planner(c.with_planner(
        full_mission=dataclasses.replace(fm, hover_segments=2 * fm.hover_segments,
                                         vertical_segments=2 * fm.vertical_segments,
                                         transition_segments=2 * fm.transition_segments),
        transcription=dataclasses.replace(tc, segments=2 * tc.segments)))
    a, r = (p.plan(mission, calm(), "wind_optimal", "fixed", profile="full") for p in (coarse, fine))
    assert a.ok and r.ok, (a.message, r.message)
    assert abs(r.summary.energy_MJ - a.summary.energy_MJ) < 1e-3 * r.summary.energy_MJ


@pytest.mark.slow
def test_warm_replan_after_a_wind_update_equals_the_cold_plan(planner, mission):
    # without the approach surfaces: with them the NLP has local optima ~0.03 % apart and the warm start
    # found the lower one (207.471 against 207.536 MJ cold; measured) - the warm start's consistency is
    # tested where the problem has one optimum near both starts
    from evtol_wind_planner.wind import uniform

    c = planner.config
    bare = Planner(c.with_planner(full_mission=dataclasses.replace(c.planner.full_mission, surfaces=False)))
    before = bare.plan(mission, calm(), "wind_optimal", "fixed", profile="full")
    w = uniform(1.0, -1.0)
    warm = bare.plan(mission, w, "wind_optimal", "fixed", profile="full", warm_start=before)
    cold = bare.plan(mission, w, "wind_optimal", "fixed", profile="full")
    assert before.ok and warm.ok and cold.ok
    assert warm.summary.iterations < cold.summary.iterations
    assert warm.summary.energy_MJ == pytest.approx(cold.summary.energy_MJ, rel=1e-6)


def test_warm_from_last_starts_the_next_route_from_the_previous_solution():
    # without the approach surfaces: with them the NLP has local optima 0.03-0.13 % apart and the warm and the
    # cold solve may settle in different ones (measured with full_mission.mu_init 1e-4: warm 207.031 MJ, cold
    # 206.938 MJ on the second route) - this test is about where the warm start starts, not about that
    cfg = load_config()
    bare = cfg.with_planner(full_mission=dataclasses.replace(cfg.planner.full_mission, surfaces=False))
    planner = Planner(bare)
    warm_cfg = bare.with_planner(full_mission=dataclasses.replace(bare.planner.full_mission, warm_from_last=True))
    warm = Planner(warm_cfg)
    first, second = Mission.from_degrees(KEWR, SOUTH), Mission.from_degrees((40.71, -74.17), (40.195, -74.18))
    a = warm.plan(first, calm(), "wind_optimal", "fixed", profile="full")
    a_cold = planner.plan(first, calm(), "wind_optimal", "fixed", profile="full")
    assert a.summary.energy_MJ == a_cold.summary.energy_MJ   # no history yet: the cold plan itself
    b = warm.plan(second, calm(), "wind_optimal", "fixed", profile="full")
    b_cold = planner.plan(second, calm(), "wind_optimal", "fixed", profile="full")
    assert b.ok and b_cold.ok
    assert b.summary.iterations < b_cold.summary.iterations / 2    # measured 5 against 40
    # calm air: the same optimum to IPOPT's tolerance (tol 1e-9; measured 1.7e-9 with the adaptive warm start,
    # 6e-12 with the monotone one)
    assert b.summary.energy_MJ == pytest.approx(b_cold.summary.energy_MJ, rel=1e-8)
    assert (a.details["start"], b.details["start"]) == ("cold", "warm_from_last")
    # end points ~1 km from the last ones start warm; a route elsewhere (here 30 nm east of the last) starts
    # cold - from another of the paper's routes a warm start took up to 500 iterations and accepted optima 2-4 %
    # dearer (measured; full_mission.warm_from_last_max_shift_m)
    east = Mission.from_degrees((40.195, -73.5), (40.195, -72.85))
    c = warm.plan(east, calm(), "wind_optimal", "fixed", profile="full")
    c_cold = planner.plan(east, calm(), "wind_optimal", "fixed", profile="full")
    assert c.details["start"] == "cold" and c.summary.energy_MJ == c_cold.summary.energy_MJ
    # and so does the same route in a wind 5 m/s different (a 10 m/s change took 94-245 iterations warm)
    from evtol_wind_planner.wind import uniform

    d = warm.plan(east, uniform(5.0, 0.0), "wind_optimal", "fixed", profile="full")
    assert d.details["start"] == "cold"


@pytest.mark.slow
@pytest.mark.parametrize("case, speed", [("dfw", "fixed"), ("ny", "free")])
def test_the_papers_tailwind_routes_fly_vertiport_to_vertiport(planner, case, speed):
    # Over the pad the aircraft holds its position, so its air velocity is minus the wind: with the wind
    # behind the route it points backwards. A heading state had to turn 180 deg through zero airspeed in the
    # transition and the re-simulation missed the pad (563 m, DFW, free) or the energy (+0.16 %); the
    # Cartesian air velocity passes straight through. Checked here: the plan is accepted and its track
    # ends on the pad, against a haversine written in this test.
    from evtol_wind_planner.paper import ROUTES
    from evtol_wind_planner.wind import paper_wind

    rt = next(r for r in ROUTES if r.case == case and r.scenario == "tailwind")
    m = Mission.from_degrees(rt.origin_deg, rt.destination_deg)
    r = planner.plan(m, paper_wind(rt.wind), "wind_optimal", speed, profile="full")
    assert r.ok, r.message
    # the re-simulation (CVODES on the rotor force rebuilt from the reported controls) ends on the pad: measured
    # 0.10 m / 0.04 m and |energy difference| <= 1.5e-5 (the acceptance check allows 55 m and 1e-3)
    assert r.summary.resim_miss_m < 1.0 and abs(r.summary.resim_energy_rel) < 1e-4
    tr = r.trajectory
    # the tailwind is behind the route in the cruise: ground speed above the airspeed there
    k = tr.phase_index == PHASES.index("cruise")
    assert np.median(tr.ground_speed_mps[k] - tr.airspeed_mps[k]) > 5.0
    # and over the origin pad the air velocity points against the route: heading and course ~180 deg apart
    k0 = tr.phase_index == PHASES.index("takeoff_hover")
    course = math.atan2(math.sin(m.destination_lon - m.origin_lon) * math.cos(m.destination_lat),
                        math.cos(m.origin_lat) * math.sin(m.destination_lat)
                        - math.sin(m.origin_lat) * math.cos(m.destination_lat) * math.cos(m.destination_lon - m.origin_lon))
    diff = np.angle(np.exp(1j * (tr.heading_rad[k0] - course)))
    assert np.all(np.abs(diff) > math.radians(120))
    # full_mission.monotone_altitude (default): the climbing transition climbs, the descent descends (HS
    # midpoints may sit a few cm off the nodes' line)
    for name, sign in (("transition_climb", 1.0), ("descent", -1.0)):
        h = tr.altitude_m[tr.phase_index == PHASES.index(name)]
        assert np.all(sign * np.diff(h) > -0.5), name


@pytest.mark.slow
def test_without_monotone_altitude_the_tailwind_transition_dives_for_a_sliver_of_energy(planner):
    # the assertion above can fail: left free, the DFW tailwind transition climbs, dives some 25 m per
    # sample to gain speed and climbs again, for less than 0.1 % of the mission energy
    from evtol_wind_planner.paper import ROUTES
    from evtol_wind_planner.wind import paper_wind

    rt = next(r for r in ROUTES if r.case == "dfw" and r.scenario == "tailwind")
    m = Mission.from_degrees(rt.origin_deg, rt.destination_deg)
    fm = planner.config.planner.full_mission
    free = Planner(planner.config.with_planner(full_mission=dataclasses.replace(fm, monotone_altitude=False)))
    a = planner.plan(m, paper_wind(rt.wind), "wind_optimal", "fixed", profile="full")
    b = free.plan(m, paper_wind(rt.wind), "wind_optimal", "fixed", profile="full")
    assert a.ok and b.ok, (a.message, b.message)
    h = b.trajectory.altitude_m[b.trajectory.phase_index == PHASES.index("transition_climb")]
    assert np.min(np.diff(h)) < -5.0
    assert 0.0 < 1 - b.summary.energy_MJ / a.summary.energy_MJ < 1e-3


@pytest.mark.slow
def test_fixed_speed_caps_the_transitions_at_V_ref_into_a_headwind(planner):
    # speed=fixed holds V_ref in the cruise; the transitions accelerate to it and decelerate from it, never
    # faster. Into NY's headwind flying faster than V_ref pays: uncapped the transitions did (and that mission
    # cost 7.9 MJ less than the cruise-only plan at V_ref), with speed=free they still do (below)
    from evtol_wind_planner.paper import ROUTES
    from evtol_wind_planner.wind import paper_wind

    rt = next(r for r in ROUTES if r.case == "ny" and r.scenario == "headwind")
    m, ny = Mission.from_degrees(rt.origin_deg, rt.destination_deg), paper_wind(rt.wind)
    V_ref = 50.41
    fixed = planner.plan(m, ny, "wind_optimal", "fixed", profile="full")
    free = planner.plan(m, ny, "wind_optimal", "free", profile="full")
    assert fixed.summary.energy_MJ > 0 and free.summary.energy_MJ > 0, (fixed.message, free.message)
    for r, capped in ((fixed, True), (free, False)):
        tr = r.trajectory
        for name in ("transition_climb", "descent"):
            V = tr.airspeed_mps[tr.phase_index == PHASES.index(name)]
            if capped:
                # IPOPT's tol 1e-9 on (|v_h| / 95 m/s)^2 allows ~1e-7 m/s; measured 4e-13
                assert V.max() <= V_ref + 1e-6, name
                # the cap binds, not only at the junction: within 1e-4 m/s at >= 2 samples (with the approach
                # surfaces IPOPT leaves the climb's 37 capped samples ~3e-6 m/s below V_ref; measured)
                assert np.sum(np.abs(V - V_ref) < 1e-4) >= 2, name
            else:
                assert V.max() > V_ref + 5.0, name
    s = fixed.summary_dict()
    # slower than it would like into the headwind: dearer than the cruise-only plan at V_ref over the route
    cruise_only = planner.plan(m, ny, "wind_optimal", "fixed")
    assert s["mission_energy_MJ"] > cruise_only.summary.energy_MJ
    # the bound that holds in any wind: the climb lifts 2940 kg by 487.68 m from the sea-level pad, and no phase
    # gets energy back (P >= 0), so the phases other than the cruise cost at least m g h
    rest = sum(p["energy_MJ"] for p in s["phases"] if p["name"] != "cruise")
    assert rest >= 2940.0 * G * 487.68 / 1e6


@pytest.mark.slow
@pytest.mark.parametrize("rate_terms", [False, True])
def test_wind_rate_terms_in_the_full_mission(planner, rate_terms):
    # model.include_wind_rate_terms: the rotors accelerate the ground velocity v + W, so the rotor force is
    # F = m (a + dW/dt) + D v / |v| + m g e_up. A field whose north wind grows by ~10 m/s over the route
    # (W_N = b_N (lat - lat_o)): along the flight dW_N/dt = b_N dlat/dt = b_N (v_N + W_N) / (R + h).
    # Checked at the cruise's samples from the reported force, air velocity and acceleration, with the
    # drag and the rate written here; off (the default, the paper's), the residual is zero.
    from evtol_wind_planner.wind import LinearWind

    m = Mission.from_degrees(KEWR, SOUTH)
    b_N = 10.0 / (m.origin_lat - m.destination_lat)
    field = LinearWind(-b_N * m.origin_lat, b_N, 0.0, 0.0, 0.0, 0.0, name="north gradient")
    cfg = planner.config
    p = planner if not rate_terms else Planner(cfg.with_planner(
        model=dataclasses.replace(cfg.planner.model, include_wind_rate_terms=True)))
    r = p.plan(m, field, "wind_optimal", "fixed", profile="full")
    assert r.ok, r.message
    # the re-simulation, with the same terms, lands on the pad (measured < 1 m; the check allows 55 m)
    assert r.summary.resim_miss_m < 5.0 and abs(r.summary.resim_energy_rel) < 3e-4     # measured 6e-5
    o = r.details["phase_outputs"][PHASES.index("cruise")]
    rho = np.array([_isa_rho(h) for h in o["h"]])
    floor = cfg.planner.full_mission.airspeed_floor_mps
    speed = np.sqrt(o["van"] ** 2 + o["vae"] ** 2 + o["vz"] ** 2 + floor ** 2)
    drag_n = 1.1984 * 0.5 * rho * speed * o["van"]
    residual = o["Fn"] - 2940.0 * o["an"] - drag_n
    lat_dot = (o["van"] + o["wn"]) / (6371008.8 + o["h"])
    rate_term = 2940.0 * b_N * lat_dot            # m dW_N/dt along the flight
    # ~26 N at every cruise sample (1.5 % of the drag), 500x the residual's tolerance below: with the terms
    # off the residual must be zero, not this; with them on it must be this, not zero
    assert np.all(np.abs(rate_term) > 20.0)
    expected = rate_term if rate_terms else 0.0 * lat_dot
    # the ISA density here vs the model's: ~1e-6 relative of a 1800 N drag
    assert np.allclose(residual, expected, atol=0.05), np.max(np.abs(residual - expected))
    if rate_terms:
        # the same terms in the cruise profile (eqs. 1-2 in heading/airspeed form, ocp.py) move NY's headwind
        # route by the same fraction: measured -0.191 % (full mission) and -0.195 % (cruise only)
        from evtol_wind_planner.paper import ROUTES
        from evtol_wind_planner.wind import paper_wind

        rt = next(x for x in ROUTES if x.case == "ny" and x.scenario == "headwind")
        mm, ny = Mission.from_degrees(rt.origin_deg, rt.destination_deg), paper_wind(rt.wind)
        change = {prof: p.plan(mm, ny, "wind_optimal", "fixed", profile=prof).summary.energy_MJ
                  / planner.plan(mm, ny, "wind_optimal", "fixed", profile=prof).summary.energy_MJ - 1
                  for prof in ("full", "cruise")}
        assert change["cruise"] < -1e-3
        assert change["full"] == pytest.approx(change["cruise"], rel=0.05)


def test_the_whole_mission_refuses_a_scheme_it_does_not_transcribe(mission):
    # transcription.scheme: radau was silently flown with Hermite-Simpson; now it is refused by name (the cruise
    # profile keeps Radau: docs/decisions.md)
    cfg = load_config()
    radau = cfg.with_planner(transcription=dataclasses.replace(cfg.planner.transcription, scheme="radau"))
    r = Planner(radau).plan(mission, calm(), profile="full")
    assert r.status == "INVALID_MISSION" and "transcription.scheme: 'radau'" in r.message
    assert Planner(radau).plan(mission, calm()).ok          # the cruise plans with it
