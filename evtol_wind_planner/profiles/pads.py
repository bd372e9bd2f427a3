"""The full plan's report at its pads (``profile: full``): how far above each approach/departure surface and
inside each published sector its samples fly, the bearings it leaves and reaches the pads on, and the one
verdict (OBSTACLE_SURFACE) on a plan that failed with these constraints and flies without them.

Measured exactly on the plan's samples (the NLP's rows round the surface's kinks above it and relax the
sector beyond the extent: :mod:`evtol_wind_planner.surfaces`); a sample's offset from a pad is its
great-circle distance and bearing from it (an azimuthal equidistant view of the pad)."""

from __future__ import annotations

import math

import numpy as np

from .. import geodesy
from ..result import PHASES
from ..surfaces import SURFACE_PADS, pad_sectors, pad_surfaces, sector_margin_exact_m, surface_margin_exact_m

__all__ = ["pad_report", "pad_verdict", "below_surface"]

PAD_NAMES = ("origin", "destination")
#: a converged plan's samples below a surface by more than this (m) fly where the NLP has no surface rows
#: (the rows lie above the exact surface: where they hold, the margin is >= 0 to IPOPT's tolerance, ~1e-6 m)
SURFACE_TOLERANCE_M = 0.01


def pad_report(mission, config, traj, in_flight: bool) -> dict:
    """``min_surface_margin_m`` / ``min_surface_pad``: the least height (m; negative: below) of the samples over
    a pad's surface (beyond the FATO's edge - on the FATO the aircraft stands on the pad - and within the
    extent), exact; ``departure_bearing_deg`` / ``arrival_bearing_deg``: the course (deg true, [0, 360)) out of
    the origin's pad - from it to the sample where the path leaves the extent - and into the destination's -
    from the last sample at the extent to the pad; ``min_sector_margin_m`` / ``min_sector_pad`` when a pad
    publishes a bearing: the least distance (m; negative: outside) inside the nearer side of its sector of the
    samples of the phase that leaves or reaches it (:data:`SURFACE_PADS`) beyond the FATO and within the
    extent. In flight the origin's pad, left behind, does not count."""
    out, best, sector_best = {}, (float("inf"), ""), (float("inf"), "")
    for k, (surface, (bearing, half)) in enumerate(zip(pad_surfaces(mission, config), pad_sectors(mission, config))):
        if k == 0 and in_flight:
            continue
        lat, lon, elev, fato, slope, extent = surface
        d = np.asarray(geodesy.distance_m(traj.lat_rad, traj.lon_rad, lat, lon, elev), float)
        near = (d > fato) & (d <= extent)
        if near.any():
            margin = float(np.min(surface_margin_exact_m(d[near], traj.altitude_m[near] - elev, fato, slope, extent)))
            best = min(best, (margin, PAD_NAMES[k]))
        course = _pad_course_deg(traj, lat, lon, d, extent, k)
        if course is not None:
            out["departure_bearing_deg" if k == 0 else "arrival_bearing_deg"] = course
        if bearing is None:
            continue
        phase = PHASES.index(next(n for n, pad in SURFACE_PADS.items() if pad == k))
        near &= np.asarray(traj.phase_index) == phase
        if near.any():
            theta = np.asarray(geodesy.initial_course_rad(lat, lon, traj.lat_rad[near], traj.lon_rad[near]), float)
            margin = float(np.min(sector_margin_exact_m(d[near] * np.cos(theta), d[near] * np.sin(theta),
                                                        bearing, k, half, fato)))
            sector_best = min(sector_best, (margin, PAD_NAMES[k]))
    if best[1]:
        out.update(min_surface_margin_m=best[0], min_surface_pad=best[1])
    if sector_best[1]:
        out.update(min_sector_margin_m=sector_best[0], min_sector_pad=sector_best[1])
    return out


def _pad_course_deg(traj, lat, lon, d, extent: float, pad: int) -> float | None:
    """The course (deg true) out of pad 0 / into pad 1 at the edge of the extent: from the pad to the last
    sample within it before the path first leaves it (pad 0), from the first sample within it after the path
    last enters it to the pad (pad 1); a path that never leaves it, at its farthest sample. None when every
    sample sits on the pad."""
    if not np.any(d > 1.0):
        return None
    order = np.arange(d.size) if pad == 0 else np.arange(d.size)[::-1]    # away from the pad
    beyond = np.flatnonzero(d[order] > extent)
    i = int(order[beyond[0] - 1]) if beyond.size and beyond[0] > 0 else int(np.argmax(d))
    a, b = ((lat, lon), (traj.lat_rad[i], traj.lon_rad[i]))[::1 if pad == 0 else -1]
    return float(math.degrees(float(geodesy.initial_course_rad(a[0], a[1], b[0], b[1]))) % 360.0)


def pad_verdict(bare_details: dict, status: str) -> tuple[str, str, dict] | None:
    """(pad, OBSTACLE_SURFACE's message, the report's fields) from the report of the mission planned without
    its pads' constraints, ``status`` the plan's with them; None when that plan keeps above every surface and
    inside every sector (the constraints did not make the difference). The surface is named before the
    sector."""
    margin, pad = bare_details.get("min_surface_margin_m"), bare_details.get("min_surface_pad")
    if margin is not None and margin < 0:
        return pad, (f"no plan found that keeps above the {pad} pad's approach/departure surface ({status} with "
                     f"the surfaces; without them the mission flies {-margin:.1f} m below it)"), {
            "min_surface_margin_m": margin, "min_surface_pad": pad}
    margin, pad = bare_details.get("min_sector_margin_m"), bare_details.get("min_sector_pad")
    if margin is not None and margin < 0:
        return pad, (f"no plan found that keeps within the {pad} pad's approach/departure sector ({status} with "
                     f"the surfaces and sectors; without them the mission flies {-margin:.1f} m outside it)"), {
            "min_sector_margin_m": margin, "min_sector_pad": pad}
    return None


def below_surface(details: dict) -> tuple[str, str, dict] | None:
    """(pad, OBSTACLE_SURFACE's message, the report's fields) when a converged plan's samples fly below a pad's
    surface (:data:`SURFACE_TOLERANCE_M`): the surface rows sit in the phases that leave and reach the pads, so
    a surface whose top lies above the cruise altitude can still be entered by the cruise within its extent.
    None when the plan keeps above every surface."""
    margin, pad = details.get("min_surface_margin_m"), details.get("min_surface_pad")
    if margin is None or margin >= -SURFACE_TOLERANCE_M:
        return None
    return pad, (f"the plan flies {-margin:.1f} m below the {pad} pad's approach/departure surface in its cruise "
                 f"(the surface's rows hold in the climb and the descent; its top lies above the cruise "
                 f"altitude)"), {"min_surface_margin_m": margin, "min_surface_pad": pad}
