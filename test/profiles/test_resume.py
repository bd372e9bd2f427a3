"""The full mission's in-flight re-plan from a state in the climbing transition or the cruise starts warm from the active plan (resume.py):
its solution mapped onto the rest's NLP - checked against what the mapping must give by construction (the state
is the new route frame's origin, the pad its destination, the time left the active plan's) and against the cold
re-plan of the same rest."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from evtol_wind_planner.mission import Mission, StartState
from evtol_wind_planner.ocp import P
from evtol_wind_planner.profiles import Request
from evtol_wind_planner.resume import rest_start
from evtol_wind_planner.result import PHASES
from evtol_wind_planner.wind import paper_wind

KEWR, SOUTH = (40.703869, -74.176071), (40.203523, -74.176071)      # Table 5's NY route, 30 nm due south


@pytest.fixture(scope="module")
def big(config):
    return dataclasses.replace(config.planner.battery, usable_capacity_kWh=400.0)    # the mission flies


@pytest.fixture(scope="module")
def active(planner, big):
    m = Mission.from_degrees(KEWR, SOUTH)
    base = planner.plan(m, paper_wind("ny"), "wind_optimal", "fixed", profile="full", battery=big)
    assert base.ok, base.message
    return m, base


def _state_at(base, phase: str, fraction: float) -> StartState:
    tr = base.trajectory
    on = np.flatnonzero(tr.phase_index == PHASES.index(phase))
    k = int(on[int(fraction * (len(on) - 1))])
    gv = (float(tr.ground_speed_mps[k] * math.cos(tr.course_rad[k])),
          float(tr.ground_speed_mps[k] * math.sin(tr.course_rad[k])))
    return StartState(float(tr.lat_rad[k]), float(tr.lon_rad[k]), float(tr.altitude_m[k]), float(tr.t_s[k]),
                      ground_velocity_mps=gv, climb_rate_mps=float(tr.climb_rate_mps[k]))


@pytest.mark.slow
def test_the_rest_from_the_cruise_starts_warm_from_the_active_plan_and_lands_where_the_cold_one_does(
        planner, active, big):
    m, base = active
    rest = m.from_state(_state_at(base, "cruise", 1 / 3))
    ny = paper_wind("ny")
    warm = planner.plan(rest, ny, "wind_optimal", "fixed", profile="full", battery=big, warm_start=base)
    cold = planner.plan(rest, ny, "wind_optimal", "fixed", profile="full", battery=big)
    assert warm.ok and cold.ok, (warm.message, cold.message)
    assert warm.details["start"] == "warm_start (the active plan's rest)" and cold.details["start"] == "cold"
    assert warm.summary.iterations <= cold.summary.iterations / 3       # measured 8-9 against 32-33
    # the same optimum (measured 2.4e-9 apart on three NY routes; IPOPT's tol is 1e-9 of the scaled objective)
    assert warm.summary.energy_MJ == pytest.approx(cold.summary.energy_MJ, rel=3e-8)
    assert warm.details["arrival_time_s"] == pytest.approx(cold.details["arrival_time_s"], abs=0.1)
    # a state in the climbing transition: the transition is cut there (measured 10-11 iterations against 36-38,
    # 4.5e-9 apart; from the calm route's climb the warm rest was 0.06-0.09 % above a cheaper cold one)
    climb = m.from_state(_state_at(base, "transition_climb", 0.5))
    warm = planner.plan(climb, ny, "wind_optimal", "fixed", profile="full", battery=big, warm_start=base)
    cold = planner.plan(climb, ny, "wind_optimal", "fixed", profile="full", battery=big)
    assert warm.ok and warm.details["start"] == "warm_start (the active plan's rest)"
    assert warm.summary.iterations <= cold.summary.iterations / 2
    assert warm.summary.energy_MJ == pytest.approx(cold.summary.energy_MJ, rel=5e-8)
    # the active plan of another speed policy is a solution of another NLP: not mapped - cold
    r = planner.plan(climb, ny, "wind_optimal", "free", profile="full", battery=big, warm_start=base)
    assert r.ok and r.details["start"] == "cold"


def test_the_mapped_start_begins_at_the_state_and_ends_on_the_pad_with_the_time_left(planner, active):
    m, base = active
    prof = planner.profiles["full"]
    ny = paper_wind("ny")
    whole = prof.prepare(Request(m, ny, "wind_optimal", "fixed"))
    att = whole.solve()
    assert att.ok
    s = _state_at(base, "cruise", 1 / 3)
    rest_m = m.from_state(s)
    rest = prof.prepare(Request(rest_m, ny, "wind_optimal", "fixed")).nlp
    V = float(np.hypot(*s.air_velocity_mps(ny)))
    start = rest_start(whole.nlp, att.raw, rest, rest_m, V)
    assert start is not None and rest.names == PHASES[3:]
    first, last = rest.phases[0], rest.phases[-1]
    x0 = start.w[first.offset + first.tr.x_index[0]]
    x_end = start.w[last.offset + last.tr.x_index[-1]]
    # the state is the new route frame's origin; the pad at the frame's destination: (lat - lat_o) / L and
    # (lon - lon_o) cos(lat_o) / L, written here
    assert x0[:2] == pytest.approx([0.0, 0.0], abs=1e-9)
    L = rest_m.central_angle_rad()
    dest = ((rest_m.destination_lat - s.lat_rad) / L, (rest_m.destination_lon - s.lon_rad) * math.cos(s.lat_rad) / L)
    assert x_end[:2] == pytest.approx(dest, abs=1e-6)            # the landing hover's pad, to the plan's 1e-6
    # the phases' time scales add up to the time the active plan has left at the state
    K = len(rest.names)
    t_refs = start.p[len(P):len(P) + K]
    z = [start.w[ph.offset + ph.tr.z_index] for ph in rest.phases]
    left_s = base.details["arrival_time_s"] - s.time_s
    assert float(np.dot(t_refs, z)) == pytest.approx(left_s, abs=1e-6)
    # a state after the active cruise (its time past the cruise's end) is no rest of it
    late = m.from_state(dataclasses.replace(s, time_s=base.details["arrival_time_s"] - 1.0))
    assert rest_start(whole.nlp, att.raw, rest, late, V) is None
