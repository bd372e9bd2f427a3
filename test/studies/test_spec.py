"""Study specs: the paper's four cases as shipped, generators, and validation messages."""

import math

import pytest

from evtol_wind_planner import geodesy
from evtol_wind_planner.cli import main
from evtol_wind_planner.studies import SpecError, load_spec, spec_from_mapping
from evtol_wind_planner.studies.reproduce import CASES, spec_paths


def _nm(o, d):
    """Great-circle length (nm) by the haversine formula, written here (sphere R = 6371008.8 m)."""
    (la1, lo1), (la2, lo2) = (map(math.radians, o), map(math.radians, d))
    h = math.sin((la2 - la1) / 2) ** 2 + math.cos(la1) * math.cos(la2) * math.sin((lo2 - lo1) / 2) ** 2
    return 2 * 6371008.8 * math.asin(math.sqrt(h)) / 1852.0


# The paper's routes as its text describes them: three 30 nm routes per city (Tables 3, 5), Table 6 "extended
# to 50 nm" (its printed end points are 70.0 nm apart) and Table 7 (printed: 49.9 nm, text: 30 nm); the two
# published result pairs (energy MJ, duration s) of Tables 6 and 7.
PAPER = {
    "dfw": ({"dfw-crosswind": 30.0, "dfw-headwind": 30.0, "dfw-tailwind": 30.0}, {}),
    "ny": ({"ny-crosswind": 30.0, "ny-headwind": 30.0, "ny-tailwind": 30.0}, {}),
    "ny-headwind-50nm": ({"ny-headwind-ext": 70.0},
                         {"ny-headwind-ext": {"wind_optimal": (629.88, 4037.71), "great_circle": (646.45, 4143.9)}}),
    "dfw-simulated": ({"dfw-simulated": 49.9},
                      {"dfw-simulated": {"wind_optimal": (220.54, 1413.76), "great_circle": (223.12, 1430.02)}}),
}
VERTIPORT = {"dfw": (32.901767, -97.193954), "ny": (40.703869, -74.176071), "dfw-simulated": (32.901767, -97.193954)}


def test_shipped_specs_are_the_papers_cases():
    """The installed specs (which name paper.py's routes) give the paper's routes: names, lengths as the
    text states them (0.1 nm: the printed coordinates have 6 decimals, the lengths differ from 30 nm by
    < 0.08 nm), the vertiport they start from, and the published numbers."""
    specs = {p.stem: load_spec(p) for p in spec_paths()}
    assert tuple(specs) == CASES == tuple(PAPER)
    for case, (lengths, published) in PAPER.items():
        spec = specs[case]
        assert spec.wind.kind == "paper" and spec.wind.options["paper"] == {"ny-headwind-50nm": "ny"}.get(case, case)
        assert {r.name: _nm(r.origin_deg, r.destination_deg) for r in spec.routes} == \
            pytest.approx(lengths, abs=0.1)
        for r in spec.routes:
            assert r.paper == published.get(r.name, {}), r.name
            if case in VERTIPORT:
                assert r.origin_deg == VERTIPORT[case]
        assert set(spec.speeds) == {"fixed", "free"} and set(spec.modes) == {"wind_optimal", "great_circle"}


def test_paper_routes_entry_expands_and_is_checked():
    s = spec_from_mapping({"name": "x", "wind": {"paper": "calm"},
                           "routes": [{"paper_routes": "ny"}, {"name": "mine", "origin": [40, -74],
                                                                "destination": [40.2, -74]}]})
    assert [r.name for r in s.routes] == ["ny-crosswind", "ny-headwind", "ny-tailwind", "mine"]
    assert {r.scenario for r in s.routes[:3]} == {"crosswind", "headwind", "tailwind"}
    with pytest.raises(SpecError, match=r"routes\[0\].paper_routes: 'chicago'; choose one of \['dfw'"):
        spec_from_mapping({"wind": {"paper": "ny"}, "routes": [{"paper_routes": "chicago"}]}, "v.yaml")
    with pytest.raises(SpecError, match=r"unknown keys \['seed'\]; paper_routes stands alone"):
        spec_from_mapping({"wind": {"paper": "ny"}, "routes": [{"paper_routes": "ny", "seed": 1}]}, "v.yaml")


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
