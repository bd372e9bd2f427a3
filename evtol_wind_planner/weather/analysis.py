"""Section IV.A of the paper on any :class:`.data.WindData`: the strongest-wind epoch, the statistics at
that epoch (Tables 2 and 4), the least-squares plane W = a + b*lat + c*lon with R^2 (eqs. 26-27), and the
uniform-vs-linear decision (eqs. 24-25: uniform when the components' standard deviations are small).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..wind import LinearFit, LinearWind, WindError, fit_linear
from .data import WindData, iso_utc

__all__ = ["WindAnalysis", "analyze", "strongest_epoch", "DEFAULT_STD_THRESHOLD_MPS"]

# Uniform model when both components' spatial standard deviations are at or below this (m/s). The paper's
# DFW field (0.27 / 0.25 m/s, Table 2) is uniform; New York (5.01 / 1.67 m/s, Table 4) is linear.
DEFAULT_STD_THRESHOLD_MPS = 1.0


def strongest_epoch(data: WindData, start_s: float | None = None, end_s: float | None = None) -> tuple[int, float]:
    """(index, mean speed m/s) of the epoch in [start_s, end_s] with the largest spatial mean wind speed."""
    t = data.times_s
    keep = np.ones(t.size, bool)
    if start_s is not None:
        keep &= t >= start_s - 1e-6
    if end_s is not None:
        keep &= t <= end_s + 1e-6
    if not keep.any():
        raise WindError(f"{data.source}: no epoch in the window {iso_utc(start_s) if start_s is not None else '...'}"
                        f" .. {iso_utc(end_s) if end_s is not None else '...'} (data: {iso_utc(t[0])} .. {iso_utc(t[-1])})")
    means = data.mean_speed_mps()
    idx = np.nonzero(keep)[0]
    i = int(idx[np.argmax(means[idx])])
    return i, float(means[i])


@dataclass(frozen=True)
class WindAnalysis:
    source: str
    level: str
    epoch_s: float
    index: int
    mean_speed_mps: float
    speed_std_mps: float
    north: LinearFit
    east: LinearFit
    model: str                     # 'uniform' | 'linear'
    std_threshold_mps: float
    region_deg: tuple

    def as_json_dict(self) -> dict:
        """The ``wind-analyze --json`` object (keys fixed by the CLI contract)."""
        comp = lambda f: {"mean": f.mean_mps, "std": f.std_mps, "a": f.a, "b": f.b, "c": f.c, "r2": f.r2}  # noqa: E731
        return {"epoch": iso_utc(self.epoch_s), "mean_speed_mps": self.mean_speed_mps, "level": self.level,
                "wind_north": comp(self.north), "wind_east": comp(self.east), "model": self.model}

    def wind_field(self, name: str | None = None, model: str | None = None) -> LinearWind:
        """The planner's wind: uniform (the means) or the fitted plane, valid over the analysed region."""
        model = model or self.model
        region = tuple(np.radians(self.region_deg))
        name = name or f"fit:{self.model}@{iso_utc(self.epoch_s)}"
        if model == "uniform":
            return LinearWind(self.north.mean_mps, 0.0, 0.0, self.east.mean_mps, 0.0, 0.0, name=name, region_rad=region)
        if model == "linear":
            return LinearWind(self.north.a, self.north.b, self.north.c, self.east.a, self.east.b, self.east.c,
                              name=name, region_rad=region)
        raise WindError(f"model: {model!r} unknown; choose 'uniform' or 'linear'")

    def table(self) -> str:
        """Tables 2/4 layout."""
        sp = self.mean_speed_mps
        return ("                    North Wind (W_N m/s)  East Wind (W_E m/s)  Wind Speed (V_W m/s)\n"
                f"Spatial Average     {self.north.mean_mps:20.2f}  {self.east.mean_mps:19.2f}  {sp:20.2f}\n"
                f"Standard Deviation  {self.north.std_mps:20.2f}  {self.east.std_mps:19.2f}  {self.speed_std_mps:20.2f}")


def analyze(data: WindData, start_s: float | None = None, end_s: float | None = None,
            std_threshold_mps: float = DEFAULT_STD_THRESHOLD_MPS) -> WindAnalysis:
    if not np.isfinite(std_threshold_mps) or std_threshold_mps < 0:
        raise WindError(f"std_threshold_mps: {std_threshold_mps!r}; expected a finite value >= 0 (m/s)")
    i, mean_speed = strongest_epoch(data, start_s, end_s)
    la, lo = np.meshgrid(np.radians(data.lat_deg), np.radians(data.lon_deg), indexing="ij")
    fn = fit_linear(la, lo, data.wind_north_mps[i])
    fe = fit_linear(la, lo, data.wind_east_mps[i])
    model = "uniform" if max(fn.std_mps, fe.std_mps) <= std_threshold_mps else "linear"
    return WindAnalysis(data.source, data.level, float(data.times_s[i]), i, mean_speed,
                        float(data.speed_mps()[i].std()), fn, fe, model, float(std_threshold_mps), data.region_deg())
