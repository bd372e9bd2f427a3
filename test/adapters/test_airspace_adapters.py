"""The airspace topic (std_msgs/String <-> zones), zone markers, and the report's airspace keys."""

import json
import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticStatus
from pyproj import Geod
from std_msgs.msg import String
from visualization_msgs.msg import Marker

from evtol_wind_planner.airspace import Airspace
from evtol_wind_planner.result import PlanResult
from msg_adapters import AdapterError
from msg_adapters.airspace import airspace_to_string, string_to_airspace
from msg_adapters.markers import zone_markers
from msg_adapters.report import AIRSPACE_KEYS, REPORT_KEYS, result_to_status, status_values

ALT = 487.68
R = 6_371_008.8 + ALT
DOC = {"type": "FeatureCollection", "features": [
    {"type": "Feature", "geometry": {"type": "Point", "coordinates": [-74.0, 40.25]},
     "properties": {"name": "stadium", "radius_m": 2000, "active_from": "2019-01-24T15:00:00Z",
                    "active_until": 1548352800, "ceiling_m": 900, "style": "ignored"}},
    {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [
        [[-74.1, 40.3], [-74.05, 40.3], [-74.05, 40.35], [-74.1, 40.35], [-74.1, 40.3]]]},
     "properties": {"name": "helipad"}}]}


def test_topic_round_trip_keeps_every_zone_and_field():
    a = string_to_airspace(String(data=json.dumps(DOC)))
    assert [z.name for z in a.zones] == ["stadium", "helipad"]
    s = a.zones[0]
    assert s.active_from_s == 1548342000.0 and s.active_until_s == 1548352800.0 and s.ceiling_m == 900
    back = string_to_airspace(airspace_to_string(a))
    assert back.zones == a.zones
    assert len(string_to_airspace(String(data='{"type": "FeatureCollection", "features": []}'))) == 0


@pytest.mark.parametrize("data, words", [
    ("", ["data is empty"]),
    ("{]", ["not valid JSON"]),
    (json.dumps({"type": "Feature"}), ["FeatureCollection", "'Feature'"]),
    (json.dumps({**DOC, "features": [DOC["features"][1], {**DOC["features"][0], "properties": {"name": "stadium"}}]}),
     ["features[1]", "'stadium'", "radius_m"]),
])
def test_malformed_topic_messages_raise_adapter_errors(data, words):
    with pytest.raises(AdapterError) as e:
        string_to_airspace(String(data=data))
    for w in words:
        assert w in str(e.value)
    assert "airspace topic" in str(e.value) or "empty" in str(e.value)


def test_zone_markers_outline_radius_colours_and_names():
    a = Airspace.from_geojson(DOC)
    origin = (math.radians(40.25), math.radians(-74.0), ALT)   # the circle's centre
    ma = zone_markers(a, origin, ALT, t_s=1548345600.0)        # inside the stadium's window
    lines = [m for m in ma.markers if m.ns == "zones"]
    names = [m for m in ma.markers if m.ns == "zone_names"]
    assert len(lines) == 2 and [m.text for m in names] == ["stadium", "helipad"]
    assert all(m.header.frame_id == "map" and m.type == Marker.LINE_STRIP for m in lines)
    # the circle's outline: 2000 m from its centre (the origin of map) on the cruise sphere
    r = [math.sqrt(p.x ** 2 + p.y ** 2 + p.z ** 2) for p in lines[0].points]
    assert np.allclose(r, 2000.0, rtol=1e-6)
    assert lines[0].color.r > 0.8                               # active: red
    # the polygon's corner (-74.1, 40.3): east/north offsets from pyproj's Geod on the same sphere
    az, _, d = Geod(a=R, b=R).inv(-74.0, 40.25, -74.1, 40.3)
    p0 = lines[1].points[0]
    assert math.hypot(p0.x, p0.y) == pytest.approx(d, rel=1e-4)
    assert math.degrees(math.atan2(p0.x, p0.y)) == pytest.approx(az, abs=0.01)
    assert (lines[1].points[0].x, lines[1].points[0].y) == (lines[1].points[-1].x, lines[1].points[-1].y)
    later = zone_markers(a, origin, ALT, t_s=1548352800.0 + 1, clear=True)
    assert later.markers[0].action == Marker.DELETEALL
    assert [m for m in later.markers if m.ns == "zones"][0].color.r == pytest.approx(0.5)   # inactive: grey


def test_report_carries_the_airspace_keys_and_errors():
    cands = [{"label": "stadium:left", "status": "OK", "path_length_m": 55785.0, "energy_MJ": 174.05},
             {"label": "stadium:right", "status": "RESIM_MISS", "path_length_m": 55790.0, "energy_MJ": float("nan")}]
    r = PlanResult.failure("AIRSPACE_VIOLATION", "the re-simulated path enters active zone 'stadium' by 7.1 m",
                           "wind_optimal", "fixed", "calm", "3.000000000", zones_considered=1,
                           min_zone_clearance_m=-7.1, closest_zone="stadium", airspace_candidates=cands)
    s = result_to_status(r, "wind_optimal_planner")
    assert s.level == DiagnosticStatus.ERROR and "'stadium'" in s.message
    v = status_values(s)
    assert set(AIRSPACE_KEYS) <= set(REPORT_KEYS)
    assert v["zones_considered"] == 1 and v["min_zone_clearance_m"] == -7.1 and v["closest_zone"] == "stadium"
    assert json.loads(v["airspace_candidates"])[1] == {**cands[1], "energy_MJ": None}
    c = result_to_status(PlanResult.failure("AIRSPACE_CONFLICT", "x", "great_circle", "fixed", "calm"), "gc")
    assert c.level == DiagnosticStatus.ERROR and status_values(c)["zones_considered"] == ""
