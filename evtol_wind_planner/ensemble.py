"""An ensemble forecast: several member wind fields on one grid (issue 21).

:class:`EnsembleWind` holds the members of an ensemble forecast (ECMWF ENS, NCEP GEFS, ...) as
:class:`~evtol_wind_planner.wind.GridWind` fields that share one latitude/longitude grid, one set of epochs
and one set of altitude levels, with the centre's member numbers (GRIB ``perturbationNumber`` / ``number``,
a NetCDF ``member`` / ``realization`` / ``number`` coordinate; the control forecast is number 0).

An ensemble is not a wind a plan is flown in: :meth:`EnsembleWind.nominal` picks the field to plan in
(the member mean, the control, or one member), and every member stays available to evaluate the plan
in. Units are those of :mod:`evtol_wind_planner.wind` (m/s toward north/east, degrees, UNIX s, m MSL).
"""

from __future__ import annotations

import numbers as _numbers
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .wind import GridWind, WindError

__all__ = ["EnsembleWind", "NOMINAL_CHOICES"]

#: what :meth:`EnsembleWind.nominal` takes besides a member index
NOMINAL_CHOICES = ("mean", "control")

_AXIS_TOL_DEG = 1e-9


def _axis_text(a: np.ndarray | None, unit: str) -> str:
    if a is None:
        return "none"
    a = np.asarray(a, float)
    return f"{a.size} values {a[0]:.10g}..{a[-1]:.10g} {unit}" if a.size > 1 else f"{a[0]:.10g} {unit}"


@dataclass(frozen=True, eq=False)
class EnsembleWind:
    """Member wind fields sharing one grid, epochs and levels.

    ``members``: the fields (GridWind, any epochs and levels, the same for every member); ``numbers``: the
    centre's member number of each (distinct integers >= 0; 0 = the control); ``control_index``: the index
    of member number 0, or None when the ensemble has no control. Raises :class:`WindError` naming the member
    and what differs when the members do not share latitudes, longitudes, epochs or levels."""

    members: tuple
    numbers: tuple
    name: str = "ensemble"
    control_index: int | None = field(init=False, default=None)

    def __post_init__(self):
        members, numbers = tuple(self.members), tuple(self.numbers)
        if not members:
            raise WindError(f"{self.name}: an ensemble needs at least one member, got none")
        if len(numbers) != len(members):
            raise WindError(f"{self.name}: {len(numbers)} member numbers for {len(members)} members")
        clean = []
        for i, n in enumerate(numbers):
            if isinstance(n, bool) or not isinstance(n, _numbers.Integral) or int(n) < 0:
                raise WindError(f"{self.name}: member number {n!r} (index {i}) is not an integer >= 0")
            clean.append(int(n))
        if len(set(clean)) != len(clean):
            dup = next(n for n in clean if clean.count(n) > 1)
            raise WindError(f"{self.name}: member number {dup} given twice (numbers {clean})")
        for i, m in enumerate(members):
            if not isinstance(m, GridWind):
                raise WindError(f"{self.name}: member {clean[i]} (index {i}) is a {type(m).__name__}, "
                                f"expected a GridWind")
        ref, n0 = members[0], clean[0]
        for i, m in enumerate(members[1:], start=1):
            who = f"{self.name}: member {clean[i]} (index {i})"
            for what, a, b, unit in (("latitudes", m.lat_deg, ref.lat_deg, "deg"),
                                     ("longitudes", m.lon_deg, ref.lon_deg, "deg")):
                if a.size != b.size or np.max(np.abs(a - b)) > _AXIS_TOL_DEG:
                    raise WindError(f"{who}: {what} {_axis_text(a, unit)} differ from member {n0}'s "
                                    f"{_axis_text(b, unit)}")
            ea, eb = m.epochs_s, ref.epochs_s
            if (ea is None) != (eb is None) or (ea is not None and (ea.size != eb.size
                                                                     or np.max(np.abs(ea - eb)) > 1e-3)):
                raise WindError(f"{who}: epochs {_axis_text(ea, 's')} differ from member {n0}'s "
                                f"{_axis_text(eb, 's')}")
            la, lb = m.levels_m, ref.levels_m
            if (la is None) != (lb is None) or (la is not None and (la.size != lb.size
                                                                     or np.max(np.abs(la - lb)) > 1e-6)):
                raise WindError(f"{who}: levels {_axis_text(la, 'm MSL')} differ from member {n0}'s "
                                f"{_axis_text(lb, 'm MSL')}")
        object.__setattr__(self, "members", members)
        object.__setattr__(self, "numbers", tuple(clean))
        object.__setattr__(self, "control_index", clean.index(0) if 0 in clean else None)

    def __len__(self) -> int:
        return len(self.members)

    # -- the shared grid ----------------------------------------------------------------------------
    @property
    def lat_deg(self) -> np.ndarray:
        return self.members[0].lat_deg

    @property
    def lon_deg(self) -> np.ndarray:
        return self.members[0].lon_deg

    @property
    def levels_m(self) -> np.ndarray | None:
        """The members' altitude levels (m MSL, ascending), or None for single-level members."""
        return self.members[0].levels_m

    @property
    def epochs_s(self) -> np.ndarray | None:
        """The members' epochs (UNIX s), or None."""
        return self.members[0].epochs_s

    @property
    def times_s(self) -> np.ndarray | None:
        return self.members[0].times_s

    @property
    def valid_time_s(self) -> float | None:
        return self.members[0].valid_time_s

    # -- members ------------------------------------------------------------------------------------
    def member(self, i: int) -> GridWind:
        """The member at index ``i`` (0 .. len - 1; not its member number: see ``numbers``)."""
        if isinstance(i, bool) or not isinstance(i, _numbers.Integral) or not 0 <= int(i) < len(self):
            raise WindError(f"{self.name}: member index {i!r} out of range: {len(self)} members, indices "
                            f"0..{len(self) - 1} (member numbers {self._numbers_text()})")
        return self.members[int(i)]

    def control(self) -> GridWind:
        """The control forecast (member number 0)."""
        if self.control_index is None:
            raise WindError(f"{self.name}: no control forecast (member number 0) among member numbers "
                            f"{self._numbers_text()}")
        return self.members[self.control_index]

    def mean(self) -> GridWind:
        """The member mean of both components, on the members' grid, epochs and levels."""
        return self._mean

    @cached_property
    def _mean(self) -> GridWind:
        ref = self.members[0]
        wn = np.mean([m.wind_north_mps for m in self.members], axis=0)
        we = np.mean([m.wind_east_mps for m in self.members], axis=0)
        return GridWind(ref.lat_deg, ref.lon_deg, wn if wn.shape[0] > 1 else wn[0], we if we.shape[0] > 1 else we[0],
                        times_s=ref.times_s, valid_time_s=ref.valid_time_s, levels_m=ref.levels_m,
                        name=f"{self.name} member mean of {len(self)}",
                        interpolated_from_m=ref.interpolated_from_m)

    def nominal(self, which: str | int) -> GridWind:
        """The field to plan in (``ensemble.nominal``): ``"mean"`` (:meth:`mean`), ``"control"``
        (:meth:`control`) or a member index (:meth:`member`)."""
        if isinstance(which, str):
            if which == "mean":
                return self.mean()
            if which == "control":
                return self.control()
        elif isinstance(which, _numbers.Integral) and not isinstance(which, bool):
            return self.member(which)
        raise WindError(f"ensemble.nominal: {which!r}; expected 'mean', 'control' or a member index "
                        f"0..{len(self) - 1}")

    def at_altitude(self, altitude_m: float) -> "EnsembleWind":
        """Every member at ``altitude_m`` (m MSL; :meth:`GridWind.at_altitude`)."""
        return EnsembleWind(tuple(m.at_altitude(altitude_m) for m in self.members), self.numbers, name=self.name)

    def _numbers_text(self) -> str:
        n = self.numbers
        return f"{n[0]}..{n[-1]}" if n == tuple(range(n[0], n[0] + len(n))) and len(n) > 2 else ", ".join(map(str, n))

    def describe(self) -> str:
        ctl = f"control {self.numbers[self.control_index]}" if self.control_index is not None else "no control"
        inner = self.members[0].describe()
        grid = inner[inner.find("(") + 1:-1] if "(" in inner else inner
        return f"{self.name} (ensemble of {len(self)} members, numbers {self._numbers_text()}, {ctl}; {grid})"
