"""The planner's ``"<node>: airspace"`` /diagnostics entry (msg_adapters.report.airspace_diagnostic) from a
PlanService's status, and the ``airspace_rejected`` report key."""

import json

from diagnostic_msgs.msg import DiagnosticStatus

from evtol_wind_planner.airspace import Airspace
from evtol_wind_planner.result import PlanResult
from evtol_wind_planner.service import PlanService
from msg_adapters.report import result_to_status, service_diagnostics, status_values

PARAMS = {"mode": "wind_optimal", "speed": "fixed", "default_wind": "calm", "queue_size": 2,
          "max_request_age_s": 60.0, "solve_time_limit_s": 5.0, "max_departure_lag_s": 300.0,
          "max_wind_age_s": 3600.0, "airspace_file": ""}
DOC = {"type": "FeatureCollection", "features": [
    {"type": "Feature", "geometry": {"type": "Point", "coordinates": [-74.0, 40.7]},
     "properties": {"name": "tfr", "radius_m": 1000.0}}]}


def _entry(service):
    found = [s for s in service_diagnostics(service.status(), "p") if s.name == "p: airspace"]
    assert len(found) == 1
    return found[0], {kv.key: kv.value for kv in found[0].values}


def test_the_airspace_entry_names_the_zones_their_source_and_the_last_rejection(tmp_path):
    s = PlanService(PARAMS, publish=lambda *a: 0.0, report=lambda r: None)
    entry, v = _entry(s)
    assert entry.level == DiagnosticStatus.OK and v["zones"] == "0" and v["last rejection"] == ""
    f = tmp_path / "standing.geojson"
    f.write_text(json.dumps({**DOC, "features": [{**DOC["features"][0], "properties": {"name": "airport",
                                                                                         "radius_m": 500.0}}]}))
    s.update_params({"airspace_file": str(f)})
    s.inputs.set_topic_airspace(Airspace.from_geojson(DOC, "airspace topic"))
    entry, v = _entry(s)
    assert entry.level == DiagnosticStatus.OK
    assert entry.message == f"2 zone(s) (1 from airspace_file {f}, 1 from the airspace topic)"
    assert (v["zones"], v["zone names"], v["airspace_file"], v["file zones"], v["topic zones"], v["rejected"]) == \
        ("2", "airport, tfr", str(f), "1", "1", "0")
    s.inputs.reject_airspace("airspace topic: data is empty")
    entry, v = _entry(s)
    assert entry.level == DiagnosticStatus.ERROR
    assert entry.message == (f"last airspace message rejected: airspace topic: data is empty; keeping 2 zone(s) "
                             f"(1 from airspace_file {f}, 1 from the airspace topic)")
    assert v["rejected"] == "1" and v["last rejection"] == "airspace message: airspace topic: data is empty"


def test_the_report_carries_airspace_rejected():
    r = PlanResult.failure("INFEASIBLE", "no", "wind_optimal", "fixed", "calm").with_warning(
        "last airspace message rejected (x); planned with 0 zone(s) in force", airspace_rejected="x")
    v = status_values(result_to_status(r, "p"))
    assert v["airspace_rejected"] == "x" and v["warnings"] == 1.0
    assert status_values(result_to_status(PlanResult.failure("INFEASIBLE", "no", "wind_optimal", "fixed", "calm"),
                                          "p"))["airspace_rejected"] == ""
