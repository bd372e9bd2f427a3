"""Keep-out zones: the best way around a circle and a non-convex polygon against hand geometry, zones that
must cost nothing (away, out of their window, above the cruise), the great-circle modes' conflict, the
dense check, the NLP's slot reuse, and the GeoJSON reader's errors.

Independent truth: route lengths and the zones' positions come from pyproj's Geod on the package's sphere
(R = 6 371 008.8 m + cruise altitude, stated in geodesy's docstring) and its azimuthal equidistant
projection; the detours are plane geometry by hand (two tangents and an arc; the corners of a polygon);
the level-flight power is eqs. 7-16 by hand below (ISA density, quartic of eq. 10 by numpy.roots).
"""

import dataclasses
import datetime as dt
import math

import numpy as np
import pytest
from pyproj import CRS, Geod, Transformer
from scipy.interpolate import CubicSpline

from evtol_wind_planner.airspace import Airspace, AirspaceError, slot_count
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.planner import Planner
from evtol_wind_planner.wind import uniform

ORIGIN, DEST = (40.703869, -74.176071), (40.203523, -74.176071)   # the NY headwind route of Table 5 (due south)
R_SPHERE = 6_371_008.8   # m, the package's Earth (geodesy docstring)
CALM = uniform(0.0, 0.0)


def level_power_W(ac, V):
    """Eqs. 7-16 by hand: ISA density, trim of level unaccelerated flight, eq. 10 by numpy.roots."""
    T_K = 288.15 - 0.0065 * ac.cruise_altitude_m
    p_Pa = 101325.0 * (T_K / 288.15) ** (9.80665 / (287.05287 * 0.0065))
    rho = p_Pa / (287.05287 * T_K)
    drag = ac.drag_area_m2 * 0.5 * rho * V ** 2
    weight = ac.mass_kg * 9.80665
    thrust = math.hypot(weight, drag)
    alpha = math.atan2(drag, weight)
    vh = math.sqrt(thrust / ac.rotor_count / (2 * rho * ac.rotor_disk_area_m2))
    roots = np.roots([1.0, 2 * V * math.sin(alpha), V * V, 0.0, -vh ** 4])
    vi = float(min(r.real for r in roots if abs(r.imag) < 1e-9 and r.real > 0))
    profile = rho * ac.rotor_disk_area_m2 * (ac.rotor_speed_radps * ac.rotor_radius_m) ** 3 * ac.solidity \
        * ac.mean_blade_drag_coefficient * ac.profile_power_factor / 8
    return ac.induced_power_factor * thrust * vi + thrust * V * math.sin(alpha) + profile


@pytest.fixture(scope="module")
def geo(config):
    """Route length, its midpoint and a local metric frame (pyproj) on the cruise sphere."""
    R = R_SPHERE + config.aircraft.cruise_altitude_m
    g = Geod(a=R, b=R)
    az, _, length = g.inv(ORIGIN[1], ORIGIN[0], DEST[1], DEST[0])
    mid_lon, mid_lat, _ = g.fwd(ORIGIN[1], ORIGIN[0], az, length / 2)
    crs = CRS.from_proj4(f"+proj=aeqd +lat_0={mid_lat} +lon_0={mid_lon} +R={R} +units=m +type=crs")
    sphere = CRS.from_proj4(f"+proj=longlat +R={R} +type=crs")
    to_ll = Transformer.from_crs(crs, sphere, always_xy=True)
    to_xy = Transformer.from_crs(sphere, crs, always_xy=True)
    return dict(R=R, geod=g, length=length, mid=(mid_lat, mid_lon), to_ll=to_ll, to_xy=to_xy)


def mission(t0=0.0):
    return Mission.from_degrees(ORIGIN, DEST, departure_time_s=t0)


def circle(name, lat, lon, radius_m, **props):
    return {"type": "Feature", "geometry": {"type": "Point", "coordinates": [lon, lat]},
            "properties": {"name": name, "radius_m": radius_m, **props}}


def collection(*features):
    return Airspace.from_geojson({"type": "FeatureCollection", "features": list(features)})


def dense_track_deg(result, n=4000):
    """The plan's samples through a cubic spline in time (an independent densification), in degrees."""
    tr = result.trajectory
    t = np.linspace(tr.t_s[0], tr.t_s[-1], n)
    return (np.degrees(CubicSpline(tr.t_s, tr.lat_rad)(t)), np.degrees(CubicSpline(tr.t_s, tr.lon_rad)(t)))


@pytest.fixture(scope="module")
def no_zone(planner):
    r = planner.plan(mission(), CALM)
    assert r.ok, r.message
    return r


# -- the tangent-arc target ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def around_circle(planner, geo):
    r_m = 3000.0
    a = Airspace.from_geojson({"type": "FeatureCollection",
                               "features": [circle("TFR", geo["mid"][0], geo["mid"][1], r_m)]})
    return r_m, planner.plan(mission(), CALM, airspace=a)


def test_circle_on_the_route_plan_flies_the_tangent_arc_path(config, geo, around_circle, no_zone):
    r_m, res = around_circle
    assert res.ok, res.message
    a = geo["length"] / 2
    # The detour's EXTRA energy (the total's 0.5 % could not tell a +0.6 % detour from none): two tangents
    # from the end points and the arc between the tangent points around the circle grown by the NLP's 100 m
    # margin (plane geometry), less the route, flown at V_cruise in calm air at the level-flight power by hand
    rr = r_m + config.planner.airspace.margin_m
    detour_m = 2 * math.sqrt(a * a - rr * rr) + rr * (math.pi - 2 * math.acos(rr / a))
    V = config.aircraft.cruise_airspeed_mps
    P = level_power_W(config.aircraft, V)
    # the zone-free plan is the great circle at that power: measured equal to 4e-15
    assert no_zone.summary.energy_MJ == pytest.approx(P * geo["length"] / V / 1e6, rel=1e-9)
    extra_MJ = res.summary.energy_MJ - no_zone.summary.energy_MJ
    hand_MJ = P * (detour_m - geo["length"]) / V / 1e6
    # measured 1.100 MJ against 1.079 MJ by hand: +1.9 % (the bank power of the turns, the smoothed corners);
    # 5 %. Without the margin the hand detour is 1.011 MJ (-8 %), and no detour is 0
    assert extra_MJ == pytest.approx(hand_MJ, rel=0.05)
    assert extra_MJ > hand_MJ    # never shorter than the shortest way around
    assert res.details["zones_considered"] == 1
    cands = res.details["airspace_candidates"]
    assert len(cands) == 2 and {c["label"] for c in cands} == {"TFR:left", "TFR:right"}
    assert res.summary.energy_MJ == pytest.approx(min(c["energy_MJ"] for c in cands if c["status"] == "OK"))


def test_circle_plan_never_enters_the_circle(geo, around_circle):
    r_m, res = around_circle
    lat, lon = dense_track_deg(res)
    _, _, d = geo["geod"].inv(np.full(lat.size, geo["mid"][1]), np.full(lat.size, geo["mid"][0]), lon, lat)
    assert d.min() > r_m
    assert _distance_to_centre(geo, res.details["resim"]).min() > r_m     # and the flown (re-simulated) track
    # the reported closest approach: the dense re-simulated track's, near the 100 m margin
    assert res.details["min_zone_clearance_m"] == pytest.approx(d.min() - r_m, abs=5.0)
    assert 50.0 < res.details["min_zone_clearance_m"] < 150.0


def test_great_circle_and_baseline_across_a_zone_are_conflicts(planner, geo, around_circle):
    a = collection(circle("TFR", geo["mid"][0], geo["mid"][1], 3000.0))
    for mode, profile in (("great_circle", "cruise"), ("baseline", "cruise"), ("great_circle", "full")):
        res = planner.plan(mission(), CALM, mode, airspace=a, profile=profile)
        assert res.status == "AIRSPACE_CONFLICT" and not res.ok
        assert "'TFR'" in res.message and "3000.0 m" in res.message   # depth: the centre is on the route
        assert res.trajectory is None


# -- zones that must cost nothing ---------------------------------------------------------------------------
@pytest.mark.parametrize("profile", ["cruise", "full"])
def test_an_empty_zone_set_is_no_zone_and_says_so(planner, profile):
    # the node's default: an empty Airspace; the plan is the zone-free one and its report says none counted
    bare = planner.plan(mission(), CALM, profile=profile)
    res = planner.plan(mission(), CALM, profile=profile, airspace=Airspace())
    assert res.status == bare.status and res.details["zones_considered"] == 0
    assert "zones_considered" not in bare.details
    assert res.summary.energy_MJ == bare.summary.energy_MJ


def _identical(res, no_zone):
    assert res.ok, res.message
    assert res.details["zones_considered"] == 0
    assert res.summary.energy_MJ == pytest.approx(no_zone.summary.energy_MJ, rel=1e-6)


def test_zone_away_from_the_route_leaves_the_plan_identical(planner, geo, no_zone):
    far_lon, far_lat, _ = geo["geod"].fwd(geo["mid"][1], geo["mid"][0], 90.0, 50_000.0)   # 50 km east
    n_solvers = planner.nlp_count()
    res = planner.plan(mission(), CALM, airspace=collection(circle("far", far_lat, far_lon, 3000.0)))
    _identical(res, no_zone)
    assert planner.nlp_count() == n_solvers       # no NLP of another size was built for it
    assert res.details["min_zone_clearance_m"] > 40_000


def test_zone_outside_its_time_window_is_ignored(planner, geo, no_zone):
    t0 = 1548343800.0                               # 2019-01-24T15:30:00Z
    start = dt.datetime(2019, 1, 24, 18, 0, tzinfo=dt.timezone.utc)   # 2.5 h after departure, the flight is 1110 s
    z = circle("later", geo["mid"][0], geo["mid"][1], 3000.0, active_from=start.isoformat().replace("+00:00", "Z"),
               active_until=start.timestamp() + 3600)
    a = collection(z)
    _identical(planner.plan(mission(t0), CALM, airspace=a), no_zone)
    assert planner.plan(mission(t0), CALM, "great_circle", airspace=a).ok
    # the same zone active at departure is enforced
    assert planner.plan(mission(start.timestamp() - 600), CALM, "great_circle", airspace=a).status == "AIRSPACE_CONFLICT"


def test_zone_whose_band_is_above_the_cruise_is_ignored(config, planner, geo, no_zone):
    h = config.aircraft.cruise_altitude_m
    above = collection(circle("above", geo["mid"][0], geo["mid"][1], 3000.0, floor_m=h + 100, ceiling_m=h + 900))
    _identical(planner.plan(mission(), CALM, airspace=above), no_zone)
    inside = collection(circle("inside", geo["mid"][0], geo["mid"][1], 3000.0, floor_m=h - 100, ceiling_m=h + 100))
    assert planner.plan(mission(), CALM, "baseline", airspace=inside).status == "AIRSPACE_CONFLICT"


# -- a non-convex polygon -----------------------------------------------------------------------------------
def test_nonconvex_polygon_detour_matches_the_hand_corners(config, planner, geo, no_zone):
    # a U opening toward the origin (north), across the route: 2 km west and 4 km east of it, 3 km deep
    outer_w, outer_e, half_depth = 2000.0, 4000.0, 1500.0
    ring_xy = [(-outer_w, half_depth), (-outer_w, -half_depth), (outer_e, -half_depth), (outer_e, half_depth),
               (3000.0, half_depth), (3000.0, 0.0), (-1000.0, 0.0), (-1000.0, half_depth)]
    lon, lat = geo["to_ll"].transform(*np.array(ring_xy).T)
    ring = [[float(a), float(b)] for a, b in zip(lon, lat)]
    feat = {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [ring + [ring[0]]]},
            "properties": {"name": "U"}}
    res = planner.plan(mission(), CALM, airspace=collection(feat))
    assert res.ok, res.message
    a = geo["length"] / 2
    # shortest way: around the near (west) corners of the U's hull: O -> (-2000, 1500) -> (-2000, -1500) -> D
    V = config.aircraft.cruise_airspeed_mps
    P = level_power_W(config.aircraft, V)
    # the EXTRA energy of the detour against the hull's corners grown by the 100 m NLP margin (the margin
    # moves the corners out and down: (-2100, 1600) and (-2100, -1600)): measured 0.531 MJ against 0.524 MJ by
    # hand (+1.3 %), 5 %; without the margin the hand detour is 0.474 MJ (-11 %), and no detour is 0
    mg = config.planner.airspace.margin_m
    assert no_zone.summary.energy_MJ == pytest.approx(P * geo["length"] / V / 1e6, rel=1e-9)   # measured 4e-15

    def hand_extra_MJ(offset_m):
        return P * (2 * math.hypot(offset_m + mg, a - half_depth - mg) + 2 * (half_depth + mg) - geo["length"]) / V / 1e6
    extra_MJ = res.summary.energy_MJ - no_zone.summary.energy_MJ
    assert extra_MJ == pytest.approx(hand_extra_MJ(outer_w), rel=0.05)
    assert extra_MJ > hand_extra_MJ(outer_w)
    x, y = geo["to_xy"].transform(*dense_track_deg(res)[::-1])
    assert x[np.argmin(np.abs(y))] < -outer_w       # passed on the west, outside the U
    from shapely.geometry import Point, Polygon   # the independent inside test
    u = Polygon(ring_xy)
    # the 100 m margin holds at the samples; chords between them (~1.7 km) cut the corners (measured 44 m)
    assert min(u.exterior.distance(Point(p)) for p in zip(x[::10], y[::10])) > 25.0
    assert not any(u.contains(Point(p)) for p in zip(x, y))
    cands = {c["label"]: c for c in res.details["airspace_candidates"]}
    assert cands["U:right"]["energy_MJ"] == pytest.approx(res.summary.energy_MJ)   # south-bound: west is right
    # the other way (east, around the far corners) by hand: 1.989 MJ extra; its candidate plan measured 2.403
    # MJ (+21 %, ~130 m longer than the hull path: 33 samples over 56 km keep their 100 m from a 3.2 km side
    # only at the samples). Bounded on both sides, which tells east from west (0.52 MJ) and from no detour
    east_extra_MJ = cands["U:left"]["energy_MJ"] - no_zone.summary.energy_MJ
    assert hand_extra_MJ(outer_e) < east_extra_MJ < 1.3 * hand_extra_MJ(outer_e)


# -- the dense check catches what the collocation points miss ----------------------------------------------
def _distance_to_centre(geo, resim):
    """Closest approach (m) of the re-simulated polyline to the route's midpoint: in the azimuthal
    equidistant frame centred there (pyproj), the distance of each segment to the origin, by hand."""
    x, y = geo["to_xy"].transform(np.degrees(resim.track_lon_rad), np.degrees(resim.track_lat_rad))
    p, q = np.column_stack([x, y])[:-1], np.column_stack([x, y])[1:]
    d = q - p
    t = np.clip(-np.sum(p * d, axis=1) / np.maximum(np.sum(d * d, axis=1), 1e-12), 0.0, 1.0)
    return np.hypot(*(p + t[:, None] * d).T)


def _coarse(config, **airspace):
    # no margin, a 4-interval mesh: the points clear the circle, the flown path between them does not
    return config.with_planner(airspace=dataclasses.replace(config.planner.airspace, margin_m=0.0, smoothing_m=1.0,
                                                            guess_clearance_m=150.0, **airspace),
                               transcription=dataclasses.replace(config.planner.transcription, segments=4))


def test_path_between_collocation_points_inside_a_zone_is_rejected(config, geo):
    from evtol_wind_planner.planner import Planner

    zone = collection(circle("TFR", geo["mid"][0], geo["mid"][1], 3000.0))
    res = Planner(_coarse(config, max_tightenings=0)).plan(mission(), CALM, airspace=zone)
    assert res.status == "AIRSPACE_VIOLATION" and not res.ok, res.message
    assert "'TFR'" in res.message
    depth = float(res.message.split(" by ")[1].split(" m")[0])
    # (the sagitta between samples: 0.7 m since the banked-disk power fix, 1.2 m before)
    assert depth > 0.2 and res.details["min_zone_clearance_m"] == pytest.approx(-depth, abs=0.1)
    # the re-simulated track measured independently (pyproj's Geod) comes inside by that depth
    d = _distance_to_centre(geo, res.details["resim"])
    assert 3000.0 - d.min() == pytest.approx(depth, abs=0.06)   # the message rounds to 0.1 m
    # tightening (the default): that zone's margin grows by the depth, the re-solve clears the circle
    res = Planner(_coarse(config, max_tightenings=2)).plan(mission(), CALM, airspace=zone)
    assert res.ok, res.message
    assert res.details["airspace_tightened_m"]["TFR"] > depth
    d = _distance_to_centre(geo, res.details["resim"])
    assert d.min() > 3000.0 and res.details["min_zone_clearance_m"] > 0


# -- the NLP structure ---------------------------------------------------------------------------------------
def test_slot_counts_round_up_to_powers_of_two():
    assert [slot_count(n) for n in (0, 1, 2, 3, 4, 5, 8, 9)] == [0, 1, 2, 4, 4, 8, 8, 16]


def test_one_nlp_serves_every_zone_set_of_its_size(planner, geo, around_circle):
    n = planner.nlp_count()
    lon2, lat2, _ = geo["geod"].fwd(geo["mid"][1], geo["mid"][0], 180.0, 8000.0)
    res = planner.plan(mission(), CALM, airspace=collection(circle("moved", lat2, lon2, 2500.0)))
    assert res.ok and planner.nlp_count() == n     # another single circle: the same built NLP


# -- the reader ----------------------------------------------------------------------------------------------
def test_reader_parses_times_bands_and_kinds():
    z = collection(circle("a", 40.0, -74.0, 500, floor_m=0, ceiling_m=900, active_from="2019-01-24T15:00:00+00:00",
                          active_until=1548345600)).zones[0]
    assert z.kind == "circle" and z.radius_m == 500 and (z.floor_m, z.ceiling_m) == (0, 900)
    assert z.active_from_s == dt.datetime(2019, 1, 24, 15, tzinfo=dt.timezone.utc).timestamp()
    assert z.active_until_s == 1548345600
    assert math.degrees(z.lat_rad[0]) == pytest.approx(40.0) and math.degrees(z.lon_rad[0]) == pytest.approx(-74.0)
    open_ = collection(circle("b", 40.0, -74.0, 500)).zones[0]
    assert open_.floor_m == -math.inf and open_.active_until_s == math.inf


SQUARE = [[-74.0, 40.0], [-73.9, 40.0], [-73.9, 40.1], [-74.0, 40.1], [-74.0, 40.0]]


@pytest.mark.parametrize("feature, words", [
    (circle("r", 40, -74, -5), ["features[0]", "'r'", "radius_m", "-5"]),
    (circle("r", 40, -74, "5"), ["radius_m", "'5'"]),
    ({"type": "Feature", "geometry": {"type": "Point", "coordinates": [-74, 40]}, "properties": {"name": "x"}},
     ["'x'", "radius_m"]),
    (circle("", 40, -74, 5), ["features[0]", "name"]),
    (circle("lat", 95, -74, 5), ["'lat'", "[-74, 95]"]),
    (circle("band", 40, -74, 5, floor_m=900, ceiling_m=100), ["'band'", "floor_m 900", "ceiling_m 100"]),
    (circle("t", 40, -74, 5, active_from="2019-01-24T15:00:00"), ["'t'", "active_from", "UTC offset"]),
    (circle("t", 40, -74, 5, active_from="tomorrow"), ["active_from", "'tomorrow'"]),
    (circle("w", 40, -74, 5, active_from=200, active_until=100), ["'w'", "active_from 200", "active_until 100"]),
    ({"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [SQUARE[:-1]]}, "properties": {"name": "o"}},
     ["'o'", "not closed"]),
    ({"type": "Feature", "geometry": {"type": "Polygon",
                                      "coordinates": [[[-74, 40], [-73.9, 40.1], [-73.9, 40], [-74, 40.1], [-74, 40]]]},
      "properties": {"name": "bow"}}, ["'bow'", "not simple", "Self-intersection"]),
    ({"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [SQUARE, SQUARE]}, "properties": {"name": "h"}},
     ["'h'", "hole"]),
    ({"type": "Feature", "geometry": {"type": "LineString", "coordinates": SQUARE}, "properties": {"name": "l"}},
     ["'l'", "'LineString'"]),
])
def test_malformed_zones_are_rejected_naming_feature_field_and_value(feature, words):
    ok = circle("fine", 40.0, -74.0, 100)
    with pytest.raises(AirspaceError) as e:
        Airspace.from_geojson({"type": "FeatureCollection", "features": [feature, ok]})
    for w in words:
        assert w in str(e.value), (w, str(e.value))
    assert isinstance(e.value, ValueError)


def test_malformed_documents_are_rejected():
    with pytest.raises(AirspaceError, match="FeatureCollection"):
        Airspace.from_geojson({"type": "Feature"})
    with pytest.raises(AirspaceError, match="not valid JSON"):
        Airspace.from_geojson("{nope")
    with pytest.raises(AirspaceError, match=r"repeated \['a'\]"):
        collection(circle("a", 40, -74, 5), circle("a", 41, -74, 5))
    # the second feature's error names index 1
    with pytest.raises(AirspaceError, match=r"features\[1\] \('bad'\)"):
        collection(circle("a", 40, -74, 5), circle("bad", 40, -74, 0))


def test_no_flyable_way_around_is_a_named_failure_not_an_exception(planner):
    """Every candidate's wind-triangle flight fails (an 80 m/s crosswind, above V_cruise, everywhere but
    +-1.5 km of the route; a 3 km circle on it): a WIND_INFEASIBLE result naming the candidates (it was an
    IndexError out of Planner.plan)."""
    from evtol_wind_planner.wind import GridWind

    lat = np.linspace(40.0, 40.9, 91)
    lon = np.linspace(-74.4, -73.95, 91)
    x_km = (lon - ORIGIN[1]) * 111.32 * math.cos(math.radians(40.45))
    we = np.where(np.abs(x_km) < 1.5, 0.0, 80.0)[None, :].repeat(lat.size, 0)
    jet = GridWind(lat, lon, np.zeros_like(we), we, name="jet-beside-route")
    res = planner.plan(mission(), jet, airspace=collection(circle("TFR", 40.4537, ORIGIN[1], 3000.0)))
    assert res.status == "WIND_INFEASIBLE" and not res.ok
    assert "TFR:left" in res.message and "TFR:right" in res.message


def test_a_zone_that_closes_before_the_aircraft_can_reach_it_costs_nothing(planner, geo, no_zone):
    """A 2 km zone around the destination that closes 300 s after departure: the aircraft cannot reach it
    sooner than (route - 2 km) / (V_cruise + max wind) ~ 1060 s in calm air (pyproj distance in the test),
    so it is not considered and the plan is the zone-free one (it was refused: the destination was checked
    at the departure time and the zone was a wall for the whole flight). The same zone open until after
    the arrival is a conflict naming it."""
    earliest_s = (geo["length"] - 2000.0) / planner.config.aircraft.cruise_airspeed_mps
    assert earliest_s > 1000.0
    res = planner.plan(mission(), CALM, airspace=collection(circle("Z", DEST[0], DEST[1], 2000.0, active_until=300.0)))
    assert res.ok and res.details["zones_considered"] == 0
    assert res.summary.energy_MJ == pytest.approx(no_zone.summary.energy_MJ, rel=1e-9)
    z_open = circle("Z", DEST[0], DEST[1], 2000.0, active_until=5000.0)
    for profile in ("cruise", "full"):      # the whole mission's landing too: refused before any solve
        res = planner.plan(mission(), CALM, airspace=collection(z_open), profile=profile)
        assert res.status == "AIRSPACE_CONFLICT" and "destination lies inside active zone 'Z'" in res.message
        assert res.trajectory is None


def test_a_thin_strip_beside_the_route_costs_nothing(planner, geo, no_zone):
    """A 200 m x 20 km strip whose west end lies 1500 m east of the route (15x the 100 m margin): the great
    circle is clear of it (pyproj distances in the test), so the plan must be the zone-free one. With the
    strip's raw Delaunay triangles (slivers, mitred by margin / sin(theta / 2)) the NLP forbade the great
    circle and the plan detoured (+0.02 %); as one convex piece it does not."""
    g, mid_lat = geo["geod"], geo["mid"][0]

    def pt(east_m, north_m):
        lon, lat, _ = g.fwd(ORIGIN[1], mid_lat, 90.0, east_m)
        lon, lat, _ = g.fwd(lon, lat, 0.0, north_m)
        return [lon, lat]

    ring = [pt(1500, -100), pt(21500, -100), pt(21500, 100), pt(1500, 100)]
    strip = {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [ring + [ring[0]]]},
             "properties": {"name": "strip"}}
    res = planner.plan(mission(), CALM, airspace=collection(strip))
    assert res.ok and res.details["zones_considered"] == 1
    assert res.summary.energy_MJ == pytest.approx(no_zone.summary.energy_MJ, rel=1e-6)
    assert res.details["min_zone_clearance_m"] == pytest.approx(1500.0, abs=5.0)


def test_convex_pieces_cover_the_polygon_exactly_and_are_convex():
    """The decomposition against shapely's own measures: the pieces' union is the polygon (area and
    symmetric difference), each piece is convex (its hull's area) and has at most PIECE_EDGES edges."""
    from shapely.geometry import Polygon

    from evtol_wind_planner.airspace import PIECE_EDGES, convex_pieces

    comb = Polygon([(0, 0), (10, 0), (10, 1), (8, 1), (8, 5), (6, 5), (6, 1), (4, 1), (4, 5), (2, 5), (2, 1),
                    (0, 1)])
    pieces = convex_pieces(comb, PIECE_EDGES)
    import shapely
    union = shapely.union_all(pieces)
    assert union.symmetric_difference(comb).area < 1e-9 * comb.area
    assert sum(p.area for p in pieces) == pytest.approx(comb.area, rel=1e-12)
    for p in pieces:
        assert p.convex_hull.area == pytest.approx(p.area, rel=1e-9) and len(p.exterior.coords) - 1 <= PIECE_EDGES
    assert len(pieces) <= 2 * 4      # 4 convex parts suffice (a bar and three teeth); Hertel-Mehlhorn <= 4x


# -- profile: full routes around the zones at the cruise altitude and checks its 3-D track -----------------------
def _ahead(distance_m):
    """(lat, lon) in degrees ``distance_m`` from the origin along the route (pyproj's geodesic)."""
    g = Geod(ellps="WGS84")
    az, _, _ = g.inv(ORIGIN[1], ORIGIN[0], DEST[1], DEST[0])
    lon, lat, _ = g.fwd(ORIGIN[1], ORIGIN[0], az, distance_m)
    return lat, lon


def test_full_mission_away_from_zones_is_planned_and_checked(planner):
    lat, lon = _ahead(-20000.0)          # 20 km behind the origin
    r = planner.plan(mission(), CALM, profile="full", airspace=collection(circle("far", lat, lon, 2000.0)))
    assert r.ok, r.message
    # 20 km behind the origin less the 2 km radius, seen from the pad (the track starts there)
    assert r.details["min_zone_clearance_m"] == pytest.approx(18000.0, abs=50.0)
    assert r.details["zones_considered"] == 1


def test_full_mission_flies_around_a_circle_on_the_route(config, geo, around_circle):
    # the cruise profile's tangent-arc target, vertiport to vertiport: the zone-free full mission plus the
    # detour's extra length at the level-flight power (hand, eqs. 7-16) per metre - two tangents and the arc
    # around the circle grown by the 100 m NLP margin (plane geometry). Without the approach surfaces: their
    # rows shift the transitions' optimum by ~0.1 MJ between the two missions (measured 0.98 against 1.08 MJ
    # of detour), more than the 2 % of 1.08 MJ this holds the detour's cost to (test_surfaces.py has them)
    planner = Planner(config.with_planner(full_mission=dataclasses.replace(config.planner.full_mission,
                                                                           surfaces=False)))
    r_m, _ = around_circle
    a = collection(circle("TFR", geo["mid"][0], geo["mid"][1], r_m))
    free = planner.plan(mission(), CALM, profile="full")
    res = planner.plan(mission(), CALM, profile="full", airspace=a)
    assert res.ok and free.ok, res.message
    half, rr = geo["length"] / 2, r_m + config.planner.airspace.margin_m
    detour_m = 2 * math.sqrt(half * half - rr * rr) + rr * (math.pi - 2 * math.acos(rr / half))
    V = config.aircraft.cruise_airspeed_mps
    extra_MJ = level_power_W(config.aircraft, V) * (detour_m - geo["length"]) / V / 1e6
    # measured +0.4 % (the turns' bank power); 1.08 MJ on a 201 MJ mission
    assert res.summary.energy_MJ - free.summary.energy_MJ == pytest.approx(extra_MJ, rel=0.02)
    cands = res.details["airspace_candidates"]
    assert {c["label"] for c in cands} == {"TFR:left", "TFR:right"} and all(c["status"] == "OK" for c in cands)
    assert res.summary.energy_MJ == pytest.approx(min(c["energy_MJ"] for c in cands))
    # never inside: the samples and a cubic spline through them, against pyproj's distance to the centre
    tr = res.trajectory
    keep = np.concatenate([[True], np.diff(tr.t_s) > 0])      # phases share their junction samples
    t = np.linspace(tr.t_s[0], tr.t_s[-1], 4000)
    lat, lon = (np.degrees(CubicSpline(tr.t_s[keep], x[keep])(t)) for x in (tr.lat_rad, tr.lon_rad))
    for la, lo in ((np.degrees(tr.lat_rad), np.degrees(tr.lon_rad)), (lat, lon)):
        _, _, d = geo["geod"].inv(np.full(la.size, geo["mid"][1]), np.full(la.size, geo["mid"][0]), lo, la)
        assert d.min() > r_m
    assert res.summary.resim_miss_m < 1.0      # measured 0.28 m


def test_full_mission_at_optimal_altitude_is_checked_not_routed(planner, geo):
    # altitude: optimal plans without zones (the frame and the rows are at one cruise altitude): the zone on
    # the route is entered and named, and the message says which settings route around it
    a = collection(circle("TFR", geo["mid"][0], geo["mid"][1], 3000.0))
    res = planner.plan(mission(), CALM, profile="full", altitude="optimal", airspace=a)
    assert res.status == "AIRSPACE_VIOLATION" and "'TFR'" in res.message, res.message
    assert "altitude fixed" in res.message and "airspace_candidates" not in res.details


@pytest.mark.parametrize("ceiling_m, entered", [(150.0, True), (10.0, False)])
def test_full_mission_is_checked_in_3d_climb_included(planner, ceiling_m, entered):
    # a low zone 1 km ahead of the origin pad (radius 800 m, below the 487.7 m cruise): the climbing
    # transition, which leaves the pad at 15.24 m and climbs at <= 5.08 m/s while accelerating at <= 1 m/s^2,
    # is at most 15.24 + 5.08 sqrt(2 x 200 m / 1 m/s^2) = 117 m high at the zone's near edge (200 m ahead):
    # inside a 150 m ceiling, above a 10 m one. A check at the cruise altitude alone sees neither.
    lat, lon = _ahead(1000.0)
    a = collection(circle("low", lat, lon, 800.0, floor_m=0.0, ceiling_m=ceiling_m))
    r = planner.plan(mission(), CALM, profile="full", airspace=a)
    assert r.details["zones_considered"] == 1     # below the cruise, yet met by the climb
    if entered:
        assert r.status == "AIRSPACE_VIOLATION" and "'low'" in r.message, r.message
        assert "below the cruise altitude" in r.message
    else:
        assert r.ok, r.message
        # only the pads' samples (at 0 m, 200 m outside the circle) are in the 10 m band
        assert r.details["closest_zone"] == "low" and r.details["min_zone_clearance_m"] == pytest.approx(200.0, abs=5.0)


def test_a_zone_active_only_at_both_ends_of_a_flight_sees_no_chord_across_it(config, geo):
    # the check joins only contiguous samples: a zone on the midpoint, active for the first and the last 10 s
    # of a 1000 s flight along the route, is never near the aircraft while active (the chord between the
    # first and last samples, which crosses its centre, is not flown)
    from evtol_wind_planner.airspace import MissionAirspace

    a = collection(circle("ends", geo["mid"][0], geo["mid"][1], 3000.0, active_from=0, active_until=10),
                   circle("ends2", geo["mid"][0], geo["mid"][1], 3000.0, active_from=990, active_until=1000))
    m = mission()
    frame = MissionAirspace(a, m, 487.68, (0.0, 1000.0), 100.0, 50.0, 3.0)
    f = np.linspace(0, 1, 101)
    lat = m.origin_lat + f * (m.destination_lat - m.origin_lat)
    lon = m.origin_lon + f * (m.destination_lon - m.origin_lon)
    chk = frame.check_track(lat, lon, 1000.0 * f)
    assert chk.ok and chk.min_clearance_m > 20000.0
    # and the same zone always active is entered (the check can fail)
    b = collection(circle("always", geo["mid"][0], geo["mid"][1], 3000.0))
    assert not MissionAirspace(b, m, 487.68, (0.0, 1000.0), 100.0, 50.0, 3.0).check_track(lat, lon, 1000.0 * f).ok


def test_a_track_climbing_through_a_zones_ceiling_between_samples_is_checked_in_between(geo):
    # samples 800 / 1000 / 1200 m along the route at 60 / 110 / 160 m: the segment from 800 m to 1000 m
    # climbs through a 100 m ceiling at 960 m (linear in altitude: 60 + 50 x 160 / 200), inside a 150 m
    # circle centred at 1000 m - by 110 m (the circle's radius less the 40 m to its centre). Only the first
    # sample is inside the band and it lies 200 m from the centre: a check of the samples alone sees +50 m.
    from evtol_wind_planner.airspace import MissionAirspace

    g = Geod(ellps="WGS84")
    az, _, _ = g.inv(ORIGIN[1], ORIGIN[0], DEST[1], DEST[0])
    ahead = [g.fwd(ORIGIN[1], ORIGIN[0], az, d)[:2] for d in (1000.0, 800.0, 1000.0, 1200.0)]
    (zlon, zlat), pts = ahead[0], ahead[1:]
    a = collection(circle("low", zlat, zlon, 150.0, floor_m=0.0, ceiling_m=100.0))
    frame = MissionAirspace(a, mission(), 487.68, (0.0, 1000.0), 100.0, 50.0, 3.0)
    lat, lon = np.radians([p[1] for p in pts]), np.radians([p[0] for p in pts])
    chk = frame.check_track(lat, lon, [0.0, 5.0, 10.0], altitude_m=[60.0, 110.0, 160.0])
    assert not chk.ok and chk.violations[0][0] == "low"
    assert chk.violations[0][1] == pytest.approx(110.0, abs=0.5)     # the local frame is not the geodesic
    # above the ceiling all the way: clear (the check can pass)
    assert frame.check_track(lat, lon, [0.0, 5.0, 10.0], altitude_m=[110.0, 120.0, 130.0]).ok
