"""Study specs: the paper's four cases as shipped, generators, and validation messages."""

import math

import pytest

from evtol_wind_planner import geodesy
from evtol_wind_planner.cli import main
from evtol_wind_planner.paper import ROUTES
from evtol_wind_planner.studies import SpecError, load_spec, spec_from_mapping
from evtol_wind_planner.studies.reproduce import CASES, spec_paths


def test_shipped_specs_are_the_papers_routes():
    """Every route of paper.ROUTES is in the installed specs with its coordinates and published numbers."""
    specs = {p.stem: load_spec(p) for p in spec_paths()}
    assert tuple(specs) == CASES
    for pr in ROUTES:
        spec = specs[pr.case]
        assert spec.wind.kind == "paper" and spec.wind.options["paper"] == pr.wind
        r = next(r for r in spec.routes if r.origin_deg == pr.origin_deg and r.destination_deg == pr.destination_deg)
        assert r.scenario == pr.scenario
        assert r.paper.get("wind_optimal") == pr.wind_optimal and r.paper.get("great_circle") == pr.great_circle
        assert set(spec.speeds) == {"fixed", "free"} and set(spec.modes) == {"wind_optimal", "great_circle"}
    assert sum(len(s.routes) for s in specs.values()) == len(ROUTES)


def test_random_generator_lengths_and_seed():
    d = {"name": "r", "wind": {"paper": "ny"},
         "routes": [{"generate": "random", "vertiport": [40.703869, -74.176071], "n": 7, "length_nm": [10, 20],
                     "radius_nm": 3, "seed": 4}]}
    a, b = spec_from_mapping(d), spec_from_mapping(d)
    assert a.routes == b.routes and len(a.routes) == 7
    for r in a.routes:
        assert 10 - 1e-6 <= r.length_nm() <= 20 + 1e-6
        la, lo = map(math.radians, r.origin_deg)
        off = geodesy.distance_m(la, lo, math.radians(40.703869), math.radians(-74.176071)) / geodesy.METERS_PER_NM
        assert off <= 3 + 1e-9
    d["routes"][0]["seed"] = 5
    assert spec_from_mapping(d).routes != a.routes
    assert len(a.tasks()) == 7 * 2  # default modes WO + GC, speed fixed


def test_pairs_generator():
    d = {"wind": {"paper": "dfw"}, "routes": [{"generate": "pairs", "vertiports": {
        "KKEG": [32.901767, -97.193954], "KDAL": [32.847111, -96.851778], "KADS": [32.968556, -96.836444]}}],
        "speeds": ["fixed", "free"]}
    s = spec_from_mapping(d, "pairs.yaml")
    assert len(s.routes) == 6 and {r.name for r in s.routes} >= {"KKEG-KDAL", "KDAL-KKEG"}
    assert len(s.tasks()) == 6 * 2 * 2 and s.name == "pairs"


@pytest.mark.parametrize("patch,match", [
    ({"modes": ["fastest"]}, r"modes \['fastest'\].*allowed"),
    ({"wind": {"paper": "chicago"}}, r"wind.paper: 'chicago'"),
    ({"wind": {"paper": "ny", "uniform": {"north_mps": 1, "east_mps": 2}}}, "exactly one of"),
    ({"routes": [{"name": "a", "origin": [40, -74], "destination": [41, -74]},
                 {"name": "a", "origin": [40, -74], "destination": [40, -73]}]}, r"repeated \['a'\]"),
    ({"routes": [{"name": "a", "origin": [95, -74], "destination": [41, -74]}]}, r"routes\[0\].origin"),
    ({"routes": [{"generate": "random", "vertiport": [40, -74], "n": 0, "length_nm": 10}]}, r"routes\[0\].n"),
    ({"colour": "red"}, r"unknown keys \['colour'\]"),
])
def test_validation_messages(patch, match):
    d = {"name": "v", "wind": {"paper": "ny"},
         "routes": [{"name": "a", "origin": [40.7, -74.2], "destination": [40.2, -74.2]}], **patch}
    with pytest.raises(SpecError, match=match):
        spec_from_mapping(d, "v.yaml")


def test_cli_bad_spec_one_line_exit_2(tmp_path, capsys):
    p = tmp_path / "bad.yaml"
    p.write_text("name: bad\nwind: {paper: ny}\nroutes: []\n")
    assert main(["study", str(p), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "bad.yaml" in err and "routes" in err
    assert main(["study", str(tmp_path / "nope.yaml")]) == 2
    assert "nope.yaml: cannot be read" in capsys.readouterr().err


def _zones(tmp_path, radius):
    import json

    f = tmp_path / "zones.geojson"
    f.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": [-74.0, 40.25]},
         "properties": {"name": "stadium", "radius_m": radius}}]}))
    return f


def test_spec_attaches_an_airspace_file_relative_to_itself(tmp_path, config):
    from evtol_wind_planner.studies.worker import solve_task, wind_payload

    _zones(tmp_path, 2000)
    d = {"name": "z", "wind": {"paper": "calm"}, "airspace": "zones.geojson",
         "routes": [{"name": "north", "origin": [40.0, -74.0], "destination": [40.5, -74.0]}],
         "modes": ["wind_optimal", "great_circle"]}
    s = spec_from_mapping(d, str(tmp_path / "z.yaml"), str(tmp_path))
    assert s.airspace_file == str(tmp_path / "zones.geojson") and len(s.airspace()) == 1
    tasks = s.tasks()
    assert all(t["airspace_file"] == s.airspace_file for t in tasks)
    wind = s.wind.build(config.aircraft.cruise_altitude_m)[0]
    rows = {t["mode"]: solve_task(t, wind_payload(wind), config)["row"] for t in tasks}
    assert rows["wind_optimal"]["status"] == "OK"
    assert rows["great_circle"]["status"] == "AIRSPACE_CONFLICT" and "'stadium'" in rows["great_circle"]["message"]
    assert "airspace_file" not in spec_from_mapping({**d, "airspace": None}).tasks()[0]


def test_spec_with_malformed_airspace_names_file_and_zone(tmp_path):
    _zones(tmp_path, -3)
    d = {"wind": {"paper": "calm"}, "airspace": "zones.geojson",
         "routes": [{"name": "north", "origin": [40.0, -74.0], "destination": [40.5, -74.0]}]}
    with pytest.raises(SpecError, match=r"z.yaml: airspace: .*zones.geojson: features\[0\] \('stadium'\): radius_m -3"):
        spec_from_mapping(d, "z.yaml", str(tmp_path))
    with pytest.raises(SpecError, match="cannot be read"):
        spec_from_mapping({**d, "airspace": "missing.geojson"}, "z.yaml", str(tmp_path))
