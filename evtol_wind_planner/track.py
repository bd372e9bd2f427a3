"""How far an aircraft is off a planned flight: the cross-track distance and the along-track time lag of a
state against a plan's trajectory (the re-plan policy's drift check, :mod:`.replan`).

Geometry: the plan's samples and the state in the local tangent plane at the state's point (ENU,
:func:`~evtol_wind_planner.geodesy.enu_from_geodetic`, on the sphere R_Earth + h); the plan is the polyline
through its samples, its time linear along each segment. The point of the polyline nearest to the state is
the state's projection on the plan: the distance to it is the **cross-track** distance (signed: positive to
the left of the flight direction - the opposite of :func:`~evtol_wind_planner.geodesy.along_cross`'s route
frame, which is positive to the right), the plan's time there
the **planned time**, and the state's time minus the planned time the **along-track lag** (positive: behind
the plan, the aircraft is where it should have been earlier). The tangent plane errs by about (d / R)^2
relative at a distance d from the state (1e-6 at 6 km): nothing beside thresholds of tens of metres, decided
by the segments next to the state. Between samples the plan is its chord: a turn of radius r between samples
L apart lies up to L^2 / (8 r) off it (36 m for 1.7 km samples in a 10 km turn).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import geodesy

__all__ = ["Deviation", "deviation"]


@dataclass(frozen=True)
class Deviation:
    """A state against a plan (module docstring)."""

    cross_track_m: float        # distance to the plan's track (m); positive: left of the flight direction
    along_track_lag_s: float    # the state's time minus the planned time at its projection (s); positive: behind
    planned_time_s: float       # the plan's time at the projection (s, the plan's clock: UNIX s)
    remaining_s: float          # the plan's time from the projection to its end (s)


def deviation(t_s, lat_rad, lon_rad, lat: float, lon: float, time_s: float, altitude_m: float = 0.0) -> Deviation:
    """The deviation of a state at (``lat``, ``lon``) rad and ``time_s`` from the plan whose samples are
    ``t_s`` (ascending, s), ``lat_rad``, ``lon_rad`` (rad), both at ``altitude_m`` (m MSL: the sphere's radius).
    Raises ValueError for fewer than two samples or arrays of different lengths."""
    t = np.asarray(t_s, float)
    la, lo = np.asarray(lat_rad, float), np.asarray(lon_rad, float)
    if t.ndim != 1 or t.size < 2 or la.shape != t.shape or lo.shape != t.shape:
        raise ValueError(f"deviation: a plan of at least 2 samples with t_s, lat_rad, lon_rad alike; got shapes "
                         f"{t.shape}, {la.shape}, {lo.shape}")
    e, n, _ = geodesy.enu_from_geodetic(la, lo, altitude_m, lat, lon, altitude_m)
    a = np.column_stack([e[:-1], n[:-1]])                 # segment starts, the state at (0, 0)
    d = np.column_stack([np.diff(e), np.diff(n)])         # segment vectors
    L2 = np.einsum("ij,ij->i", d, d)
    u = np.clip(-np.einsum("ij,ij->i", a, d) / np.where(L2 > 0, L2, 1.0), 0.0, 1.0)
    q = a + u[:, None] * d                                # the nearest point of each segment
    dist = np.hypot(q[:, 0], q[:, 1])
    k = int(np.argmin(dist))
    planned = float(t[k] + u[k] * (t[k + 1] - t[k]))
    side = d[k, 0] * (-q[k, 1]) - d[k, 1] * (-q[k, 0])    # z of (segment) x (state - projection)
    cross = float(dist[k]) * (1.0 if side >= 0 else -1.0)
    return Deviation(cross, float(time_s) - planned, planned, float(t[-1]) - planned)

