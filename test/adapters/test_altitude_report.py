"""The report's ``altitude_candidates`` (profile: full, altitude: optimal; issue 20 item 5)."""

import json
import math

from evtol_wind_planner.result import PlanResult
from msg_adapters.report import ALTITUDE_KEY, REPORT_KEYS, result_to_status, status_values


def test_report_carries_every_altitude_tried_as_json():
    cands = [{"altitude_m": 304.8, "band_m": [304.8, 304.8], "status": "OK", "energy_MJ": 260.99, "iterations": 76,
              "start": "cold"},
             {"altitude_m": 914.4, "band_m": [914.4, 914.4], "status": "MAX_ITERATIONS", "energy_MJ": math.nan,
              "iterations": 500, "start": "warm from the 791.9 m candidate, failed; cold"}]
    r = PlanResult.failure("MAX_ITERATIONS", "x", "wind_optimal", "fixed", "grid", "7", altitude_candidates=cands)
    v = status_values(result_to_status(r, "wind_optimal_planner"))
    assert ALTITUDE_KEY in REPORT_KEYS and ALTITUDE_KEY == "altitude_candidates"
    assert json.loads(v["altitude_candidates"]) == [cands[0], {**cands[1], "energy_MJ": None}]   # NaN: null
    # no candidates (altitude fixed, the cruise profile): an empty value, as every absent key
    assert status_values(result_to_status(PlanResult.failure("INVALID_MISSION", "x", "wind_optimal", "fixed", "calm"),
                                          "p"))["altitude_candidates"] == ""
