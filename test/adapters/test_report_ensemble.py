"""An ensemble plan's report and markers (issue 21): ~/plan_report carries every key of the plan's odds (an
infinite value where a member that cannot fly decides, as "inf"), the robust candidates as JSON; the markers
draw the members' mean.

Truth: the plan's own details (report_values), and the member mean computed here."""

import json
import math

import numpy as np
import pytest

from evtol_wind_planner.ensemble import EnsembleWind
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.odds import ENSEMBLE_KEYS, report_values
from evtol_wind_planner.wind import GridWind
from msg_adapters.markers import plan_markers
from msg_adapters.report import REPORT_KEYS, result_to_status, status_values

LAT, LON = np.linspace(39.8, 40.7, 6), np.linspace(-74.3, -73.7, 5)


def _members(north, east):
    s = (LAT.size, LON.size)
    return EnsembleWind(tuple(GridWind(LAT, LON, np.full(s, n), np.full(s, e)) for n, e in zip(north, east)),
                        tuple(range(len(north))))


@pytest.fixture(scope="module")
def planned(planner):
    m = Mission.from_degrees((40.0, -74.0), (40.5, -74.0))
    ens = _members((0.0, 4.0, -4.0, 0.0), (0.0, 0.0, 0.0, 60.0))   # member 3: a crosswind above the airspeed
    return ens, planner.plan(m, ens, "great_circle", "fixed", ensemble={"plan": "robust"})


def test_the_report_carries_the_odds(planned):
    _, r = planned
    assert r.ok, r.message
    v = status_values(result_to_status(r, "p"))
    assert set(ENSEMBLE_KEYS) | {"ensemble_candidates"} <= set(REPORT_KEYS)
    want = report_values(r)
    for k in ENSEMBLE_KEYS:
        w = want[k]
        if isinstance(w, str):
            assert v[k] == w, k
        elif math.isinf(w):
            assert math.isinf(v[k]) and (v[k] > 0) == (w > 0), k     # "inf" / "-inf"
        else:
            assert v[k] == pytest.approx(w, rel=1e-15), k
    assert v["ensemble_members_failed"] == 1 and math.isinf(v["energy_max_MJ"])
    table = json.loads(v["ensemble_candidates"])
    assert [c["candidate"] for c in table] == ["mean", "member 0", "member 1", "member 2", "member 3"]
    assert all(c["members_failed"] == 1 and c["energy_max_MJ"] is None for c in table[:4])
    # member 3's own plan: its 60 m/s crosswind is above the airspeed, no plan (and no odds) at all
    assert table[4]["status"] == "WIND_INFEASIBLE" and table[4]["members_failed"] is None


def test_a_single_field_plan_leaves_the_keys_empty(planner):
    from evtol_wind_planner.wind import calm
    r = planner.plan(Mission.from_degrees((40.0, -74.0), (40.5, -74.0)), calm(), "great_circle", "fixed")
    status = result_to_status(r, "p")
    assert all(kv.value == "" for kv in status.values if kv.key in ENSEMBLE_KEYS + ("ensemble_candidates",))


def test_the_markers_draw_the_member_mean(planned):
    ens, r = planned
    arrows = [m for m in plan_markers(r, ens, (0.6981317, -1.2915436, 487.68), 487.68).markers if m.ns == "wind"]
    assert len(arrows) == LAT.size * LON.size
    # the mean wind is (0, 15) m/s: every arrow points east, all of the same length
    d = np.array([[a.points[1].x - a.points[0].x, a.points[1].y - a.points[0].y] for a in arrows])
    assert np.all(d[:, 0] > 0) and np.max(np.abs(d[:, 1])) < 0.02 * np.min(d[:, 0])
