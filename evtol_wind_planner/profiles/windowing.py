"""The gridded wind as every profile's NLP sees it: the route window, and the one loop that widens it.

A gridded field reaches the NLP as a fixed-size route-aligned window (:mod:`evtol_wind_planner.wind_window`:
one NLP whatever the grid); the re-simulation flies the grid itself. A solved path that presses on the
window's edge (beyond ``wind_window.edge_fraction`` of its half width or along-track margin) is re-solved in a
wider window - the same NLP, new parameters, warm from a converged solution - up to
``wind_window.max_widenings`` times, then it is a warning. A failed solve whose path came near the edge
(beyond half the edge fraction) is re-solved wider too: the wind held beyond a window the optimum wants to
leave stalls IPOPT (MAX_ITERATIONS in a window of 0.1 route lengths on NY's field, where 0.25 converges in
57 iterations). A re-solve that fails keeps the converged plan, with a warning.
"""

from __future__ import annotations

import dataclasses
from typing import Callable

from ..config import Config
from ..mission import Mission
from ..result import PlanResult
from ..wind import GridWind, WindField
from ..wind_window import RouteWindow, route_window
from . import Attempt

__all__ = ["WindowPolicy"]


class WindowPolicy:
    """``config.planner.wind_window`` applied: the window of a field for a mission, and its widening."""

    def __init__(self, config: Config):
        self.config = config
        self.ww = config.planner.wind_window

    def nlp_wind(self, field: WindField, mission: Mission, yardstick: PlanResult,
                 window: tuple[float, float] | None = None) -> WindField:
        """A gridded field's route window (fixed NLP structure), ``window`` its (half width, along margin)
        in route lengths (None: the configured); any other field as it is."""
        if not isinstance(field, GridWind):
            return field
        ww = self.ww
        span = (yardstick.summary.duration_s if yardstick.ok else mission.distance_m(
            self.config.aircraft.cruise_altitude_m) / self.config.aircraft.cruise_airspeed_mps) * ww.span_factor
        half_width, margin = (ww.half_width, ww.along_margin) if window is None else window
        return route_window(field, mission, span, ww.along_points, ww.cross_points, ww.min_epochs, margin,
                            half_width, ww.oversample)

    def widened(self, g, c_max: float, beyond: float) -> tuple[float, float]:
        """(half width, along margin) of a window that holds a path reaching ``c_max`` route lengths across
        the track and ``beyond`` past an end point with room to spare: what is pressed (beyond
        ``edge_fraction`` of it) grows by ``widen_factor``, or at once to where the path went."""
        ww = self.ww
        room = ww.widen_factor / ww.edge_fraction
        half_width = max(g.half_width * ww.widen_factor, c_max * room) \
            if c_max > ww.edge_fraction * g.half_width else g.half_width
        margin = max(g.along_margin * ww.widen_factor, beyond * room) \
            if beyond > ww.edge_fraction * g.along_margin else g.along_margin
        return half_width, margin

    def for_path(self, field: WindField, mission: Mission, yardstick: PlanResult, lat, lon):
        """The (half width, along margin) of a window that holds a path (rad) - a candidate's detour around
        a zone - clear of the edges; None for a field that is not gridded or a path the default holds."""
        if not isinstance(field, GridWind):
            return None
        window = self.nlp_wind(field, mission, yardstick)
        _, c_max, beyond = window.outgrown(lat, lon, self.ww.edge_fraction)
        wider = self.widened(window.geometry, c_max, beyond)
        return None if wider == (window.geometry.half_width, window.geometry.along_margin) else wider

    def fit(self, attempt: Attempt, solve: Callable[[tuple, Attempt | None], Attempt]) -> tuple[Attempt, dict | None]:
        """The widening loop (module docstring): ``solve((half width, margin), warm)`` re-solves in a wider
        window. Returns the attempt to assemble and the report for ``details["wind_window"]`` (None when the
        NLP saw no route window); a ``"warning"`` in it is the plan's warning."""
        window = attempt.window
        if not isinstance(window, RouteWindow):
            return attempt, None
        ww = self.ww
        g = window.geometry
        report = {"size": [window.n_a, window.n_c, window.n_k], "widenings": 0,
                  "half_width": g.half_width, "along_margin": g.along_margin}
        while True:
            lat, lon = attempt.path()
            why, c_max, beyond = window.outgrown(lat, lon, ww.edge_fraction)
            if (not why and not attempt.ok
                    and c_max > 0.5 * ww.edge_fraction * window.geometry.half_width):
                why = (f"failed ({attempt.raw.ipopt_status}) with the path at {c_max:.3f} of half width "
                       f"{window.geometry.half_width:.3f} route lengths")
                c_max = max(c_max, 1.0001 * ww.edge_fraction * window.geometry.half_width)
            report["reason"] = why
            if not why:
                return attempt, report
            if report["widenings"] == ww.max_widenings:
                report["warning"] = (f"the path still presses on the wind window's edge after {ww.max_widenings} "
                                     f"widenings ({why}); the wind beyond it is held in the NLP, the "
                                     f"re-simulation flew the grid")
                return attempt, report
            wider = self.widened(window.geometry, c_max, beyond)
            again = solve(wider, attempt if attempt.ok else None)
            report["widenings"] += 1
            report["half_width"], report["along_margin"] = wider
            if not again.ok and attempt.ok:
                report["warning"] = (f"the re-solve in a wider wind window failed ({again.raw.ipopt_status}; "
                                     f"{why}); the plan presses on the window's edge and the wind beyond it is "
                                     f"held in the NLP, the re-simulation flew the grid")
                return attempt, report
            again.raw.iterations += attempt.raw.iterations
            again.raw.solve_time_s += attempt.raw.solve_time_s
            attempt, window = again, again.window

    @staticmethod
    def apply_report(result: PlanResult, report: dict | None) -> PlanResult:
        """``result`` with the window report in ``details["wind_window"]`` and its warning, if any."""
        if report is None:
            return result
        result = dataclasses.replace(result, details={**result.details, "wind_window": report})
        return result.with_warning(report["warning"]) if report.get("warning") else result
