"""profiles/routing.py: the candidate loop picks the cheaper way around a zone, the verdict judges a track.

Truth: around a disc of radius r whose centre lies e east of the middle of a route of 2a (due north, calm air,
fixed airspeed V), a path that keeps out of it is at least the tangent-arc length 2 sqrt(d^2 - r^2) + r phi,
d = sqrt(a^2 + e^2), phi = 2 (atan2(a, e) - arccos(r / d)) around the west (the near side), 2 pi - 2 atan2(a, e)
- 2 arccos(r / d) around the east; the energy is at least P(V) L / V, P of level flight by momentum theory
(test/core/independent_flight.py). Positions by pyproj on the sphere R + h; a track's depth in a circle by
hand: the radius minus its closest approach to the centre.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from independent_flight import level_power_W
from independent_mission import isa_density
from pyproj import Geod

from evtol_wind_planner.airspace import Airspace, MissionAirspace, TrackCheck, Zone
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.profiles import Request
from evtol_wind_planner.profiles.routing import zone_violation
from evtol_wind_planner.result import PlanResult, Summary, Trajectory
from evtol_wind_planner.wind import calm

ORIGIN = (40.70, -74.18)
D_M = 40_000.0


def _geod(config):
    R = 6371008.8 + config.aircraft.cruise_altitude_m
    return Geod(a=R, b=R)


def _route(config):
    lon, lat, _ = _geod(config).fwd(ORIGIN[1], ORIGIN[0], 0.0, D_M)
    return Mission.from_degrees(ORIGIN, (lat, lon))


def _zone(config, east_m, radius_m, **kw):
    g = _geod(config)
    lon, lat, _ = g.fwd(ORIGIN[1], ORIGIN[0], 0.0, D_M / 2)
    if east_m:
        lon, lat, _ = g.fwd(lon, lat, 90.0, east_m)
    return Zone("tfr", "circle", (math.radians(lat),), (math.radians(lon),), radius_m, **kw)


def _tangent_arc_m(a, e, r, near_side):
    d = math.hypot(a, e)
    wrap = 2 * math.atan2(a, e)
    phi = (wrap if near_side else 2 * math.pi - wrap) - 2 * math.acos(r / d)
    return 2 * math.sqrt(d * d - r * r) + r * phi


def test_one_circle_two_candidates_and_the_cheaper_wins(config, planner):
    e, r = 1000.0, 3000.0
    zone = _zone(config, e, r)
    res = planner.plan(_route(config), calm(), "wind_optimal", "fixed", airspace=Airspace((zone,)))
    assert res.status == "OK", res.message
    rows = {row["label"]: row for row in res.details["airspace_candidates"]}
    assert set(rows) == {"tfr:left", "tfr:right"} and all(row["status"] == "OK" for row in rows.values())
    assert res.summary.energy_MJ == min(row["energy_MJ"] for row in rows.values()) == rows["tfr:left"]["energy_MJ"]
    # the energies against the tangent-arc bounds: no shorter than around the zone itself, no longer than around
    # it grown by the NLP's margin (and the turns' extra power, < 0.1 %: measured 0.01 % left, 0.03 % right)
    V = config.aircraft.cruise_airspeed_mps
    P = float(level_power_W(config.aircraft, float(isa_density(config.aircraft.cruise_altitude_m)), V))
    margin = config.planner.airspace.margin_m
    for label, near in (("tfr:left", True), ("tfr:right", False)):
        lo = P * _tangent_arc_m(D_M / 2, e, r, near) / V / 1e6
        hi = P * _tangent_arc_m(D_M / 2, e, r + margin, near) / V / 1e6 * 1.001
        assert lo < rows[label]["energy_MJ"] < hi, (label, lo, hi)     # left: 125.55 in (125.47, 125.66)
    # the plan flies west of the centre (flying north: left), clear of the circle
    tr = res.trajectory
    assert np.all(tr.lon_rad < zone.lon_rad[0])
    assert 0.0 < res.details["min_zone_clearance_m"] and res.details["closest_zone"] == "tfr"
    assert res.details["zones_considered"] == 1 and res.details["airspace_violations"] == ()


def _hand_track(config, west_of_centre_m, t0=0.0):
    """A plan flying due north along the geodesic through a point ``west_of_centre_m`` west of the zone's
    centre (pyproj, 10 m steps), as an OK result with its own samples (no re-simulation to densify)."""
    g = _geod(config)
    lon_c, lat_c, _ = g.fwd(ORIGIN[1], ORIGIN[0], 0.0, D_M / 2)
    lon0, lat0, _ = g.fwd(lon_c, lat_c, 270.0, west_of_centre_m)
    s = np.linspace(-6000.0, 6000.0, 1201)
    lon, lat, _ = g.fwd(np.full(s.size, lon0), np.full(s.size, lat0), np.where(s < 0, 180.0, 0.0), np.abs(s))
    n = s.size
    z = np.zeros(n)
    traj = Trajectory(t0 + (s - s[0]) / 50.0, np.radians(lat), np.radians(lon), z + 50.0, z, z, z + 50.0, z, z, z, z, z,
                      z, z, z)
    summary = Summary(1.0, 240.0, 6.5, 150.0, "OK", 10, 5.0, 0.1)
    return PlanResult("OK", "planned", "wind_optimal", "fixed", "calm", summary=summary, trajectory=traj)


def test_the_verdict_on_a_hand_made_track(config, planner):
    r = 3000.0
    zone = _zone(config, 0.0, r)
    airspace = Airspace((zone,))
    m = _route(config)
    frame = MissionAirspace(airspace, m, config.aircraft.cruise_altitude_m, (0.0, 3600.0), 100.0, 20.0, 1.5)
    request = Request(m, calm(), "wind_optimal", "fixed")
    prof = planner.profiles["cruise"]
    inside = planner.router.verdict(prof, request, _hand_track(config, 2500.0), frame, airspace)
    assert inside.status == "AIRSPACE_VIOLATION" and not inside.ok
    (name, depth), = inside.details["airspace_violations"]
    assert name == "tfr" and depth == pytest.approx(r - 2500.0, abs=0.004)   # measured 1.4e-4 m (10 m chords)
    assert inside.message.startswith("the re-simulated path enters active zone 'tfr' by 500.0 m; plan rejected")
    assert inside.summary.solver_status == "AIRSPACE_VIOLATION"
    assert inside.details["min_zone_clearance_m"] == pytest.approx(-(r - 2500.0), abs=0.004)
    clear = planner.router.verdict(prof, request, _hand_track(config, 3400.0), frame, airspace)
    assert clear.status == "OK" and clear.details["airspace_violations"] == ()
    assert clear.details["min_zone_clearance_m"] == pytest.approx(400.0, abs=0.004)      # measured 3.6e-4 m
    assert clear.details["closest_zone"] == "tfr" and clear.details["zones_considered"] == 1
    # a zone active only after the flight (it ends at 240 s) is not entered
    later = Airspace((_zone(config, 0.0, r, active_from_s=1000.0),))
    lframe = MissionAirspace(later, m, config.aircraft.cruise_altitude_m, (0.0, 3600.0), 100.0, 20.0, 1.5)
    assert planner.router.verdict(prof, request, _hand_track(config, 2500.0), lframe, later).status == "OK"
    # a failed plan is never made a violation; it gets the details
    failed = dataclasses.replace(_hand_track(config, 2500.0), status="MAX_ITERATIONS")
    v = planner.router.verdict(prof, request, failed, frame, airspace)
    assert v.status == "MAX_ITERATIONS" and v.details["airspace_violations"] == (("tfr", pytest.approx(500.0, abs=0.004)),)


def test_zone_violation_names_the_deepest_zone_and_keeps_the_plan():
    z = np.zeros(2)
    base = PlanResult("OK", "planned", "wind_optimal", "fixed", "calm",
                      summary=Summary(1.0, 2.0, 3.0, 4.0, "OK", 5, 6.0, 0.1),
                      trajectory=Trajectory(z, z, z, z, z, z, z, z, z, z, z, z, z, z, z), details={"start": "cold"})
    chk = TrackCheck(-12.34, "A", (("A", 12.34), ("B", 3.0)))
    v = zone_violation(base, chk, {"zones_considered": 2}, "the path", "re-solved twice")
    assert v.status == "AIRSPACE_VIOLATION" and v.message == "the path enters active zone 'A' by 12.3 m; re-solved twice"
    assert v.summary.solver_status == "AIRSPACE_VIOLATION" and v.summary.energy_MJ == 1.0
    assert v.details == {"start": "cold", "zones_considered": 2} and v.trajectory is base.trajectory
    bare = dataclasses.replace(base, summary=None)
    assert zone_violation(bare, chk, {}, "p", "t").summary is None
