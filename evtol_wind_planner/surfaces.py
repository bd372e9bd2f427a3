"""Vertiport approach and departure surfaces (issue 20; ``profile: full``): within a pad's extent the path keeps
above a surface rising 1 in ``slope`` from the edge of the pad's FATO (14 CFR 77.23(d)(2): a civil heliport's
approach surface, 8:1 for 4,000 ft; FAA AC 150/5390-2C: the VFR approach/departure surface), at or above its
top beyond. The NLP row (:func:`surface_margin_m`, CasADi) rounds the surface's kinks and lies above the exact
surface (:func:`surface_margin_exact_m`, numpy: the report's margin); :func:`pad_surfaces` and
:func:`surface_parameters` give each pad's settings (the mission's PadSettings over ``full_mission``'s) and
the NLP's parameter blocks. The rows sit in the phases that leave and reach the pads
(:data:`SURFACE_PADS`): the cruise flies at or above any surface whose top lies below it.

A pad may publish a bearing (``PadSettings.bearing_rad``: the true course flown - out of the origin's pad, into
the destination's): within its extent and beyond its FATO the path then stays in the sector of half-width
``sector_half_width_rad`` about it, two half-planes through the FATO's edge (:func:`sector_rows`,
:func:`sector_margin_exact_m`). The sector rows exist only in an NLP built with ``sectors`` (a mission with a
bearing at either pad): a pad without one gets rows that always hold, so the same NLP serves both.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from .config import Config

__all__ = ["SURFACE_PADS", "SURFACE_PARAMS", "SECTOR_PARAMS", "SURFACE_REF_M", "surface_margin_m", "surface_lift_m",
           "pad_surfaces", "surface_parameters", "surface_margin_exact_m", "pad_block_size", "pad_row_count",
           "pad_rows", "sector_rows", "pad_sectors", "has_sectors", "sector_axis", "sector_margin_exact_m"]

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
SECTOR_PARAMS = 4     # per pad after its surface block: the sector's axis out of the pad (u_n, u_e, a unit vector in
#   the pad's north/east metres), tan(half-width) and the sides' offset at the pad (m: the FATO radius); no
#   bearing: u = 0, tan 0 and SECTOR_OFF_M (rows that always hold)
SECTOR_OFF_M = 1.0e4      # a pad without a bearing: its sector rows' constant (m), never near 0
SECTOR_RELAX_M = 30.0     # beyond the extent the sector rows relax as softplus(rho - extent - SECTOR_SHIFT_M)^2 / this
SECTOR_SHIFT_M = 90.0     #   (m): smooth, and within the extent at most 0.2 m (at its edge: (0.5 (sqrt 10 - 3))^2
#   SECTOR_RELAX_M) looser than the exact sector; a 90 deg turn right after the extent is held to the sector for
#   ~300 m more (the relaxation must make good the cross-sector distance, ~extent)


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
    dn, de = _offset_m(xi_n, xi_e, route_m, q, east_scale)
    r = ca.sqrt(dn * dn + de * de + SURFACE_CENTRE_M ** 2)
    w = SURFACE_EXTENT_M
    rise = _smooth_max(r - q[3], 0.0, SURFACE_EDGE_M)                          # beyond the FATO's edge
    rise = -_smooth_max(-rise, -(q[5] - q[3] + w), w) + surface_lift_m()      # no further than the extent
    return h_m - q[2] - rise / q[4]


def _offset_m(xi_n, xi_e, route_m, q, east_scale):
    """(north, east) offset (m) of a route-frame point from the pad of block ``q``."""
    return route_m * (xi_n - q[0]), route_m * (xi_e - q[1]) * east_scale


def sector_rows(xi_n, xi_e, route_m, q, east_scale=1.0) -> list:
    """The two sector rows (m, >= 0 inside) of a point, ``q`` the pad's block with its sector
    (:data:`SECTOR_PARAMS` after :data:`SURFACE_PARAMS`): with a the distance along the axis u and c across it,
    offset + tan(half-width) a -+ c + relax >= 0 - the sector's sides through the FATO's edge (offset: its
    radius); ``relax`` (SECTOR_RELAX_M) frees the point beyond the extent. CasADi."""
    dn, de = _offset_m(xi_n, xi_e, route_m, q, east_scale)
    un, ue, tan_w, offset = (q[SURFACE_PARAMS + k] for k in range(SECTOR_PARAMS))
    along, cross = dn * un + de * ue, de * un - dn * ue
    x = ca.sqrt(dn * dn + de * de + SURFACE_CENTRE_M ** 2) - q[5] - SECTOR_SHIFT_M
    relax = (0.5 * (x + ca.sqrt(x * x + SECTOR_RELAX_M ** 2))) ** 2 / SECTOR_RELAX_M
    base = offset + tan_w * along + relax
    return [base - cross, base + cross]


def pad_block_size(sectors: bool) -> int:
    """Parameters per pad: its surface, and its sector in an NLP with ``sectors``."""
    return SURFACE_PARAMS + (SECTOR_PARAMS if sectors else 0)


def pad_row_count(sectors: bool) -> int:
    """Rows per sample in a phase that leaves or reaches a pad: the surface's, and the sector's two."""
    return 3 if sectors else 1


def pad_rows(xi_n, xi_e, h_m, route_m, q, east_scale, sectors: bool) -> list:
    """A sample's pad rows, scaled by SURFACE_REF_M (each >= 0): above the surface, within the sector."""
    rows = [surface_margin_m(xi_n, xi_e, h_m, route_m, q, east_scale)]
    if sectors:
        rows += sector_rows(xi_n, xi_e, route_m, q, east_scale)
    return [r / SURFACE_REF_M for r in rows]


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


def pad_sectors(mission, config: Config) -> list:
    """(bearing rad or None, half-width rad) of the origin's and the destination's pad: the mission's
    PadSettings, the half-width over ``full_mission.sector_half_width_rad``."""
    fm = config.planner.full_mission
    out = []
    for pad in (mission.origin_pad, mission.destination_pad):
        bearing = None if pad is None else pad.bearing_rad
        half = fm.sector_half_width_rad if pad is None or pad.sector_half_width_rad is None else pad.sector_half_width_rad
        out.append((bearing, half))
    return out


def has_sectors(mission, config: Config, departure: bool = True) -> bool:
    """Whether the mission's NLP needs the sector rows: a bearing at the destination, or at the origin when the
    plan leaves its pad (``departure``)."""
    (b_o, _), (b_d, _) = pad_sectors(mission, config)
    return b_d is not None or (departure and b_o is not None)


def sector_axis(bearing_rad: float, pad: int) -> np.ndarray:
    """The sector's axis out of pad ``pad`` (0 origin, 1 destination) as a (north, east) unit vector: along
    the bearing (the course flown) out of the origin, against it - back along the approach - at the
    destination."""
    u = np.array([math.cos(bearing_rad), math.sin(bearing_rad)])
    return u if pad == 0 else -u


def surface_parameters(mission, config: Config, departure: bool = True, sectors: bool = False) -> np.ndarray:
    """Both pads' blocks (:func:`pad_block_size` each) of :meth:`evtol_wind_planner.mission_ocp.MissionNlp.parameters`;
    ``departure`` False (in flight: the origin is the state's position, its pad left behind) makes the origin's
    surface and sector ones the path always clears; ``sectors``: the blocks carry the sectors (a pad without a
    bearing: rows that always hold)."""
    blocks = []
    for k, ((lat, lon, elev, fato, slope, extent), (bearing, half)) in enumerate(
            zip(pad_surfaces(mission, config), pad_sectors(mission, config))):
        xi = mission.scale_position(lat, lon)
        if k == 0 and not departure:
            elev, extent, bearing = -1.0e4, fato, None      # far below, no rise: satisfied everywhere
        block = [float(xi[0]), float(xi[1]), elev, fato, slope, max(extent, fato)]
        if sectors:
            block += [0.0, 0.0, 0.0, SECTOR_OFF_M] if bearing is None else [
                *sector_axis(bearing, k), math.tan(half), fato]
        blocks.append(block)
    return np.asarray(blocks, float).ravel()


def surface_margin_exact_m(distance_m, height_above_pad_m, fato_radius_m: float, slope: float, extent_m: float):
    """:func:`surface_margin_m` without the rounding, numpy: the report's ``min_surface_margin_m``."""
    rise = np.clip(np.asarray(distance_m, float) - fato_radius_m, 0.0, extent_m - fato_radius_m)
    return np.asarray(height_above_pad_m, float) - rise / slope


def sector_margin_exact_m(dn_m, de_m, bearing_rad: float, pad: int, half_width_rad: float, fato_radius_m: float):
    """The least of the two sector rows (m; negative: outside) without the relaxation, numpy: the distance
    inside the nearer side, measured along the axis' normal (the report's ``min_sector_margin_m``)."""
    u = sector_axis(bearing_rad, pad)
    dn, de = np.asarray(dn_m, float), np.asarray(de_m, float)
    along, cross = dn * u[0] + de * u[1], de * u[0] - dn * u[1]
    return fato_radius_m + math.tan(half_width_rad) * along - np.abs(cross)
