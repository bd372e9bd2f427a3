"""Vertiport approach and departure surfaces (issue 20, profile: full): within ``surface_extent_m`` of a pad
the whole mission keeps above a surface rising 1 in ``surface_slope`` from the edge of the pad's FATO (14 CFR
77.23(d)(2): 8:1 for 4,000 ft). Every expected height is worked out here from the plan's samples and a
haversine distance written in this file; the plan's own report is compared with it, not used for it."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from independent_flight import EARTH_RADIUS_M

from evtol_wind_planner.config import ConfigError, load_planner
from evtol_wind_planner.mission import Mission, MissionError, PadSettings
from evtol_wind_planner.planner import Planner
from evtol_wind_planner.profiles.pads import below_surface
from evtol_wind_planner.wind import calm

KEWR, SOUTH = (40.703869, -74.176071), (40.203523, -74.176071)     # 30 nm due south
SLOPE, EXTENT_M, FATO_M = 8.0, 1219.2, 15.0                          # planner.yaml's defaults, restated


def haversine_m(lat1, lon1, lat2, lon2):
    """Distance on the sphere of the IUGG mean radius (m), radians in."""
    a = np.sin((lat2 - lat1) / 2) ** 2 + np.cos(lat1) * np.cos(lat2) * np.sin((lon2 - lon1) / 2) ** 2
    return 2.0 * EARTH_RADIUS_M * np.arcsin(np.sqrt(a))


def margins_m(result, pad_deg, elevation_m=0.0, slope=SLOPE, extent_m=EXTENT_M, fato_m=FATO_M):
    """Height (m) above its surface of each sample over it - beyond the FATO's edge (on the FATO the aircraft
    stands on the pad) and within ``extent_m`` of the pad: h - elev - (d - R_fato) / slope."""
    tr = result.trajectory
    d = haversine_m(tr.lat_rad, tr.lon_rad, math.radians(pad_deg[0]), math.radians(pad_deg[1]))
    near = (d > fato_m) & (d <= extent_m)
    return tr.altitude_m[near] - elevation_m - (d[near] - fato_m) / slope


@pytest.fixture(scope="module")
def battery(config):
    return dataclasses.replace(config.planner.battery, usable_capacity_kWh=400.0)


@pytest.fixture(scope="module")
def bare_planner(config):
    fm = dataclasses.replace(config.planner.full_mission, surfaces=False)
    return Planner(config.with_planner(full_mission=fm))


@pytest.fixture(scope="module")
def calm_plans(planner, bare_planner, battery):
    """The calm route with the surfaces (the default) and without them."""
    m = Mission.from_degrees(KEWR, SOUTH)
    out = {name: p.plan(m, calm(), "wind_optimal", "fixed", profile="full", battery=battery)
           for name, p in (("surfaces", planner), ("bare", bare_planner))}
    for name, r in out.items():
        assert r.ok, (name, r.message)
    return out


def test_the_departure_and_the_arrival_keep_above_8_to_1(calm_plans):
    # every sample within 1219.2 m of either pad at or above its surface (the NLP's row rounds the surface's
    # kinks above the exact one; the samples lie between its nodes: -0.07 m allows for that); the surface
    # binds (the plan without it goes below): touched within its rounding's 2.7 m at 8:1 (15 m + 6.2 m of
    # rise at the FATO's edge, 30 m * (sqrt 2 - 1) / 2 at the extent)
    r = calm_plans["surfaces"]
    least = []
    for pad in (KEWR, SOUTH):
        m = margins_m(r, pad)
        assert m.size >= 5                        # the transitions are sampled over the surface
        assert m.min() >= -0.07, (pad, m.min())
        least.append(m.min())
    assert min(least) <= 3.0, least               # active: touching a surface somewhere (the arrival's)


def test_without_the_surfaces_the_plan_goes_below_them(calm_plans):
    # the energy-optimal transitions are shallow: tens of metres under an 8:1 surface (measured -85 m)
    bare = calm_plans["bare"]
    assert min(margins_m(bare, KEWR).min(), margins_m(bare, SOUTH).min()) < -50.0


def test_the_report_states_the_margin(calm_plans):
    for name, r in calm_plans.items():
        expected = min(margins_m(r, KEWR).min(), margins_m(r, SOUTH).min())
        ms = r.details["mission_summary"]
        assert ms["min_surface_margin_m"] == pytest.approx(expected, abs=1e-3)
        assert ms["min_surface_pad"] in ("origin", "destination")


def test_the_surfaces_cost_little_energy(calm_plans):
    # a steeper climb and descent near the pads: dearer than the unconstrained optimum (it is a relaxation),
    # by well under 1 % of the mission (measured 0.35 %)
    e, e_bare = (calm_plans[k].summary.energy_MJ for k in ("surfaces", "bare"))
    assert e_bare <= e + 1e-6 * e_bare
    assert e - e_bare < 0.01 * e_bare


def test_an_unflyable_surface_is_named(planner, battery):
    # a 2:1 surface (27 deg) out to 3 km (its top 1,492 m above the pad, above the 488 m cruise): from 990 m out
    # to the extent it lies above the cruise altitude, so any cruise that comes within 3 km of the pad flies
    # under it (the surface rows hold in the descent only). Either the surfaced NLP fails and the plan without
    # the surfaces flies ~1300 m below (488 m - (3000 - 15) / 2 at the extent), or it converges with a descent
    # from ~990 m out and its cruise flies below the surface farther out (measured 644 m with eq. 10 implicit):
    # OBSTACLE_SURFACE naming the destination either way, never OK
    m = dataclasses.replace(Mission.from_degrees(KEWR, SOUTH),
                            destination_pad=PadSettings(surface_slope=2.0, surface_extent_m=3000.0))
    r = planner.plan(m, calm(), "wind_optimal", "fixed", profile="full", battery=battery)
    assert r.status == "OBSTACLE_SURFACE", r.message
    assert "destination" in r.message
    assert r.details["min_surface_pad"] == "destination"
    assert r.details["min_surface_margin_m"] < -100.0     # far below, not a rounding (the rows hold to ~1e-6 m)
    assert r.details["with_surfaces"] != "OBSTACLE_SURFACE"


@pytest.mark.parametrize("margin, verdict", [(-0.5, True), (-0.02, True), (-0.005, False), (3.0, False)])
def test_a_converged_plan_below_a_surface_is_obstacle_surface(margin, verdict):
    # the report's margin decides: below by more than 1 cm (the rows hold to IPOPT's ~1e-6 m where they exist)
    got = below_surface({"min_surface_margin_m": margin, "min_surface_pad": "origin"})
    if not verdict:
        assert got is None
        return
    pad, message, fields = got
    assert pad == "origin" and f"{-margin:.1f} m below the origin pad" in message
    assert fields == {"min_surface_margin_m": margin, "min_surface_pad": "origin"}
    assert below_surface({}) is None                      # a report without the margin (no surfaces)


@pytest.mark.parametrize("field, value", [("surface_slope", 1.5), ("fato_radius_m", -1.0),
                                          ("surface_extent_m", float("nan")), ("surface_slope", True)])
def test_a_bad_pad_setting_is_named(field, value):
    with pytest.raises(MissionError, match=f"{field}: {value!r}"):
        PadSettings(**{field: value})


def test_a_bad_surface_in_the_config_is_named(tmp_path):
    p = tmp_path / "planner.yaml"
    p.write_text("full_mission: {surface_slope: 0.5}\n")
    with pytest.raises(ConfigError, match=r"full_mission.surface_slope: value 0.5 not allowed"):
        load_planner(p)
    p.write_text("full_mission: {fato_radius_m: -2}\n")
    with pytest.raises(ConfigError, match=r"full_mission.fato_radius_m: value -2"):
        load_planner(p)


def test_an_altitude_candidate_under_a_surface_ranks_below_a_dearer_one_above_it():
    # altitude: optimal's order of candidates: converged first, then above every surface, then cheaper
    from types import SimpleNamespace

    from evtol_wind_planner.profiles import Attempt
    from evtol_wind_planner.profiles.full import candidate_rank
    from evtol_wind_planner.solver import RawSolution

    def candidate(status, energy_J, margin_m):
        raw = RawSolution(w=np.zeros(1), lam_x=np.zeros(1), lam_g=np.zeros(1), objective=1.0, status=status,
                          ipopt_status="x", iterations=1, solve_time_s=0.0, p=np.zeros(1))
        result = SimpleNamespace(summary=object(), details={"min_surface_margin_m": margin_m,
                                                            "min_surface_pad": "destination"})
        return candidate_rank(Attempt(raw, None, lambda: None, context={"energy_J": energy_J}), result)

    under, above, dearer_above = candidate("OK", 2.0e8, -326.0), candidate("OK", 2.4e8, 3.0), candidate("OK", 2.5e8, 9.0)
    failed = candidate("MAX_ITERATIONS", 1.0e8, 5.0)
    assert max([under, above, dearer_above, failed]) == above
    assert above > dearer_above > under > failed
    assert candidate("OK", 2.0e8, -0.005) > above          # 5 mm below: within the rows' tolerance, cheaper wins
    # with the surfaces off (full_mission.surfaces: false) the margin is reported, not ranked on: cheaper wins
    raw = RawSolution(w=np.zeros(1), lam_x=np.zeros(1), lam_g=np.zeros(1), objective=1.0, status="OK",
                      ipopt_status="x", iterations=1, solve_time_s=0.0, p=np.zeros(1))
    below = SimpleNamespace(summary=object(), details={"min_surface_margin_m": -326.0, "min_surface_pad": "origin"})
    off = [candidate_rank(Attempt(raw, None, lambda: None, context={"energy_J": e}), below, surfaces=False)
           for e in (2.0e8, 2.4e8)]
    assert off[0] > off[1]
