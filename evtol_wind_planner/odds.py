"""The odds of a plan in an ensemble forecast: the energy distribution over the members and the battery's verdict
on a risk measure (issue 21).

A plan is made in ONE field - the ensemble's nominal (``ensemble.nominal``: the member mean, the control or a
member) - and then flown in every member holding its path and airspeed schedule (:mod:`.reflight`): per member
the energy, the flight time and the state of charge at landing. ``ensemble.plan: robust`` plans in the mean
and in every member instead, flies every candidate in every member and keeps the one of lowest risk.

Statistics over N members (a member that cannot fly the track counts as +inf energy and time: the plan has no
answer for that weather), with confidence alpha = 0.95 and the members equally likely:

* ``energy_p95_MJ`` - the value at risk VaR_0.95: the ``ceil(0.95 N)``-th smallest energy, the least energy
  that at least 95 % of the members need no more than (numpy's ``inverted_cdf`` quantile; N = 5: the largest,
  N = 20: the 19th, N = 31: the 30th);
* ``energy_cvar95_MJ`` - the conditional value at risk, the mean of the worst 5 % in Rockafellar and
  Uryasev's discrete form (J. Banking & Finance 26, 2002, eq. 8 with weights 1/N):
  CVaR = min_c [c + sum_i max(E_i - c, 0) / (N (1 - alpha))], attained at c = VaR, so
  CVaR = VaR + sum_i max(E_i - VaR, 0) / (N (1 - alpha)). For N = 31 the tail of mass 0.05 is the worst
  member (1/31) and 0.55/31 of the second worst: (E_(31) + 0.55 E_(30)) / 1.55; for N <= 20, the worst member;
* ``energy_mean_MJ``, ``energy_max_MJ``, ``duration_p95_s`` (the VaR_0.95 of the flight times);
* ``soc_at_landing_p05`` - the state of charge at landing that at least 95 % of the members reach or exceed:
  the state of charge of the VaR_0.95 energy (the battery is linear in energy);
* ``reserve_held_members`` - the members that land with the reserve (used + reserve <= usable).

The battery is the one the plan is checked against (the one given, else planner.yaml's ``battery``). The
verdict - a status - applies where the plan is battery-checked (``profile: full``, or a battery given) and is
taken on ``ensemble.risk``: ``mean`` (the mean energy), ``p95`` (VaR_0.95, the default) or ``worst`` (the
largest): INSUFFICIENT_ENERGY when that energy + the reserve exceeds the usable energy, naming how many members
fail the reserve and by how much; WIND_INFEASIBLE when it is infinite because more members cannot fly the track
than the risk measure tolerates (``p95``: N - ceil(0.95 N) of them; ``mean`` and ``worst``: none).
"""

from __future__ import annotations

import dataclasses
import math
import time
import weakref
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from . import battery as battery_mod
from .battery import J_PER_KWH
from .config import BatteryConfig, Config, EnsembleConfig
from .ensemble import EnsembleWind
from .reflight import Flights, Track, fly
from .result import PlanResult

__all__ = ["CONFIDENCE", "RISKS", "ENSEMBLE_PLANS", "ENSEMBLE_KEYS", "CANDIDATE_KEYS", "value_at_risk", "cvar", "Odds", "odds_of",
           "settings", "plan_ensemble", "report_values"]

CONFIDENCE = 0.95           # the 95 of the key names: p95, cvar95, p05
_CHOICES = {f.name: f.metadata.get("choices") for f in dataclasses.fields(EnsembleConfig)}
RISKS = _CHOICES["risk"]              # mean | p95 | worst (config.EnsembleConfig: the one list)
ENSEMBLE_PLANS = _CHOICES["plan"]     # nominal | robust
#: the keys of an ensemble plan's report (CLI --json, ~/plan_report), in this order
ENSEMBLE_KEYS = ("ensemble_members", "ensemble_members_failed", "energy_mean_MJ", "energy_p95_MJ", "energy_max_MJ",
                 "energy_cvar95_MJ", "duration_p95_s", "soc_at_landing_p05", "reserve_held_members",
                 "ensemble_nominal", "ensemble_risk", "energy_risk_MJ", "ensemble_plan", "reflight_energy_rel")
#: the columns of the robust plan's candidate table (``ensemble_candidates``)
CANDIDATE_KEYS = ("candidate", "status", "energy_mean_MJ", "energy_p95_MJ", "energy_max_MJ", "members_failed")


def _rank(alpha: float, n: int) -> int:
    """ceil(alpha n) (1-based), robust to the rounding of alpha n (0.95 * 20 = 19 exactly)."""
    return max(1, math.ceil(alpha * n - 1e-9))


def value_at_risk(x, alpha: float = CONFIDENCE) -> float:
    """VaR_alpha of equally likely outcomes ``x`` (+inf allowed): the ceil(alpha N)-th smallest."""
    x = np.sort(np.asarray(x, float))
    return float(x[_rank(alpha, x.size) - 1])


def cvar(x, alpha: float = CONFIDENCE) -> float:
    """CVaR_alpha, Rockafellar-Uryasev: VaR + sum max(x - VaR, 0) / (N (1 - alpha)) (module docstring)."""
    x = np.asarray(x, float)
    var = value_at_risk(x, alpha)
    if not math.isfinite(var):
        return var
    return float(var + np.sum(np.maximum(x - var, 0.0)) / (x.size * (1.0 - alpha)))


def settings(config: Config, choices: EnsembleConfig | Mapping | None) -> EnsembleConfig:
    """planner.yaml's ``ensemble`` section with ``choices`` (nominal, risk, plan; None values kept) applied."""
    base = config.planner.ensemble
    if choices is None:
        return base
    if isinstance(choices, EnsembleConfig):
        return choices
    return base.with_choices(**dict(choices))


@dataclass(frozen=True)
class Odds:
    """One plan flown in every member: energies and times (+inf: cannot fly the track), states of charge at
    landing (-inf likewise), the battery they are counted against and why members failed."""

    numbers: tuple
    energy_J: np.ndarray
    duration_s: np.ndarray
    soc_at_landing: np.ndarray
    reserve_J: float
    available_J: float
    capacity_J: float
    flights: Flights
    reflight_energy_rel: float = float("nan")   # the plan flown in the field it was made in, vs its energy
    reference: Flights | None = None            # that flight (one member: the field planned in)

    @property
    def members(self) -> int:
        return int(self.energy_J.size)

    @property
    def failures(self) -> list[tuple[int, int, str]]:
        """(index, member number, reason) of every member that cannot fly the track."""
        return [(i, self.numbers[i], f) for i, f in enumerate(self.flights.failure) if f]

    @property
    def held(self) -> np.ndarray:
        """Members that land with the reserve."""
        return np.isfinite(self.energy_J) & (self.energy_J + self.reserve_J <= self.available_J)

    def risk_J(self, risk: str) -> float:
        if risk == "mean":
            return float(np.mean(self.energy_J))
        if risk == "p95":
            return value_at_risk(self.energy_J)
        if risk == "worst":
            return float(np.max(self.energy_J))
        raise ValueError(f"ensemble.risk: {risk!r} unknown; one of {list(RISKS)}")

    def soc_p05(self) -> float:
        s = np.sort(self.soc_at_landing)
        return float(s[self.members - _rank(CONFIDENCE, self.members)])

    def values(self) -> dict:
        """The distribution's report keys (MJ, s, fractions); +inf / -inf where failed members decide."""
        E = self.energy_J / 1e6
        return {"ensemble_members": self.members, "ensemble_members_failed": len(self.failures),
                "energy_mean_MJ": float(np.mean(E)), "energy_p95_MJ": value_at_risk(E),
                "energy_max_MJ": float(np.max(E)), "energy_cvar95_MJ": cvar(E),
                "duration_p95_s": value_at_risk(self.duration_s), "soc_at_landing_p05": self.soc_p05(),
                "reserve_held_members": int(np.sum(self.held)), "reflight_energy_rel": self.reflight_energy_rel}


def odds_of(result: PlanResult, ens: EnsembleWind, config: Config, battery: BatteryConfig | None = None,
            planned_in=None) -> Odds:
    """Fly ``result``'s path in every member of ``ens`` (:func:`.reflight.fly`); ``battery`` (None: planner.yaml's)
    gives the states of charge and the reserve. ``planned_in``: the field the plan was made in (a GridWind on the
    members' grid), flown too for ``reflight_energy_rel``."""
    b = battery or config.planner.battery
    ms = result.details.get("mission_summary") or {}
    h = ms.get("cruise_altitude_m", config.aircraft.cruise_altitude_m)
    track = Track.from_plan(result, config)
    # the field planned in is flown with the members: it is the mean (one more flight), a member (its own
    # flight), or else flown alone
    mean = planned_in is not None and planned_in is ens.mean()
    f = fly(track, ens, config, with_mean=mean)
    ref = None
    if mean:
        ref, f = _row(f, -1), _rows(f, slice(0, -1))
    elif planned_in is not None:
        i = next((i for i, m in enumerate(ens.members) if m is planned_in), None)
        ref = _row(f, i) if i is not None else fly(track, _alone(planned_in), config)
    rel = float(ref.energy_J[0] / track.planned_energy_J - 1.0) if ref is not None else float("nan")
    capacity = b.usable_capacity_kWh * J_PER_KWH
    available = capacity * b.initial_soc
    E = f.energy_J
    return Odds(ens.numbers, E, f.duration_s, np.where(np.isfinite(E), (available - E) / capacity, -np.inf),
                battery_mod.reserve_J(config, b, h), available, capacity, f, rel, ref)


def _rows(f: Flights, sel) -> Flights:
    return Flights(f.track, f.t_s[sel], f.air_mps[:, sel], f.power_W[sel], f.energy_cum_J[sel], f.s_m,
                   tuple(np.asarray(f.failure, dtype=object)[sel].tolist()))


def _row(f: Flights, i: int) -> Flights:
    """Flight ``i`` alone (a Flights of one)."""
    return _rows(f, slice(i, i + 1) if i != -1 else slice(-1, None))


_ALONE: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _alone(field) -> EnsembleWind:
    """``field`` as an ensemble of one, kept per field (its spline coefficients are cached with it)."""
    got = _ALONE.get(field)
    if got is None:
        got = _ALONE[field] = EnsembleWind((field,), (0,), name=field.name)
    return got


def _kWh(J: float) -> str:
    return f"{J / J_PER_KWH:.2f} kWh"


def _risk_label(o: Odds, risk: str) -> str:
    if risk == "mean":
        return f"the mean over {o.members} members"
    if risk == "p95":
        return f"the 95 % value at risk over {o.members} members"
    i = int(np.argmax(o.energy_J))
    return f"member {o.numbers[i]}, the worst of {o.members}"


def _failure_text(o: Odds, most: int = 3) -> str:
    fs = o.failures
    text = "; ".join(f"member {n}: {why}" for _, n, why in fs[:most])
    return text + (f"; and {len(fs) - most} more" if len(fs) > most else "")


def verdict(result: PlanResult, o: Odds, s: EnsembleConfig, battery: BatteryConfig | None, config: Config,
            checked: bool) -> PlanResult:
    """``result`` (an OK-class plan) with its odds, and - ``checked`` - the battery's verdict on ``s.risk``
    (module docstring); members that fail are named in a warning whatever the verdict."""
    b = battery or config.planner.battery
    risk_J = o.risk_J(s.risk)
    values = {**o.values(), "energy_risk_MJ": risk_J / 1e6, "ensemble_risk": s.risk}
    details = {**result.details, "ensemble": {**result.details.get("ensemble", {}), **values}, "ensemble_odds": o}
    ms = details.get("mission_summary")
    if ms is not None and result.summary is not None:   # the plan as planned, in its own field (profile: full)
        planned = battery_mod.assess(result.summary.energy_MJ * 1e6, config, b, ms.get("cruise_altitude_m"))
        details["mission_summary"] = {**ms, **planned.as_dict()}
    result = dataclasses.replace(result, details=details)
    n_fail, N = len(o.failures), o.members
    status = None
    if checked and not math.isfinite(risk_J):
        allowed = N - _rank(CONFIDENCE, N) if s.risk == "p95" else 0
        status, msg = "WIND_INFEASIBLE", (
            f"ensemble.risk {s.risk}: the track cannot be flown in {n_fail} of {N} members ({s.risk} tolerates "
            f"{allowed}): {_failure_text(o)}; plan not published")
    elif checked:
        a = battery_mod.assess(risk_J, config, b, details.get("mission_summary", {}).get("cruise_altitude_m"))
        result = dataclasses.replace(result, details={**result.details, "battery": a})
        if not a.sufficient:
            short = o.energy_J + o.reserve_J - o.available_J
            bad = np.flatnonzero(~o.held & np.isfinite(o.energy_J))
            worst = int(np.argmax(np.where(np.isfinite(short), short, -np.inf)))
            lo, hi = (_kWh(short[bad].min()), _kWh(short[bad].max())) if bad.size else ("", "")
            spread = (f"short by {lo if lo == hi else lo + ' .. ' + hi}, the most member {o.numbers[worst]}"
                      if bad.size else "")
            status, msg = "INSUFFICIENT_ENERGY", (
                f"ensemble.risk {s.risk}: energy {_kWh(risk_J)} ({_risk_label(o, s.risk)}) + reserve "
                f"{_kWh(o.reserve_J)} ({b.reserve_policy}) exceeds the usable {_kWh(o.available_J)} by "
                f"{_kWh(a.shortfall_kWh * J_PER_KWH)}; {N - int(np.sum(o.held))} of {N} members fail the reserve"
                + (f" ({spread})" if spread else "") + (f", {n_fail} cannot fly the track" if n_fail else "")
                + "; plan not published")
    if status is not None:
        summary = dataclasses.replace(result.summary, solver_status=status) if result.summary else None
        return dataclasses.replace(result, status=status, message=msg, summary=summary)
    if n_fail:
        result = result.with_warning(f"the track cannot be flown in {n_fail} of {N} ensemble members: "
                                     f"{_failure_text(o)}")
    lost = N - int(np.sum(o.held)) - n_fail
    if lost > 0:
        short = (o.energy_J + o.reserve_J - o.available_J)[np.isfinite(o.energy_J) & ~o.held]
        result = result.with_warning(f"{lost} of {N} ensemble members land below the reserve (short by up to "
                                     f"{_kWh(float(short.max()))}; ensemble.risk {s.risk})")
    return result


def report_values(result: PlanResult) -> dict:
    """The ensemble keys of a result (:data:`ENSEMBLE_KEYS`; absent: not an ensemble plan) and, for a robust
    plan, ``ensemble_candidates``: a list of :data:`CANDIDATE_KEYS` dicts."""
    e = result.details.get("ensemble")
    if not e:
        return {}
    out = {k: e.get(k) for k in ENSEMBLE_KEYS}
    if "ensemble_candidates" in result.details:
        out["ensemble_candidates"] = [dict(c) for c in result.details["ensemble_candidates"]]
    return out


def plan_ensemble(planner, ens: EnsembleWind, request: dict) -> PlanResult:
    """An ensemble plan (module docstring) of ``request`` - the keyword arguments of ``planner.plan`` but the
    wind; ``request["ensemble"]`` the choices (nominal, risk, plan) over planner.yaml's - each candidate planned
    by ``planner.plan`` in one field with the battery's verdict deferred. ``ensemble.plan: nominal`` plans in
    ``ensemble.nominal``; ``robust`` in the mean and in every member (each member warm-started from the mean's
    plan), flies every candidate in every member and keeps the one of lowest risk (ties: fewer members that
    cannot fly, then the lower mean energy of those that can); its table is ``details["ensemble_candidates"]``
    (:data:`CANDIDATE_KEYS`). The verdict applies where the request is battery-checked (a battery given, or a
    profile checked by default)."""
    started = time.perf_counter()
    config, battery = planner.config, request.get("battery")
    prof = planner.profiles.get(request.get("profile"))
    checked = battery is not None or bool(getattr(prof, "battery_by_default", False))
    asked = {k: v for k, v in request.items() if k not in ("ensemble", "battery")}

    def plan(field, **kw) -> PlanResult:
        return planner.plan(**{**asked, "wind": field, "battery": battery_mod.DEFERRED, **kw})
    s = settings(config, request.get("ensemble"))     # a bad choice: ConfigError naming it
    which = s.nominal_choice()
    try:
        nominal = ens.nominal(which)
    except ValueError as e:       # a member index beyond this ensemble's members (WindError): a failure named
        m = request["mission"]
        return PlanResult.failure("INVALID_MISSION", str(e), request.get("mode", "wind_optimal"),
                                  request.get("speed", "fixed"), ens.describe(), m.request_id)
    label = {"mean": "mean", "control": f"control (member {ens.numbers[ens.control_index or 0]})"}.get(
        which, f"member {ens.numbers[which] if isinstance(which, int) else which} (index {which})")
    base = {"ensemble_plan": s.plan, "ensemble_risk": s.risk}
    if s.plan == "nominal":
        result = _noted(plan(nominal), label, base)
        if not _flyable(result):
            return result
        t = time.perf_counter()
        o = odds_of(result, ens, config, battery, planned_in=nominal)
        result = verdict(result, o, s, battery, config, checked)
        return _timed(result, started, time.perf_counter() - t)
    # robust: the mean first, then every member warm-started from the mean's plan
    candidates = [("mean", ens.mean())] + [(f"member {n}", m) for n, m in zip(ens.numbers, ens.members)]
    table, best, best_key, eval_s, first = [], None, None, 0.0, None
    for name, field in candidates:
        r = plan(field) if first is None else plan(field, warm_start=first)
        if first is None:
            first = r
        row = {"candidate": name, "status": r.status, "energy_mean_MJ": None, "energy_p95_MJ": None,
               "energy_max_MJ": None, "members_failed": None}
        if _flyable(r):
            t = time.perf_counter()
            o = odds_of(r, ens, config, battery, planned_in=field)
            eval_s += time.perf_counter() - t
            v = o.values()
            row.update({k: _finite(v[k]) for k in ("energy_mean_MJ", "energy_p95_MJ", "energy_max_MJ")},
                       members_failed=v["ensemble_members_failed"])
            flown = o.energy_J[np.isfinite(o.energy_J)]
            key = (o.risk_J(s.risk), len(o.failures), float(np.mean(flown)) if flown.size else math.inf)
            if best_key is None or _better(key, best_key):
                best, best_key = (r, o, name), key
        table.append(row)
    if best is None:      # no candidate can be flown: the mean's plan as it came, with the table
        r = _noted(first, "mean", base)
        return dataclasses.replace(r, details={**r.details, "ensemble_candidates": table})
    r, o, name = best
    r = _noted(r, name, base)
    r = dataclasses.replace(r, details={**r.details, "ensemble_candidates": table})
    return _timed(verdict(r, o, s, battery, config, checked), started, eval_s)


_TIE_REL = 1e-9     # risks closer than this (relative) are equal: the candidates' rounding, not their merit


def _better(a: tuple, b: tuple) -> bool:
    """Whether ranking key ``a`` (risk J, members that cannot fly, mean J of the others) beats ``b``: a lower
    risk, or an equal one (within _TIE_REL) and fewer failures, or those equal and a lower mean; an exact tie
    keeps the earlier candidate (the mean first)."""
    for x, y in ((a[0], b[0]), (a[1], b[1]), (a[2], b[2])):
        if math.isfinite(x) and math.isfinite(y) and abs(x - y) <= _TIE_REL * max(abs(x), abs(y)):
            continue
        if x != y:
            return x < y
    return False


def _finite(v):
    return float(v) if v is not None and math.isfinite(v) else None


def _flyable(r: PlanResult) -> bool:
    """A plan whose path can be flown in the members: an OK-class plan with a trajectory."""
    return r.ok and r.trajectory is not None


def _noted(result: PlanResult, label: str, base: dict) -> PlanResult:
    return dataclasses.replace(result, details={**result.details,
                                                "ensemble": {"ensemble_nominal": label, **base}})


def _timed(result: PlanResult, started_s: float, eval_s: float) -> PlanResult:
    """plan_time_ms: the whole ensemble plan; ensemble_eval_ms: flying the plan(s) in the members."""
    return dataclasses.replace(result, details={**result.details, "ensemble_eval_ms": eval_s * 1e3,
                                                "plan_time_ms": (time.perf_counter() - started_s) * 1e3})
