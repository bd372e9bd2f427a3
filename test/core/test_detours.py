"""detours.py: the ways around a circle and their wind-triangle flights against hand geometry.

Truth: the shortest path from O to D around a disc of radius rho centred between them (|OC| = |CD| = a) is two
tangents and an arc, 2 sqrt(a^2 - rho^2) + rho (pi - 2 arccos(rho / a)); the candidates go around a polygon that
circumscribes the grown circle (CIRCLE_QUAD_SEGS: a 16-gon, vertices at rho / cos(pi / 16)), so their length
lies between that of rho and that of rho / cos(pi / 16). Positions and distances by pyproj's geodesics on the
sphere R + h; the ground speed of a leg by the wind triangle, V_GS = sqrt(V^2 - W_x^2) + W_a.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from pyproj import Geod

from evtol_wind_planner.airspace import Airspace, Candidate, MissionAirspace, Zone
from evtol_wind_planner.detours import candidates, fly_candidate, ranked_candidates
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.wind import LinearWind, uniform

H_M = 487.68
R_M = 6371008.8 + H_M
GEOD = Geod(a=R_M, b=R_M)
ORIGIN = (40.70, -74.18)
D_M = 40_000.0                      # due north
CLEARANCE_M = 250.0


def _route():
    lon_d, lat_d, _ = GEOD.fwd(ORIGIN[1], ORIGIN[0], 0.0, D_M)
    return Mission.from_degrees(ORIGIN, (lat_d, lon_d))


def _circle(name, along_m, east_m, radius_m):
    """A circle centred ``along_m`` up the route and ``east_m`` east of it."""
    lon, lat, _ = GEOD.fwd(ORIGIN[1], ORIGIN[0], 0.0, along_m)
    if east_m:
        lon, lat, _ = GEOD.fwd(lon, lat, 90.0 if east_m > 0 else 270.0, abs(east_m))
    return Zone(name, "circle", (math.radians(lat),), (math.radians(lon),), radius_m)


def _frame(*zones):
    return MissionAirspace(Airspace(tuple(zones)), _route(), H_M, (0.0, 3600.0), 100.0, 20.0, 1.5)


def _tangent_arc_m(a, rho):
    return 2 * math.sqrt(a * a - rho * rho) + rho * (math.pi - 2 * math.acos(rho / a))


def _distance_to(cand, x0, y0):
    """Closest approach (m) of a candidate's polyline to a point of the local frame."""
    P = np.column_stack([cand.x_m - x0, cand.y_m - y0])
    best = math.inf
    for p, q in zip(P[:-1], P[1:]):
        t = float(np.clip(-(p @ (q - p)) / ((q - p) @ (q - p)), 0.0, 1.0))
        best = min(best, float(np.linalg.norm(p + t * (q - p))))
    return best


def test_a_circle_on_the_route_gives_the_two_tangent_paths():
    r = 3000.0
    zone = _circle("tfr", D_M / 2, 0.0, r)
    frame = _frame(zone)
    cands = candidates(frame, CLEARANCE_M, 4, 3)
    assert sorted(c.label for c in cands) == ["tfr:left", "tfr:right"]
    rho = r + CLEARANCE_M
    lo, hi = _tangent_arc_m(D_M / 2, rho), _tangent_arc_m(D_M / 2, rho / math.cos(math.pi / 16))
    cx, cy = (float(v) for v in frame.project(zone.lat_rad[0], zone.lon_rad[0]))
    for c in cands:
        assert lo < c.length_m < hi                                   # measured 40545.3 in (40529.3, 40550.3)
        seg = np.hypot(np.diff(c.x_m), np.diff(c.y_m))
        assert c.length_m == pytest.approx(float(seg.sum()), rel=1e-12)
        assert _distance_to(c, cx, cy) >= rho                         # the grown circle is never cut (3269 m)
        # from the origin to the destination (the frame's projection of the route's end points: pyproj)
        np.testing.assert_allclose([c.x_m[0], c.y_m[0]], frame.o_xy, atol=1e-6)
        np.testing.assert_allclose([c.x_m[-1], c.y_m[-1]], frame.d_xy, atol=1e-6)
    # symmetric, on either side: flying north, left is west (x < 0 in the frame, x east)
    left = next(c for c in cands if c.label == "tfr:left")
    right = next(c for c in cands if c.label == "tfr:right")
    assert left.length_m == pytest.approx(right.length_m, rel=1e-9)
    assert np.min(left.x_m - cx) < -rho and np.max(right.x_m - cx) > rho
    assert np.max(left.x_m - cx) < 1.0 and np.min(right.x_m - cx) > -1.0


def test_a_circle_beside_the_route_leaves_it_direct_and_an_enclosed_end_point_has_no_way():
    beside = _frame(_circle("beside", D_M / 2, 5000.0, 3000.0))     # 5 km east, 3.3 km grown: clear of the route
    assert len(beside.zones) == 1
    (c,) = candidates(beside, CLEARANCE_M, 4, 3)
    assert c.label == "direct" and c.length_m == pytest.approx(D_M, rel=1e-9)   # aeqd at the midpoint: exact
    # a shorter, off-centre circle: the side the route crosses it on is the short way around
    off = _frame(_circle("off", D_M / 2, 1000.0, 3000.0))
    cands = candidates(off, CLEARANCE_M, 4, 3)
    assert [c.label for c in cands] == ["off:left", "off:right"] and cands[0].length_m < cands[1].length_m
    assert candidates(_frame(_circle("home", 0.0, 200.0, 1000.0)), CLEARANCE_M, 4, 3) == []
    assert ranked_candidates(_frame(_circle("home", 0.0, 200.0, 1000.0)), uniform(0, 0), 0.0, 45.0, CLEARANCE_M,
                             4, 3, 0.03) is None


def test_two_circles_on_the_route_give_four_side_choices_limited_by_max_candidates():
    frame = _frame(_circle("a", 0.3 * D_M, 0.0, 2000.0), _circle("b", 0.7 * D_M, 0.0, 2000.0))
    labels = sorted(c.label for c in candidates(frame, CLEARANCE_M, 4, 3))
    assert labels == ["a:left, b:left", "a:left, b:right", "a:right, b:left", "a:right, b:right"]
    # same side twice is shorter than a weave; the shortest come first and max_candidates keeps those
    lengths = {c.label: c.length_m for c in candidates(frame, CLEARANCE_M, 4, 3)}
    assert lengths["a:left, b:left"] < lengths["a:left, b:right"]
    assert [c.length_m for c in candidates(frame, CLEARANCE_M, 4, 3)] == sorted(lengths.values())
    two = candidates(frame, CLEARANCE_M, 2, 3)
    assert sorted(c.label for c in two) == ["a:left, b:left", "a:right, b:right"]
    # only the first zone's sides enumerated: the second is passed on its shorter side, whatever that is
    assert len(candidates(frame, CLEARANCE_M, 4, 1)) == 2


def _legs_duration(cand, V, wn, we):
    """The polyline flown leg by leg in a uniform wind: course from the leg (frame: x east, y north)."""
    t = 0.0
    for dx, dy in zip(np.diff(cand.x_m), np.diff(cand.y_m)):
        chi = math.atan2(dx, dy)
        w_along = wn * math.cos(chi) + we * math.sin(chi)
        w_cross = -wn * math.sin(chi) + we * math.cos(chi)
        t += math.hypot(dx, dy) / (math.sqrt(V * V - w_cross ** 2) + w_along)
    return t


@pytest.mark.parametrize("wn,we", [(5.0, 0.0), (0.0, 12.0), (-8.0, 3.0)])
def test_fly_candidate_duration_is_distance_over_the_wind_triangles_ground_speed(wn, we):
    V = 45.0
    frame = _frame(_circle("beside", D_M / 2, 5000.0, 3000.0))
    (direct,) = candidates(frame, CLEARANCE_M, 4, 3)
    fl = fly_candidate(frame, direct, uniform(wn, we), 0.0, V)
    assert fl["duration_s"] == pytest.approx(D_M / (math.sqrt(V * V - we * we) + wn), rel=1e-12)   # measured 2e-15
    assert fl["t"][0] == 0.0 and np.all(np.diff(fl["t"]) > 0) and fl["t"][-1] == fl["duration_s"]
    # the heading of the direct flight north: the crab angle -asin(W_E / V)
    np.testing.assert_allclose(fl["heading"], -math.asin(we / V), atol=1e-12)
    # around a circle: each leg at its own course (the vertex is smoothed over one sample of 129: measured 8e-5)
    frame = _frame(_circle("tfr", D_M / 2, 0.0, 3000.0))
    for cand in candidates(frame, CLEARANCE_M, 4, 3):
        fl = fly_candidate(frame, cand, uniform(wn, we), 0.0, V)
        assert fl["duration_s"] == pytest.approx(_legs_duration(cand, V, wn, we), rel=5e-4)


def test_fly_candidate_in_a_wind_that_grows_along_the_track():
    """W_N = g s (s the distance flown north): dt/ds = 1 / (V + g s), t(D) = ln((V + g D) / V) / g."""
    V, g = 45.0, 15.0 / D_M                                           # 0 .. 15 m/s tailwind
    frame = _frame(_circle("beside", D_M / 2, 5000.0, 3000.0))
    (direct,) = candidates(frame, CLEARANCE_M, 4, 3)
    lat_o = math.radians(ORIGIN[0])
    wind = LinearWind(-g * R_M * lat_o, g * R_M, 0.0, 0.0, 0.0, 0.0)   # g s = g R (lat - lat_o) on the meridian
    fl = fly_candidate(frame, direct, wind, 0.0, V)
    assert fl["duration_s"] == pytest.approx(math.log((V + g * D_M) / V) / g, rel=2e-6)   # trapezoid: measured 4e-7


def test_fly_candidate_in_a_wind_it_cannot_fly_is_infinitely_long():
    frame = _frame(_circle("beside", D_M / 2, 5000.0, 3000.0))
    (direct,) = candidates(frame, CLEARANCE_M, 4, 3)
    assert fly_candidate(frame, direct, uniform(-46.0, 0.0), 0.0, 45.0)["duration_s"] == math.inf   # headwind > V
    assert fly_candidate(frame, direct, uniform(0.0, 46.0), 0.0, 45.0)["duration_s"] == math.inf    # crosswind > V


def test_ranked_candidates_fastest_first_and_the_slow_ones_skipped():
    """A tailwind west of the route, a headwind east of it (W_N linear in longitude, zero on the route): the
    left (west) way round is the faster; with a 3 % window the right one is skipped, with 50 % it is not."""
    zone = _circle("tfr", D_M / 2, 0.0, 3000.0)
    frame = _frame(zone)
    lon_c = zone.lon_rad[0]
    k = 5.0 / (3300.0 / (R_M * math.cos(zone.lat_rad[0])))          # 5 m/s at 3.3 km from the route
    wind = LinearWind(k * lon_c, 0.0, -k, 0.0, 0.0, 0.0)
    ranked = ranked_candidates(frame, wind, 0.0, 45.0, CLEARANCE_M, 4, 3, 0.03)
    assert [c.label for c, *_ in ranked] == ["tfr:left", "tfr:right"]
    (c0, f0, row0, skip0), (c1, f1, row1, skip1) = ranked
    assert f0["duration_s"] < f1["duration_s"] and not skip0
    assert f1["duration_s"] > 1.03 * f0["duration_s"] and skip1
    assert row0 == {"label": "tfr:left", "path_length_m": c0.length_m, "estimated_duration_s": f0["duration_s"]}
    wide = ranked_candidates(frame, wind, 0.0, 45.0, CLEARANCE_M, 4, 3, 0.5)
    assert [s for *_, s in wide] == [False, False]
    # by hand: the faster path has the tailwind (W_N > 0 west of the route) on both legs
    assert isinstance(c0, Candidate) and np.min(c0.x_m) < np.min(c1.x_m)
