"""The input registry (evtol_wind_planner.inputs) as plain Python: which wind field and which zones a job
takes, what is kept when an update is rejected and why, the airspace union, and the notes a job's snapshot
puts on every result. No service, no worker, no ROS: the rules one by one, with their exact texts."""

import json
import math
import subprocess
import sys
import threading

import pytest

from evtol_wind_planner.airspace import Airspace, AirspaceError
from evtol_wind_planner.inputs import InputSnapshot, PlanInputs, wind_age
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.result import PlanResult
from evtol_wind_planner.wind import uniform

NOW_S = 1_700_000_000.0
CALM = "calm (uniform W_N=0 m/s, W_E=0 m/s)"       # how the embedded default "calm" describes itself


class StampedWind:
    """A stand-in field with a valid time (the registry reads only ``valid_time_s`` and ``describe()``)."""

    def __init__(self, valid_time_s, name="wind_field@x"):
        self.valid_time_s, self.name = valid_time_s, name

    def describe(self):
        return self.name


def _zones(*names, lat=40.7, source="airspace topic"):
    """1 km circles, 0.1 deg apart in longitude, one per name."""
    return Airspace.from_geojson({"type": "FeatureCollection", "features": [
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": [-74.0 + 0.1 * k, lat]},
         "properties": {"name": n, "radius_m": 1000.0}} for k, n in enumerate(names)]}, source)


def _file(tmp_path, *names):
    f = tmp_path / "standing.geojson"
    f.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": [-73.0 - 0.1 * k, 40.0]},
         "properties": {"name": n, "radius_m": 500.0}} for k, n in enumerate(names)]}))
    return str(f)


def _names(airspace):
    return [z.name for z in airspace.zones]


def _ok(message="planned"):
    return PlanResult(status="OK", message=message, mode="wind_optimal", speed="fixed", wind_source="w")


def _mission(departure_s=NOW_S):
    return Mission.from_degrees((40.7, -74.2), (40.7, -73.5), departure_time_s=departure_s, request_id="1.0")


def test_the_inputs_module_imports_no_ros():
    code = ("import sys, evtol_wind_planner.inputs; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'msg_adapters') or '_msgs' in m))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


# -- the wind ----------------------------------------------------------------------------------------
def test_the_embedded_default_follows_default_wind_until_a_field_comes_from_the_topic():
    inputs = PlanInputs("calm")
    w = inputs.snapshot().wind
    assert (w.field.describe(), w.from_topic, math.isnan(w.received_s), w.rejected, w.rejections) == \
        (CALM, False, True, "", 0)
    inputs.set_default_wind("dfw")
    assert inputs.wind.field.name == "dfw" and not inputs.wind.from_topic
    field = uniform(1.0, 2.0, name="wind_field")
    assert inputs.set_wind(field, NOW_S) is None
    inputs.set_default_wind("ny")                        # a topic field is not replaced by a parameter
    w = inputs.wind
    assert w.field is field and w.from_topic and w.received_s == NOW_S


def test_a_rejected_wind_field_is_named_counted_and_the_kept_one_stays():
    inputs = PlanInputs("calm")
    assert inputs.reject_wind("fields: missing field 'wind_east'") == CALM
    assert inputs.reject_wind("data: 6720 bytes, expected 6760") == CALM
    w = inputs.wind
    assert w.field.describe() == CALM and not w.from_topic
    assert w.rejected == "data: 6720 bytes, expected 6760" and w.rejections == 2   # the LAST reason, every count


def test_rejected_then_good_then_rejected_again_each_job_notes_what_it_took():
    inputs = PlanInputs("calm")
    inputs.reject_wind("bad cloud")
    taken_rejected = inputs.snapshot()
    good = uniform(0.0, 3.0, name="wind_field")
    inputs.set_wind(good, NOW_S)
    taken_good = inputs.snapshot()
    assert inputs.reject_wind("data truncated") == "wind_field (uniform W_N=0 m/s, W_E=3 m/s)"   # now kept: the good one
    taken_again = inputs.snapshot()

    first = taken_rejected.noted(_ok())
    assert first.details["warnings"] == [f"last wind_field rejected (bad cloud); planned in {CALM}"]
    assert first.details["wind_rejected"] == "bad cloud"
    assert first.message == f"planned; WARN last wind_field rejected (bad cloud); planned in {CALM}"
    clean = taken_good.noted(_ok())
    assert clean == _ok()                                 # a good field cleared the note
    assert taken_good.wind.rejections == 1                # ... not the count
    again = taken_again.noted(_ok())
    assert again.details["warnings"] == [
        "last wind_field rejected (data truncated); planned in wind_field (uniform W_N=0 m/s, W_E=3 m/s)"]
    # a snapshot is what the job took: later updates do not change it
    assert taken_rejected.field.describe() == CALM and taken_rejected.wind.rejected == "bad cloud"


def test_a_failure_taken_while_the_wind_stood_rejected_carries_the_note_too():
    inputs = PlanInputs("calm")
    inputs.reject_wind("bad cloud")
    r = inputs.snapshot().noted(PlanResult.failure("INFEASIBLE", "no", "wind_optimal", "fixed", CALM))
    assert r.status == "INFEASIBLE" and r.message == f"no; WARN last wind_field rejected (bad cloud); planned in {CALM}"
    assert r.details["wind_rejected"] == "bad cloud"


def test_a_field_already_too_old_on_arrival_says_so():
    inputs = PlanInputs("calm")
    assert inputs.set_wind(StampedWind(NOW_S - 7200.0), NOW_S - 10.0, max_wind_age_s=3600.0) == \
        "stale wind: wind_field@x is 7190.0 s old (valid time vs now; max_wind_age_s 3600 s)"
    assert inputs.set_wind(StampedWind(NOW_S - 7200.0), NOW_S - 10.0, max_wind_age_s=0.0) is None   # 0 = no limit
    assert inputs.set_wind(StampedWind(NOW_S - 60.0), NOW_S, max_wind_age_s=3600.0) is None


def test_wind_age_from_the_valid_time_or_the_arrival():
    assert wind_age(StampedWind(1000.0), True, 5000.0, 1600.0) == (600.0, "departure time minus the field's valid time")
    assert wind_age(StampedWind(None), True, 5000.0, 5250.0) == \
        (250.0, "time since it arrived (the field has no valid time)")
    assert wind_age(StampedWind(1000.0), False, 5000.0, 1600.0) == (None, "")   # embedded default: no age


def test_a_job_carries_its_fields_age_at_departure_and_a_stale_warning_beyond_the_limit():
    inputs = PlanInputs("calm")
    assert "wind_age_s" not in inputs.snapshot().with_wind_age(_ok(), _mission(), NOW_S, 3600.0).details  # default
    inputs.set_wind(StampedWind(NOW_S - 7200.0), NOW_S - 100.0)
    taken = inputs.snapshot()
    r = taken.with_wind_age(_ok(), _mission(departure_s=NOW_S + 600.0), NOW_S, 3600.0)
    assert r.details["wind_age_s"] == pytest.approx(7800.0)   # at the departure, from the valid time
    assert r.details["warnings"] == ["stale wind: wind_field@x is 7800.0 s old (departure time minus the field's "
                                     "valid time); max_wind_age_s 3600 s"]
    fine = taken.with_wind_age(_ok(), _mission(departure_s=NOW_S + 600.0), NOW_S, 0.0)   # 0 = no limit
    assert fine.details["wind_age_s"] == pytest.approx(7800.0) and "warnings" not in fine.details
    # no valid time: the time since it arrived, at the later of now and the departure
    inputs.set_wind(StampedWind(None, "wind_field"), NOW_S - 100.0)
    taken = inputs.snapshot()
    assert taken.with_wind_age(_ok(), _mission(departure_s=NOW_S - 50.0), NOW_S, 3600.0).details["wind_age_s"] == \
        pytest.approx(100.0)
    assert taken.with_wind_age(_ok(), _mission(departure_s=NOW_S + 50.0), NOW_S, 3600.0).details["wind_age_s"] == \
        pytest.approx(150.0)


# -- the airspace ------------------------------------------------------------------------------------
def test_the_zones_in_force_are_the_union_of_the_file_and_the_topic(tmp_path):
    inputs = PlanInputs("calm")
    assert inputs.airspace.describe() == "0 zone(s) (no airspace_file, no airspace message)"
    path = _file(tmp_path, "airport")
    assert _names(inputs.load_airspace_file(path)) == ["airport"]
    assert _names(inputs.set_topic_airspace(_zones("tfr", "tfr 2"))) == ["airport", "tfr", "tfr 2"]
    a = inputs.airspace
    assert (a.file, a.file_zones, a.topic_zones, a.from_topic, a.error, a.rejected) == (path, 1, 2, True, "", 0)
    assert a.describe() == f"3 zone(s) (1 from airspace_file {path}, 2 from the airspace topic)"
    assert _names(inputs.set_topic_airspace(_zones("tfr 3"))) == ["airport", "tfr 3"]   # a message replaces the set
    assert _names(inputs.set_topic_airspace(_zones())) == ["airport"]          # empty: clears the topic's, not the file's
    assert _names(inputs.load_airspace_file("")) == []                        # no file: the file's set is gone
    a = inputs.airspace
    assert (a.file, a.file_zones, a.topic_zones, a.from_topic) == ("", 0, 0, True)
    assert a.describe() == "0 zone(s) (0 from the airspace topic)"


def test_a_name_in_both_sets_is_refused_whichever_arrives_second(tmp_path):
    inputs = PlanInputs("calm")
    inputs.load_airspace_file(_file(tmp_path, "airport"))
    with pytest.raises(AirspaceError, match=r"zone names must be unique; repeated .*airport"):
        inputs.set_topic_airspace(_zones("tfr", "airport"))
    a = inputs.airspace
    assert _names(a.zones) == ["airport"] and a.topic_zones == 0 and a.rejected == 0   # nothing changed
    inputs.set_topic_airspace(_zones("tfr"))
    clash = tmp_path / "other"
    clash.mkdir()
    with pytest.raises(AirspaceError, match=r"zone names must be unique; repeated .*tfr"):
        inputs.load_airspace_file(_file(clash, "tfr"))
    a = inputs.airspace
    assert _names(a.zones) == ["airport", "tfr"] and a.file == str(tmp_path / "standing.geojson")
    assert a.rejected == 1 and a.last_rejection.startswith(f"airspace_file {str(clash / 'standing.geojson')!r}: ")
    assert a.error == ""                  # a refused file is no rejected airspace message: plans carry no note


def test_a_file_that_does_not_load_is_counted_and_the_zones_stay(tmp_path):
    inputs = PlanInputs("calm")
    inputs.set_topic_airspace(_zones("tfr"))
    missing = str(tmp_path / "missing.geojson")
    with pytest.raises(AirspaceError):
        inputs.load_airspace_file(missing)
    a = inputs.airspace
    assert _names(a.zones) == ["tfr"] and a.file == "" and a.rejected == 1
    assert a.last_rejection.startswith(f"airspace_file {missing!r}: ")


def test_a_rejected_airspace_message_keeps_the_zones_and_notes_every_job_until_a_good_one():
    inputs = PlanInputs("calm")
    inputs.set_topic_airspace(_zones("tfr", "tfr 2"))
    kept = inputs.reject_airspace("airspace topic: not valid JSON (Expecting value at line 1 column 1)")
    assert kept == "2 zone(s) (2 from the airspace topic)"
    a = inputs.airspace
    assert _names(a.zones) == ["tfr", "tfr 2"] and a.rejected == 1
    assert a.error == "airspace topic: not valid JSON (Expecting value at line 1 column 1)"
    assert a.last_rejection == "airspace message: airspace topic: not valid JSON (Expecting value at line 1 column 1)"
    r = inputs.snapshot().noted(_ok())
    assert r.details["warnings"] == ["last airspace message rejected (airspace topic: not valid JSON (Expecting "
                                     "value at line 1 column 1)); planned with 2 zone(s) in force"]
    assert r.details["airspace_rejected"] == a.error
    inputs.set_topic_airspace(_zones())                  # a good (empty) message clears the note and the zones
    assert inputs.snapshot().noted(_ok()) == _ok() and inputs.airspace.rejected == 1


# -- what a job takes --------------------------------------------------------------------------------
def test_a_snapshot_carries_the_field_the_zones_and_both_notes_wind_first(tmp_path):
    inputs = PlanInputs("calm")
    inputs.load_airspace_file(_file(tmp_path, "airport"))
    field = uniform(0.0, 5.0, name="wind_field")
    inputs.set_wind(field, NOW_S)
    inputs.reject_wind("bad cloud")
    inputs.reject_airspace("bad zones")
    taken = inputs.snapshot()
    assert taken.field is field and _names(taken.zones) == ["airport"]
    assert (taken.wind.from_topic, taken.wind.received_s, taken.wind.rejected, taken.airspace.error) == \
        (True, NOW_S, "bad cloud", "bad zones")
    assert taken.noted(_ok()).details["warnings"] == [
        "last wind_field rejected (bad cloud); planned in wind_field (uniform W_N=0 m/s, W_E=5 m/s)",
        "last airspace message rejected (bad zones); planned with 1 zone(s) in force"]
    inputs.set_wind(uniform(1.0, 1.0, name="newer"), NOW_S + 1.0)     # after the job was taken
    inputs.set_topic_airspace(_zones("tfr"))
    assert taken.field is field and _names(taken.zones) == ["airport"] and taken.airspace.error == "bad zones"


def test_the_warm_up_takes_the_embedded_default_no_zones_and_no_notes():
    taken = InputSnapshot.embedded("ny")
    assert taken.field.name == "ny" and not taken.wind.from_topic and len(taken.zones) == 0
    assert taken.noted(_ok()) == _ok()
    assert "wind_age_s" not in taken.with_wind_age(_ok(), _mission(), NOW_S, 3600.0).details


def test_snapshots_taken_during_updates_are_each_one_consistent_state():
    """Updates from one thread, snapshots from another: a snapshot never mixes a field with another
    field's rejection state (each rejection below names the field it keeps)."""
    inputs = PlanInputs("calm")
    stop, bad = threading.Event(), []

    def update():
        k = 0
        while not stop.is_set():
            k += 1
            inputs.set_wind(uniform(0.0, float(k), name=f"f{k}"), NOW_S)
            inputs.reject_wind(f"after f{k}")

    t = threading.Thread(target=update)
    t.start()
    try:
        for _ in range(20000):
            w = inputs.snapshot().wind
            if w.rejected and w.rejected != f"after {w.field.name}":
                bad.append((w.field.name, w.rejected))
    finally:
        stop.set()
        t.join()
    assert bad == [] and inputs.wind.rejections > 0
