"""The airspace rule (evtol_wind_planner.inputs, module docstring "airspace") through the service, as plain
Python: the zones in force are the union of the ``airspace_file`` set and the ``airspace`` topic's set, every
job is planned with the set in force when the worker takes it, a rejected update keeps the set in force.

The planner is the stand-in of test_service.py: it records the names of the zones it was given.
"""

import json
import threading

import pytest

from evtol_wind_planner.airspace import Airspace, AirspaceError
from evtol_wind_planner.service import Job
from test_service import Host, _mission, _ok


def _doc(*names_and_lons):
    """A FeatureCollection of 1 km circles at latitude 40.7 (names and longitudes in degrees)."""
    return {"type": "FeatureCollection", "features": [
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": [lon, 40.7]},
         "properties": {"name": name, "radius_m": 1000.0}} for name, lon in names_and_lons]}


def _file(tmp_path, name, doc):
    f = tmp_path / name
    f.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return str(f)


@pytest.fixture
def host():
    h = Host()
    yield h
    h.service.stop()


def _zones_of(host, k):
    return host.reported[k].details["zones"]


def test_every_job_is_planned_with_the_file_zones_and_the_warm_up_with_none(host, tmp_path):
    path = _file(tmp_path, "standing.geojson", _doc(("airport", -74.0), ("stadium", -73.8)))
    assert [z.name for z in host.service.inputs.load_airspace_file(path).zones] == ["airport", "stadium"]
    warm = host.start()
    assert warm.details["zones"] == ()              # a zone on the warm-up route must not fail configure
    host.service.submit(Job(_mission("1.000000000"), "topic"))
    host.service.submit(Job(_mission("2.000000000"), "service"))
    host.wait_reports(2)
    assert [_zones_of(host, k) for k in (0, 1)] == [("airport", "stadium")] * 2
    assert host.published_zones == [("airport", "stadium")]    # the markers draw what the plan was made with
    a = host.service.inputs.airspace
    assert (a.file, a.file_zones, a.topic_zones, a.from_topic, a.error) == (path, 2, 0, False, "")
    assert a.describe() == f"2 zone(s) (2 from airspace_file {path})"


def test_no_zones_at_all_is_an_empty_airspace_not_none(host):
    host.start()
    host.service.submit(Job(_mission("1.000000000"), "topic"))
    host.wait_reports(1)
    assert _zones_of(host, 0) == ()                  # every report carries zones_considered (0)
    assert host.service.inputs.airspace.describe() == "0 zone(s) (no airspace_file, no airspace message)"


def test_file_and_topic_zones_combine_as_a_union_and_an_empty_collection_clears_only_the_topic_set(host, tmp_path):
    host.service.inputs.load_airspace_file(_file(tmp_path, "standing.geojson", _doc(("airport", -74.0))))
    host.start()
    host.service.inputs.set_topic_airspace(Airspace.from_geojson(_doc(("tfr", -73.9), ("tfr 2", -73.7)), "airspace topic"))
    host.service.submit(Job(_mission("1.000000000"), "topic"))
    host.wait_reports(1)
    assert _zones_of(host, 0) == ("airport", "tfr", "tfr 2")
    host.service.inputs.set_topic_airspace(Airspace.from_geojson(_doc(("tfr 3", -73.6)), "airspace topic"))  # replaces
    host.service.submit(Job(_mission("2.000000000"), "topic"))
    host.wait_reports(2)
    assert _zones_of(host, 1) == ("airport", "tfr 3")
    host.service.inputs.set_topic_airspace(Airspace.from_geojson(_doc(), "airspace topic"))     # cleared: the file's stay
    host.service.submit(Job(_mission("3.000000000"), "topic"))
    host.wait_reports(3)
    assert _zones_of(host, 2) == ("airport",)
    host.service.update_params({"airspace_file": ""})                                   # no file: no zones
    host.service.submit(Job(_mission("4.000000000"), "topic"))
    host.wait_reports(4)
    assert _zones_of(host, 3) == ()
    a = host.service.inputs.airspace
    assert (a.file, a.file_zones, a.topic_zones, a.from_topic) == ("", 0, 0, True)
    assert host.service.params["airspace_file"] == ""


def test_a_name_in_both_sets_is_refused_either_way_and_nothing_changes(host, tmp_path):
    path = _file(tmp_path, "standing.geojson", _doc(("airport", -74.0)))
    host.service.inputs.load_airspace_file(path)
    with pytest.raises(AirspaceError, match=r"zone names must be unique; repeated \['airport'\]"):
        host.service.inputs.set_topic_airspace(Airspace.from_geojson(_doc(("airport", -73.9)), "airspace topic"))
    host.service.inputs.set_topic_airspace(Airspace.from_geojson(_doc(("tfr", -73.9)), "airspace topic"))
    other = _file(tmp_path, "other.geojson", _doc(("tfr", -73.5)))
    with pytest.raises(AirspaceError, match=r"repeated \['tfr'\]"):
        host.service.update_params({"airspace_file": other, "queue_size": 7})
    assert host.service.params.get("airspace_file") is None and host.service.params["queue_size"] == 2   # atomic
    a = host.service.inputs.airspace
    assert [z.name for z in a.zones.zones] == ["airport", "tfr"] and a.file == path
    assert a.rejected == 1 and a.last_rejection.startswith(f"airspace_file {other!r}: ")


@pytest.mark.parametrize("text,reason", [
    ('{"type": "FeatureCollection", "features": [', "not valid JSON"),
    (json.dumps({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {"name": "x"},
                 "geometry": {"type": "Point", "coordinates": [-74.0, 40.7]}}]}), "missing property 'radius_m'"),
])
def test_a_file_that_does_not_load_is_refused_with_the_reason_and_the_zones_in_force_stay(host, tmp_path, text, reason):
    good = _file(tmp_path, "good.geojson", _doc(("airport", -74.0)))
    host.service.update_params({"airspace_file": good})
    bad = _file(tmp_path, "bad.geojson", text)
    with pytest.raises(AirspaceError, match=reason) as e:
        host.service.update_params({"airspace_file": bad})
    assert str(e.value).startswith(bad)                        # the reason names the file
    assert host.service.params["airspace_file"] == good
    a = host.service.inputs.airspace
    assert a.file == good and [z.name for z in a.zones.zones] == ["airport"] and a.error == ""   # not a topic error
    with pytest.raises(AirspaceError, match="cannot be read"):
        host.service.inputs.load_airspace_file(str(tmp_path / "missing.geojson"))
    assert host.service.inputs.airspace.rejected == 2


def test_while_the_last_airspace_message_is_rejected_plans_warn_and_a_good_one_clears_it(host):
    host.start()
    host.service.inputs.set_topic_airspace(Airspace.from_geojson(_doc(("tfr", -73.9)), "airspace topic"))
    kept = host.service.inputs.reject_airspace("airspace topic: not valid JSON (Expecting value at line 1 column 1)")
    assert kept == "1 zone(s) (1 from the airspace topic)"
    host.service.submit(Job(_mission("1.000000000"), "topic"))
    host.wait_reports(1)
    r = host.reported[0]
    warning = ("last airspace message rejected (airspace topic: not valid JSON (Expecting value at line 1 column 1)); "
               "planned with 1 zone(s) in force")
    assert r.status == "OK" and r.details["warnings"] == [warning] and r.message.endswith(f"; WARN {warning}")
    assert r.details["airspace_rejected"].startswith("airspace topic: not valid JSON") and _zones_of(host, 0) == ("tfr",)
    assert host.published_zones == [("tfr",)]       # still planned, published, with the zones in force
    a = host.service.inputs.airspace
    assert a.error.startswith("airspace topic: not valid JSON") and a.rejected == 1
    host.service.inputs.set_topic_airspace(Airspace.from_geojson(_doc(), "airspace topic"))
    host.service.submit(Job(_mission("2.000000000"), "topic"))
    host.wait_reports(2)
    assert "warnings" not in host.reported[1].details and "airspace_rejected" not in host.reported[1].details
    a = host.service.inputs.airspace
    assert a.error == "" and a.last_rejection.startswith("airspace message: airspace topic: not valid JSON")


def test_a_zone_arriving_during_a_solve_changes_the_next_request_not_the_one_in_flight():
    entered, release = threading.Event(), threading.Event()

    def held(mission, *a, **kw):
        if mission.request_id == "1.000000000":
            entered.set()
            release.wait(30)
        return _ok(mission, *a, **kw)

    h = Host(plan=held)
    try:
        h.start()
        h.service.submit(Job(_mission("1.000000000"), "topic"))
        assert entered.wait(10)
        h.service.submit(Job(_mission("2.000000000"), "topic"))    # queued before the zone arrives
        h.service.inputs.set_topic_airspace(Airspace.from_geojson(_doc(("tfr", -73.9)), "airspace topic"))  # mid-solve
        release.set()
        h.wait_reports(2)
        # the one in flight keeps what it started with; the queued one gets the zone: read at take, not intake
        assert [_zones_of(h, 0), _zones_of(h, 1)] == [(), ("tfr",)]
        assert h.published_zones == [(), ("tfr",)]
    finally:
        release.set()
        h.service.stop()
