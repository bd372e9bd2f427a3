"""Published approach/departure bearings (issue 20, profile: full): a pad's bearing (the course flown out of the
origin's pad, into the destination's) holds the path, beyond the FATO and within the surface's extent, inside
the sector of +-30 deg about it whose sides run through the FATO's edge. Every expected value is worked out
here from the plan's samples with a haversine distance and a bearing written in this file; the plan's report
is compared with it, not used for it. Three solves (the default plan is another test module's too)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from independent_flight import EARTH_RADIUS_M

from evtol_wind_planner.mission import Mission, MissionError, PadSettings
from evtol_wind_planner.profiles.pads import pad_verdict
from evtol_wind_planner.wind import calm

KEWR, SOUTH = (40.703869, -74.176071), (40.203523, -74.176071)     # 30 nm due south: the course is 180 deg
EXTENT_M, FATO_M, HALF_DEG = 1219.2, 15.0, 30.0                     # planner.yaml's defaults, restated
ROUNDING_M = 0.2        # the NLP's sector rows may be this much looser than the exact sector at the extent's edge


def offsets_m(result, pad_deg):
    """(distance m, north m, east m) of each sample from the pad: haversine and the initial bearing."""
    tr = result.trajectory
    la0, lo0 = math.radians(pad_deg[0]), math.radians(pad_deg[1])
    la, lo = tr.lat_rad, tr.lon_rad
    a = np.sin((la - la0) / 2) ** 2 + np.cos(la0) * np.cos(la) * np.sin((lo - lo0) / 2) ** 2
    d = 2.0 * EARTH_RADIUS_M * np.arcsin(np.sqrt(a))
    theta = np.arctan2(np.sin(lo - lo0) * np.cos(la), np.cos(la0) * np.sin(la) - np.sin(la0) * np.cos(la) * np.cos(lo - lo0))
    return d, d * np.cos(theta), d * np.sin(theta)


def sector_margins_m(result, pad_deg, axis_deg, half_deg=HALF_DEG):
    """Each sample's distance (m) inside the nearer side of the sector about ``axis_deg`` (the direction from
    the pad the path must lie in), for the samples beyond the FATO and within the extent:
    R_fato + tan(half) along - |across|."""
    d, dn, de = offsets_m(result, pad_deg)
    un, ue = math.cos(math.radians(axis_deg)), math.sin(math.radians(axis_deg))
    near = (d > FATO_M) & (d <= EXTENT_M)
    along, across = dn * un + de * ue, de * un - dn * ue
    return (FATO_M + math.tan(math.radians(half_deg)) * along - np.abs(across))[near]


@pytest.fixture(scope="module")
def battery(config):
    return dataclasses.replace(config.planner.battery, usable_capacity_kWh=400.0)


@pytest.fixture(scope="module")
def plans(planner, battery):
    """The calm route as it is, and with the origin's bearing 090 and the destination's 270 - both 90 deg off
    the 180 deg course: leave eastward, arrive flying west (from the east)."""
    base = Mission.from_degrees(KEWR, SOUTH)
    off = dataclasses.replace(base, origin_pad=PadSettings(bearing_rad=math.radians(90.0)),
                              destination_pad=PadSettings(bearing_rad=math.radians(270.0)))
    out = {name: planner.plan(m, calm(), "wind_optimal", "fixed", profile="full", battery=battery)
           for name, m in (("straight", base), ("off", off))}
    for name, r in out.items():
        assert r.ok, (name, r.message)
    return out


def test_the_path_leaves_and_arrives_inside_the_sectors_90_deg_off_the_course(plans):
    r = plans["off"]
    dep = sector_margins_m(r, KEWR, 90.0)              # the origin's sector lies along the bearing
    arr = sector_margins_m(r, SOUTH, 90.0)             # the destination's on the reciprocal of 270: east of it
    assert dep.size >= 5 and arr.size >= 5             # the path crosses both sectors on several samples
    assert dep.min() >= -ROUNDING_M and arr.min() >= -ROUNDING_M
    # the report measures the same least margin (its bearing and sphere differ from this file's by < 0.1 m)
    assert r.details["min_sector_margin_m"] == pytest.approx(min(dep.min(), arr.min()), abs=0.1)
    assert r.details["min_sector_pad"] == ("origin" if dep.min() < arr.min() else "destination")
    # the courses at the extent's edge within the sectors (+ the FATO's 15 m over ~1.2 km: 0.7 deg)
    assert abs(r.details["departure_bearing_deg"] - 90.0) <= HALF_DEG + 0.8
    assert abs(r.details["arrival_bearing_deg"] - 270.0) <= HALF_DEG + 0.8
    ms = r.details["mission_summary"]
    assert ms["arrival_bearing_deg"] == r.details["arrival_bearing_deg"]


def test_without_the_bearings_the_path_flies_straight_out_and_in(plans):
    # the same route unconstrained leaves and arrives on its 180 deg course, far outside both sectors: the
    # rows are what turned the other plan
    r = plans["straight"]
    assert r.details["departure_bearing_deg"] == pytest.approx(180.0, abs=1.0)
    assert r.details["arrival_bearing_deg"] == pytest.approx(180.0, abs=1.0)
    assert sector_margins_m(r, KEWR, 90.0).min() < -500.0
    assert sector_margins_m(r, SOUTH, 90.0).min() < -500.0
    assert "min_sector_margin_m" not in r.details      # no pad publishes a bearing
    # the turns cost energy, but not much: a few km of flight at the pads (measured +2.2 %)
    e0, e1 = r.summary.energy_MJ, plans["off"].summary.energy_MJ
    assert e0 < e1 < 1.05 * e0


def test_a_bearing_along_the_course_changes_nothing(planner, battery, plans):
    # the sector NLP with an origin without a bearing (its rows always hold) and the destination's along the
    # course: the straight plan already lies inside, so the path is as straight and the energy the same - to the
    # surfaced NLP's local optima: two NLPs (with and without the sector rows), each solved cold, may settle in
    # descents 0.03-0.13 % apart (measured 0.046 % with full_mission.mu_init 1e-4, 1e-12 with IPOPT's 0.1)
    m = dataclasses.replace(Mission.from_degrees(KEWR, SOUTH), destination_pad=PadSettings(bearing_rad=math.pi))
    r = planner.plan(m, calm(), "wind_optimal", "fixed", profile="full", battery=battery)
    assert r.ok, r.message
    assert r.details["arrival_bearing_deg"] == pytest.approx(180.0, abs=1.0)
    assert r.summary.energy_MJ == pytest.approx(plans["straight"].summary.energy_MJ, rel=1.5e-3)
    assert r.details["min_sector_pad"] == "destination" and r.details["min_sector_margin_m"] > 0


@pytest.mark.parametrize("field, value", [("bearing_rad", float("nan")), ("bearing_rad", 7.0),
                                          ("sector_half_width_rad", 0.0), ("sector_half_width_rad", math.pi / 2),
                                          ("bearing_rad", True)])
def test_a_bad_bearing_or_half_width_is_named(field, value):
    with pytest.raises(MissionError, match=f"pad {field}: {value!r}"):
        PadSettings(**{field: value})


def test_the_verdict_names_the_surface_before_the_sector():
    # the one OBSTACLE_SURFACE decision (profiles/pads.py) on the report of the plan made without the pads'
    # constraints: below a surface first, else outside a sector, else the constraints made no difference
    out = {"min_surface_margin_m": 3.0, "min_surface_pad": "origin", "min_sector_margin_m": -42.25,
           "min_sector_pad": "destination"}
    pad, message, fields = pad_verdict(out, "INFEASIBLE")
    assert pad == "destination" and fields == {"min_sector_margin_m": -42.25, "min_sector_pad": "destination"}
    assert message == ("no plan found that keeps within the destination pad's approach/departure sector (INFEASIBLE "
                       "with the surfaces and sectors; without them the mission flies 42.2 m outside it)")
    pad, message, _ = pad_verdict({**out, "min_surface_margin_m": -7.0}, "MAX_ITERATIONS")
    assert pad == "origin" and "7.0 m below it" in message
    assert pad_verdict({**out, "min_sector_margin_m": 0.5}, "INFEASIBLE") is None
