"""Map projections of wind grids through pyproj (PROJ), and the grid-to-earth wind rotation.

:class:`GridProjection` holds the :class:`pyproj.CRS` of a grid built from its description: the GRIB grid
definition (:func:`from_grib`: ``gridType`` lambert / polar_stereographic / mercator / regular_ll /
regular_gg with ``Latin1InDegrees``, ``Latin2InDegrees``, ``LaDInDegrees``, ``LoVInDegrees`` /
``orientationOfTheGridInDegrees``, ``projectionCentreFlag`` and the earth's shape ``shapeOfTheEarth`` /
``radius`` / ``earthMajorAxisInMetres``) or a CF ``grid_mapping`` variable (:func:`from_cf`, through
:meth:`pyproj.CRS.from_cf`). Grids that are not a projection of grid points (spherical harmonics,
reduced/unstructured grids, rotated lat/lon) raise :class:`UnsupportedGrid` with one line naming them.

Grid-relative winds (GRIB ``uvRelativeToGrid = 1``, CF ``x_wind``/``y_wind``) point along the grid axes.
At each point the grid's +y axis is turned from true north by the meridian convergence gamma, taken from
PROJ (``pyproj.Proj.get_factors(lon, lat).meridian_convergence``, degrees): positive where the grid's +y
axis lies east (clockwise) of true north, i.e. where true north leans toward -x - east of the central
meridian of a northern Lambert grid, where gamma = n (lon - LoV). Earth-relative components are then
(the NCEP/wgrib2 convention)::

    u_east  =  cos(gamma) * u_grid + sin(gamma) * v_grid
    v_north = -sin(gamma) * u_grid + cos(gamma) * v_grid
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np
import pyproj

from ..wind import WindError

__all__ = ["GridProjection", "UnsupportedGrid", "from_grib", "from_cf", "earth_shape_proj",
           "grid_to_earth", "earth_to_grid", "grid_spacing_error", "UNSUPPORTED_GRIDS"]


class UnsupportedGrid(WindError):
    """A grid the readers cannot interpolate or rotate (its ``str`` is one line naming the grid)."""


# GRIB gridType values that are no projection of grid points, with what they are (for the one-line refusal)
UNSUPPORTED_GRIDS = {
    "sh": "spherical harmonics (spectral coefficients, not grid-point values)",
    "reduced_gg": "reduced Gaussian (rows of different lengths)",
    "reduced_ll": "reduced lat/lon (rows of different lengths)",
    "unstructured_grid": "unstructured",
    "rotated_ll": "rotated lat/lon",
    "rotated_gg": "rotated Gaussian",
    "space_view": "space view (satellite image)",
    "lambert_azimuthal_equal_area": "Lambert azimuthal equal area",
}

# GRIB2 code table 3.2 (shape of the earth), the fixed ones; 1, 3 and 7 carry their sizes in keys that
# eccodes exposes as radius / earthMajorAxisInMetres / earthMinorAxisInMetres
_FIXED_SHAPES = {0: "+R=6367470", 2: "+a=6378160 +b=6356775", 4: "+ellps=GRS80", 5: "+ellps=WGS84",
                 6: "+R=6371229", 8: "+R=6371200", 9: "+a=6377563.396 +b=6356256.909"}


def grid_to_earth(u_grid, v_grid, convergence_rad):
    """Grid-relative (u, v) to earth-relative (east, north), m/s, with the meridian convergence (rad)."""
    c, s = np.cos(convergence_rad), np.sin(convergence_rad)
    return c * u_grid + s * v_grid, -s * u_grid + c * v_grid


def earth_to_grid(u_east, v_north, convergence_rad):
    """Inverse of :func:`grid_to_earth`."""
    c, s = np.cos(convergence_rad), np.sin(convergence_rad)
    return c * u_east - s * v_north, s * u_east + c * v_north


@dataclass(frozen=True, eq=False)
class GridProjection:
    """The CRS of a grid (``kind``: 'lambert', 'polar_stereographic', 'mercator', 'regular_ll' or a CF
    ``grid_mapping_name``). Angles in degrees at this edge (PROJ's units), radians in the rotation."""

    crs: pyproj.CRS
    kind: str

    @property
    def is_latlon(self) -> bool:
        return not self.crs.is_projected

    def convergence_deg(self, lat_deg, lon_deg) -> np.ndarray:
        """Meridian convergence (deg) at the points, from PROJ; zero on a lat/lon grid."""
        lat, lon = np.broadcast_arrays(np.asarray(lat_deg, float), np.asarray(lon_deg, float))
        if self.is_latlon:
            return np.zeros(lat.shape)
        f = pyproj.Proj(self.crs).get_factors(lon, lat, errcheck=False)
        return np.asarray(f.meridian_convergence, float).reshape(lat.shape)

    def to_earth(self, u_grid, v_grid, lat_deg, lon_deg):
        """Earth-relative (u_east, v_north) of grid-relative winds at (lat, lon) (broadcast on the last axes)."""
        return grid_to_earth(u_grid, v_grid, np.radians(self.convergence_deg(lat_deg, lon_deg)))

    def describe(self) -> str:
        if self.is_latlon:
            return self.kind
        with warnings.catch_warnings():   # "you will likely lose information": a description, not a round trip
            warnings.simplefilter("ignore", UserWarning)
            return f"{self.kind} ({self.crs.to_proj4()})"


def grid_spacing_error(proj: GridProjection, lat_deg, lon_deg, dx_m: float, dy_m: float) -> float:
    """Largest relative deviation of the projected spacing of a (rows, columns) grid of points from
    ``dx_m``/``dy_m``: near zero when ``proj`` is the grid's projection."""
    t = pyproj.Transformer.from_crs(proj.crs.geodetic_crs, proj.crs, always_xy=True)
    x, y = t.transform(np.asarray(lon_deg, float), np.asarray(lat_deg, float))
    errs = [0.0]
    if x.shape[1] > 1:
        errs.append(float(np.nanmax(np.abs(np.abs(np.diff(x, axis=1)) - dx_m))) / dx_m)
    if x.shape[0] > 1:
        errs.append(float(np.nanmax(np.abs(np.abs(np.diff(y, axis=0)) - dy_m))) / dy_m)
    return max(errs)


def earth_shape_proj(get: Callable[[str], object]) -> str:
    """PROJ earth-shape parameters of a GRIB message (``get(key)`` -> value or None when undefined)."""
    if int(get("edition") or 2) == 1:   # GRIB1: a sphere (eccodes' radius, 6367470 m) or IAU 1965
        return _FIXED_SHAPES[2] if int(get("earthIsOblate") or 0) else f"+R={float(get('radius'))!r}"
    shape = get("shapeOfTheEarth")
    shape = -1 if shape is None else int(shape)
    if shape == 1 and get("radius"):
        return f"+R={float(get('radius'))!r}"
    if shape in (3, 7) and get("earthMajorAxisInMetres") and get("earthMinorAxisInMetres"):
        return f"+a={float(get('earthMajorAxisInMetres'))!r} +b={float(get('earthMinorAxisInMetres'))!r}"
    if shape in _FIXED_SHAPES:
        return _FIXED_SHAPES[shape]
    raise WindError(f"shapeOfTheEarth {shape}: unknown or its size missing (GRIB2 code table 3.2)")


def from_grib(get: Callable[[str], object]) -> GridProjection:
    """The projection of a GRIB message's grid; ``get(key)`` returns the key's value or None if undefined."""
    gtype = str(get("gridType"))
    if gtype in UNSUPPORTED_GRIDS:
        raise UnsupportedGrid(f"grid {gtype}: {UNSUPPORTED_GRIDS[gtype]} grids are not supported "
                              f"(supported: regular_ll, regular_gg, lambert, polar_stereographic, mercator)")
    earth = earth_shape_proj(get)
    south = bool(int(get("projectionCentreFlag") or 0) & 128)
    if gtype in ("regular_ll", "regular_gg"):
        return GridProjection(pyproj.CRS.from_proj4(f"+proj=longlat {earth} +no_defs"), "regular_ll")
    if gtype == "lambert":
        p = (f"+proj=lcc +lat_1={float(get('Latin1InDegrees'))!r} +lat_2={float(get('Latin2InDegrees'))!r} "
             f"+lat_0={float(get('LaDInDegrees'))!r} +lon_0={float(get('LoVInDegrees'))!r}")
    elif gtype == "polar_stereographic":
        lad = get("LaDInDegrees")
        lad = (-60.0 if south else 60.0) if lad is None else float(lad)   # GRIB1: true at 60 deg (table D)
        p = (f"+proj=stere +lat_0={-90 if south else 90} +lat_ts={lad!r} "
             f"+lon_0={float(get('orientationOfTheGridInDegrees')):.10g}")
    elif gtype == "mercator":
        p = f"+proj=merc +lat_ts={float(get('LaDInDegrees'))!r} +lon_0=0"
    else:
        raise UnsupportedGrid(f"grid {gtype}: not supported (supported: regular_ll, regular_gg, lambert, "
                              f"polar_stereographic, mercator)")
    return GridProjection(pyproj.CRS.from_proj4(f"{p} +x_0=0 +y_0=0 {earth} +units=m +no_defs"), gtype)


def from_cf(attrs: Mapping) -> GridProjection:
    """The projection of a CF ``grid_mapping`` variable's attributes (:meth:`pyproj.CRS.from_cf`)."""
    name = str(attrs.get("grid_mapping_name", ""))
    if name in ("rotated_latitude_longitude",):
        raise UnsupportedGrid(f"grid_mapping {name}: rotated lat/lon grids are not supported")
    try:
        crs = pyproj.CRS.from_cf(dict(attrs))
    except (pyproj.exceptions.CRSError, KeyError, ValueError, TypeError) as exc:
        raise UnsupportedGrid(f"grid_mapping {name or '(no grid_mapping_name)'}: not understood by PROJ "
                              f"({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})") from None
    kind = {"lambert_conformal_conic": "lambert", "latitude_longitude": "regular_ll"}.get(name, name)
    return GridProjection(crs, kind)
