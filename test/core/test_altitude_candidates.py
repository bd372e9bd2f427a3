"""altitude: optimal reports every altitude it tried, and warns in a field of one level (issue 20 items 3, 5)."""

import numpy as np
import pytest

from evtol_wind_planner.mission import Mission
from evtol_wind_planner.wind import GridWind

KEWR = (40.703869, -74.176071)
SOUTH = (40.203523, -74.176071)      # 30 nm due south


def test_a_field_of_one_level_warns_and_names_it(planner, config):
    # a forecast read at one height: a uniform 8 m/s headwind on a grid, no levels
    lat, lon = np.linspace(39.9, 41.0, 12), np.linspace(-74.6, -73.7, 10)
    grid = GridWind(lat, lon, np.full((12, 10), 8.0), np.zeros((12, 10)), name="one-level grid")
    m = Mission.from_degrees(KEWR, SOUTH)
    r = planner.plan(m, grid, "wind_optimal", "fixed", profile="full", altitude="optimal")
    assert r.summary is not None and r.details["raw"].status == "OK", r.message
    (w,) = [w for w in r.warnings if "altitude: optimal" in w]
    assert "one-level grid" in w and "one level" in w and "density alone" in w
    assert "WARN altitude: optimal" in r.message
    # one candidate: the band, the altitude a variable of the NLP; its energy is the plan's
    fm = config.planner.full_mission
    (c,) = r.details["altitude_candidates"]
    assert c["band_m"] == [fm.min_cruise_altitude_m, fm.max_cruise_altitude_m] and c["status"] == "OK"
    assert c["altitude_m"] == r.details["mission_summary"]["cruise_altitude_m"]
    assert c["energy_MJ"] == pytest.approx(r.summary.energy_MJ, rel=1e-12)
    # altitude fixed: nothing chosen, nothing to warn about
    f = planner.plan(m, grid, "wind_optimal", "fixed", profile="full", altitude="fixed")
    assert "altitude_candidates" not in f.details and not [w for w in f.warnings if "altitude" in w]
