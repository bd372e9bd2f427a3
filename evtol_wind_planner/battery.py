"""Battery and reserve: can this plan be flown with the energy on board and the reserve the rules ask for?

The paper gives no battery; ``config/planner.yaml`` section ``battery`` holds the assumptions: usable
capacity (kWh), initial state of charge, and a reserve policy:

* ``best_endurance_minutes`` - ``reserve_minutes`` of level flight at the best-endurance airspeed (the
  minimum of the cruise power of eq. 16 over the airspeed limits) at the cruise altitude;
* ``hover_minutes`` - ``reserve_minutes`` of hover at the cruise altitude (momentum theory, V = 0);
* ``energy_fraction`` - ``reserve_fraction`` of the usable capacity.

A plan needs energy + reserve <= the usable energy at departure (capacity x initial state of charge);
otherwise :func:`assess` reports the shortfall and the planner returns ``INSUFFICIENT_ENERGY``.
The state of charge is the fraction of the usable capacity (0-1).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import lru_cache

from scipy.optimize import minimize_scalar

from .atmosphere import density_kgpm3
from .config import BatteryConfig, Config
from .power import NUMPY, cruise_power_W, flight_power_W
from .result import PlanResult

J_PER_KWH = 3.6e6


class _Deferred:
    def __repr__(self) -> str:
        return "battery.DEFERRED"


#: ``Planner.plan(..., battery=DEFERRED)``: no battery verdict now - the caller takes it (an ensemble's, on its
#: risk measure: odds.py)
DEFERRED = _Deferred()


@dataclass(frozen=True)
class BatteryAssessment:
    used_kWh: float
    reserve_kWh: float
    available_kWh: float        # usable energy at departure
    soc_at_landing: float       # (available - used) / capacity
    shortfall_kWh: float        # used + reserve - available (> 0: insufficient)

    @property
    def sufficient(self) -> bool:
        return self.shortfall_kWh <= 0.0

    def as_dict(self) -> dict:
        return {"battery_used_kWh": float(self.used_kWh), "reserve_kWh": float(self.reserve_kWh),
                "soc_at_landing": float(self.soc_at_landing), "battery_shortfall_kWh": float(self.shortfall_kWh)}


def best_endurance(config: Config, altitude_m: float) -> tuple[float, float]:
    """(airspeed m/s, power W) of minimum level-flight power within the airspeed limits."""
    return _best_endurance(config.aircraft, config.planner.limits, float(altitude_m))


@lru_cache(maxsize=64)
def _best_endurance(ac, lim, altitude_m: float) -> tuple[float, float]:
    """:func:`best_endurance` by its inputs (frozen dataclasses): found once per aircraft, limits and height."""
    rho = density_kgpm3(altitude_m)
    res = minimize_scalar(lambda v: float(cruise_power_W(v, 0.0, rho, ac, NUMPY)[0].total_W),
                          bounds=(lim.min_airspeed_mps, lim.max_airspeed_mps), method="bounded",
                          options={"xatol": 1e-6})
    return float(res.x), float(res.fun)


def reserve_J(config: Config, battery: BatteryConfig, altitude_m: float) -> float:
    """The reserve energy (J) the policy asks for."""
    if battery.reserve_policy == "energy_fraction":
        return battery.reserve_fraction * battery.usable_capacity_kWh * J_PER_KWH
    if battery.reserve_policy == "hover_minutes":
        power_W = float(flight_power_W(0.0, 0.0, 0.0, density_kgpm3(altitude_m), config.aircraft)[0].total_W)
    else:
        power_W = best_endurance(config, altitude_m)[1]
    return power_W * 60.0 * battery.reserve_minutes


def assess(energy_J: float, config: Config, battery: BatteryConfig | None = None,
           altitude_m: float | None = None) -> BatteryAssessment:
    """Energy use, reserve and margin of a plan needing ``energy_J``."""
    b = battery or config.planner.battery
    h = config.aircraft.cruise_altitude_m if altitude_m is None else altitude_m
    used = energy_J / J_PER_KWH
    reserve = reserve_J(config, b, h) / J_PER_KWH
    available = b.usable_capacity_kWh * b.initial_soc
    return BatteryAssessment(used_kWh=used, reserve_kWh=reserve, available_kWh=available,
                             soc_at_landing=(available - used) / b.usable_capacity_kWh,
                             shortfall_kWh=used + reserve - available)


def apply(result: PlanResult, energy_J: float, config: Config, battery: BatteryConfig | None = None,
          altitude_m: float | None = None) -> PlanResult:
    """``result`` with its battery assessment in ``details["battery"]``; an OK plan whose energy + reserve
    exceeds the usable energy becomes ``INSUFFICIENT_ENERGY`` (the message names the shortfall in kWh)."""
    if not result.ok:
        return result
    a = assess(energy_J, config, battery, altitude_m)
    details = {**result.details, "battery": a}
    if a.sufficient:
        return dataclasses.replace(result, details=details)
    b = battery or config.planner.battery
    msg = (f"energy {a.used_kWh:.2f} kWh + reserve {a.reserve_kWh:.2f} kWh ({b.reserve_policy}) exceeds the usable "
           f"{a.available_kWh:.2f} kWh by {a.shortfall_kWh:.2f} kWh; plan not published")
    summary = dataclasses.replace(result.summary, solver_status="INSUFFICIENT_ENERGY") if result.summary else None
    return dataclasses.replace(result, status="INSUFFICIENT_ENERGY", message=msg, details=details, summary=summary)
