"""The one wind-window loop (profiles/windowing.py) - what it re-solves and what it keeps, for every profile.

Driven through the public seams: a profile's plan (``prepare(...).solve()``) gives the attempt, the loop gets
a ``solve`` callable that records what it was asked; the geometry is checked against the window's own
definition (route lengths across the track), computed here from the configuration.
"""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np
import pytest

from evtol_wind_planner.config import load_config
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.planner import Planner
from evtol_wind_planner.profiles import Request
from evtol_wind_planner.wind import GridWind, paper_wind

ORIGIN, DEST = (40.703869, -74.176071), (40.203523, -74.176071)     # due south, 30 nm


@pytest.fixture(scope="module")
def planner():
    return Planner(load_config())


@pytest.fixture(scope="module")
def grid():
    d = 70.0 / 111.2
    c = math.cos(math.radians(40.45))
    return GridWind.sample(paper_wind("ny"), np.linspace(40.45 - d, 40.45 + d, 57),
                           np.linspace(-74.176071 - d / c, -74.176071 + d / c, 57), name="ny-57")


def _across(attempt, fraction_of_half_width, config):
    """The attempt with its path moved east to ``fraction_of_half_width`` of the window's half width: the
    route is a meridian, so a route length across it is the route's central angle in longitude / cos(lat)."""
    lat, lon = attempt.path()
    m = Mission.from_degrees(ORIGIN, DEST)
    shift = fraction_of_half_width * config.planner.wind_window.half_width * m.central_angle_rad() \
        / math.cos(m.origin_lat)
    moved = copy.copy(attempt)
    moved.path = lambda: (lat, lon + shift)
    return moved


def _failed(attempt):
    a = copy.copy(attempt)
    a.raw = dataclasses.replace(attempt.raw, status="MAX_ITERATIONS", ipopt_status="Maximum_Iterations_Exceeded")
    return a


@pytest.mark.parametrize("profile", ["cruise", pytest.param("full", marks=pytest.mark.slow)])
def test_a_failed_solve_near_the_edge_is_re_solved_wider_and_one_far_from_it_is_not(planner, grid, profile):
    config = planner.config
    prof = planner.profiles[profile]
    plan = prof.prepare(Request(Mission.from_degrees(ORIGIN, DEST), grid, "wind_optimal", "fixed"))
    first = plan.solve()
    assert first.ok and first.window is not None
    ef = config.planner.wind_window.edge_fraction
    calls = []

    def solve(window, warm):
        calls.append((window, warm))
        return plan.solve(window, warm)

    # beyond half the edge fraction (0.4 of the half width by default) but inside the edge: a failure there
    # is re-solved in a wider window - cold (a failed solve is no starting point) - and the converged re-solve kept
    near = _failed(_across(first, 0.75 * ef, config))
    kept, report = prof.windows.fit(near, solve)
    assert len(calls) == 1 and calls[0][1] is None
    assert calls[0][0][0] > config.planner.wind_window.half_width      # wider
    assert kept.ok and report["widenings"] == 1 and report["reason"] == ""
    # well inside (0.3 of the edge fraction): the failure stands, nothing is re-solved
    calls.clear()
    far = _failed(_across(first, 0.3 * ef, config))
    kept, report = prof.windows.fit(far, solve)
    assert calls == [] and kept is far and report["widenings"] == 0


def test_a_converged_path_beyond_the_edge_is_re_solved_warm_in_a_window_that_holds_it(planner, grid):
    config = planner.config
    prof = planner.profiles["cruise"]
    plan = prof.prepare(Request(Mission.from_degrees(ORIGIN, DEST), grid, "wind_optimal", "fixed"))
    first = plan.solve()
    calls = []
    pressed = _across(first, 1.2, config)        # 1.2 half widths across: beyond the edge (0.8)
    kept, report = prof.windows.fit(pressed, lambda w, warm: calls.append((w, warm)) or plan.solve(w, warm))
    ww = config.planner.wind_window
    # the widening rule: the pressed half width grows to where the path went, with room (widen / edge)
    assert calls[0][1] is pressed
    assert calls[0][0][0] == pytest.approx(max(ww.half_width * ww.widen_factor,
                                               1.2 * ww.half_width * ww.widen_factor / ww.edge_fraction), rel=0.02)
    assert report["widenings"] == 1 and kept.ok
