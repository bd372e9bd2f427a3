"""Vertiport approach and departure surfaces (issue 20; ``profile: full``): within a pad's extent the path keeps
above a surface rising 1 in ``slope`` from the edge of the pad's FATO (14 CFR 77.23(d)(2): a civil heliport's
approach surface, 8:1 for 4,000 ft; FAA AC 150/5390-2C: the VFR approach/departure surface), at or above its
top beyond. The NLP row (:func:`surface_margin_m`, CasADi) rounds the surface's kinks and lies above the exact
surface (:func:`surface_margin_exact_m`, numpy: the report's margin); :func:`pad_surfaces` and
:func:`surface_parameters` give each pad's settings (the mission's PadSettings over ``full_mission``'s) and
the NLP's parameter blocks. The rows sit in the phases that leave and reach the pads
(:data:`SURFACE_PADS`): the cruise flies at or above any surface whose top lies below it.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from .config import Config

__all__ = ["SURFACE_PADS", "SURFACE_PARAMS", "SURFACE_REF_M", "surface_margin_m", "surface_lift_m", "pad_surfaces",
           "surface_parameters", "surface_margin_exact_m"]

SURFACE_PADS = {"transition_climb": 0, "descent": 1}   # the phase that leaves / reaches each pad (0, 1)
SURFACE_PARAMS = 6    # per pad: its position in the route frame (xi_n, xi_e), elevation (m), FATO radius (m),
#   slope (horizontal per vertical) and extent (m); surface_parameters()
SURFACE_REF_M = 100.0     # scale of a surface row (m)
SURFACE_CENTRE_M = 5.0    # the distance to the pad rounded at the pad's centre over this (m)
SURFACE_EDGE_M = 30.0     # the kink at the FATO's edge rounded over ~this (m, horizontal; above the exact surface)
SURFACE_EXTENT_M = 30.0   # the kink at the extent rounded over ~this (m, horizontal; the cap raised by as much
#   and the surface lifted by SURFACE_EXTENT_M (sqrt 2 - 1) / 2, so that it never lies below the exact one).
#   Rounded over 1 m, the kinks took IPOPT 3-10x the iterations of the plan without surfaces (measured on the
#   paper's full routes: 256-499 against 35-59); these 1.2-2.5x. At the pad's centre the rounded surface is
#   (rounded max + lift) / slope above the pad: 2.1 m at 8:1, 8.5 m at the steepest slope allowed (2:1),
#   below the top of the vertical climb where the transition starts


def _smooth_max(a, b, w: float):
    """max(a, b) rounded over ~w (CasADi): the mean plus half the smoothed distance."""
    return 0.5 * (a + b + ca.sqrt((a - b) ** 2 + w * w))


def surface_margin_m(xi_n, xi_e, h_m, route_m, q, east_scale=1.0):
    """Height (m) above a pad's approach/departure surface of a point at route-frame position (xi_n, xi_e) and
    altitude h; ``q`` the pad's block (:data:`SURFACE_PARAMS`: xi_n, xi_e, elevation, FATO radius, slope,
    extent), ``route_m`` the route frame's length scale (m per unit xi), ``east_scale`` cos(lat) / cos(lat_o) at
    the point. The surface rises 1 in ``slope`` from the FATO's edge to the extent and stays at its top beyond;
    its kinks rounded (SURFACE_EDGE_M, SURFACE_EXTENT_M). CasADi.

    Never below the exact surface (:func:`surface_margin_exact_m`): the rounded distance and the rounded max
    lie above their exact values, the rounded min with its cap raised by w = SURFACE_EXTENT_M at most
    w (sqrt 2 - 1) / 2 below its own, which the lift makes good. So a margin >= 0 here is one >= 0 there;
    within the extent the row is at most (SURFACE_EDGE_M / 2 + lift) / slope above the exact surface (at the
    FATO's edge: 2.7 m at 8:1), beyond it the top at most (w + lift) / slope above (4.5 m at 8:1)."""
    dn, de = route_m * (xi_n - q[0]), route_m * (xi_e - q[1]) * east_scale
    r = ca.sqrt(dn * dn + de * de + SURFACE_CENTRE_M ** 2)
    w = SURFACE_EXTENT_M
    rise = _smooth_max(r - q[3], 0.0, SURFACE_EDGE_M)                          # beyond the FATO's edge
    rise = -_smooth_max(-rise, -(q[5] - q[3] + w), w) + surface_lift_m()      # no further than the extent
    return h_m - q[2] - rise / q[4]


def surface_lift_m() -> float:
    """The rounded surface's lift (m, horizontal: divide by the slope for a height) over its cap's rounding."""
    return 0.5 * SURFACE_EXTENT_M * (math.sqrt(2.0) - 1.0)


def pad_surfaces(mission, config: Config) -> list[tuple]:
    """(lat, lon rad, elevation m, FATO radius m, slope, extent m) of the origin's and the destination's pad:
    the mission's PadSettings over ``full_mission``'s."""
    fm = config.planner.full_mission
    out = []
    for lat, lon, elev, pad in ((mission.origin_lat, mission.origin_lon, mission.origin_elevation_m, mission.origin_pad),
                                (mission.destination_lat, mission.destination_lon, mission.destination_elevation_m,
                                 mission.destination_pad)):
        pick = lambda name, default: default if pad is None or getattr(pad, name) is None else getattr(pad, name)  # noqa: E731
        out.append((lat, lon, float(elev or 0.0), pick("fato_radius_m", fm.fato_radius_m),
                    pick("surface_slope", fm.surface_slope), pick("surface_extent_m", fm.surface_extent_m)))
    return out


def surface_parameters(mission, config: Config, departure: bool = True) -> np.ndarray:
    """Both pads' blocks (:data:`SURFACE_PARAMS` each) of :meth:`evtol_wind_planner.mission_ocp.MissionNlp.parameters`; ``departure`` False
    (in flight: the origin is the state's position, its pad left behind) makes the origin's surface one the
    path always clears."""
    blocks = []
    for k, (lat, lon, elev, fato, slope, extent) in enumerate(pad_surfaces(mission, config)):
        xi = mission.scale_position(lat, lon)
        if k == 0 and not departure:
            elev, extent = -1.0e4, fato          # far below, no rise: satisfied everywhere
        blocks.append([float(xi[0]), float(xi[1]), elev, fato, slope, max(extent, fato)])
    return np.asarray(blocks, float).ravel()


def surface_margin_exact_m(distance_m, height_above_pad_m, fato_radius_m: float, slope: float, extent_m: float):
    """:func:`surface_margin_m` without the rounding, numpy: the report's ``min_surface_margin_m``."""
    rise = np.clip(np.asarray(distance_m, float) - fato_radius_m, 0.0, extent_m - fato_radius_m)
    return np.asarray(height_above_pad_m, float) - rise / slope
