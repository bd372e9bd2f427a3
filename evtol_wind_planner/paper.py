"""The paper's case studies as data: routes (degrees, as printed), wind models and published results.

This is the one source of the paper's routes: the shipped study specs (``config/studies/*.yaml``) name them
(``routes: [{paper_routes: ny}]``, see :mod:`evtol_wind_planner.studies.spec`) instead of copying them.

Known slips in the source, kept as printed here and discussed in the README:
* Table 6's end points (41.3661, -74.176071) -> (40.2, -74.176071) are 70.0 nm apart, not the 50 nm the
  text and caption state.
* Table 7's route (32.901767, -97.193954) -> (32.897850, -96.204208) is 49.9 nm, not the 30 nm of the text.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PaperRoute:
    case: str                     # dfw | ny | ny-headwind-50nm | dfw-simulated
    scenario: str                 # crosswind | headwind | tailwind | ...
    origin_deg: tuple[float, float]
    destination_deg: tuple[float, float]
    wind: str                     # the wind model's name (evtol_wind_planner.wind.paper_wind)
    # published results where the paper prints them: (energy MJ, duration s)
    wind_optimal: tuple[float, float] | None = None
    great_circle: tuple[float, float] | None = None
    name: str = ""                # the route's name in study results (default: "<case>-<scenario>")

    def __post_init__(self):
        if not self.name:
            object.__setattr__(self, "name", f"{self.case}-{self.scenario}")


KKEG = (32.901767, -97.193954)
KEWR = (40.703869, -74.176071)

ROUTES = (
    # Table 3, DFW, uniform wind eqs. 24-25 (results only as bar charts, Fig. 4)
    PaperRoute("dfw", "crosswind", KKEG, (33.170832, -96.692252), "dfw"),
    PaperRoute("dfw", "headwind", KKEG, (33.323242, -97.515717), "dfw"),
    PaperRoute("dfw", "tailwind", KKEG, (32.479399, -96.875310), "dfw"),
    # Table 5, New York, linear fit eqs. 26-27 (Fig. 7)
    PaperRoute("ny", "crosswind", KEWR, (40.701997, -73.518651), "ny"),
    PaperRoute("ny", "headwind", KEWR, (40.203523, -74.176071), "ny"),
    PaperRoute("ny", "tailwind", KEWR, (41.204171, -74.176071), "ny"),
    # Table 6, the headwind route "extended to 50 nm" (end points as printed: 70 nm)
    PaperRoute("ny-headwind-50nm", "headwind", (41.3661, -74.176071), (40.2, -74.176071), "ny",
               wind_optimal=(629.88, 4037.71), great_circle=(646.45, 4143.9), name="ny-headwind-ext"),
    # Table 7, simulated wind with varying direction, eqs. 28-29
    PaperRoute("dfw-simulated", "varying", KKEG, (32.897850, -96.204208), "dfw-simulated",
               wind_optimal=(220.54, 1413.76), great_circle=(223.12, 1430.02), name="dfw-simulated"),
)
CASES = tuple(dict.fromkeys(r.case for r in ROUTES))   # dfw, ny, ny-headwind-50nm, dfw-simulated


def routes(case: str | None = None) -> tuple[PaperRoute, ...]:
    return tuple(r for r in ROUTES if case is None or r.case == case)
