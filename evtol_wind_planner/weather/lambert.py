"""Lambert conformal conic (LCC) projection on a sphere, and the grid-to-earth wind rotation.

Conventions (owned here): angles in radians inside, degrees only in the GRIB/CF keys; x toward grid east,
y toward grid north, metres on the projection plane; ``lov`` is the central meridian (GRIB ``LoV``, CF
``longitude_of_central_meridian``), ``latin1``/``latin2`` the standard parallels (GRIB ``Latin1``/``Latin2``,
CF ``standard_parallel``). Formulas: Snyder (1987), *Map Projections - A Working Manual*, eqs. 15-1 to 15-5
(forward) and 14-4, 15-7 to 15-9 (inverse), spherical form.

Grid-relative winds (GRIB ``uvRelativeToGrid = 1``, CF ``x_wind``/``y_wind``) point along the grid axes. At a
point of longitude lon the grid's y axis is turned from true north by the meridian convergence
alpha = n * (lon - lov) (n the cone constant; positive east of the central meridian, where true north leans
toward -x). Earth-relative components are then (NCEP/wgrib2 convention)::

    u_east  =  cos(alpha) * u_grid + sin(alpha) * v_grid
    v_north = -sin(alpha) * u_grid + cos(alpha) * v_grid
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["LambertConformal", "cone_constant", "rotation_angle_rad", "grid_to_earth", "earth_to_grid"]


def cone_constant(latin1_rad: float, latin2_rad: float) -> float:
    """Cone constant n of the LCC projection (Snyder eq. 15-3; n = sin(latin1) for a tangent cone)."""
    if abs(latin1_rad - latin2_rad) < 1e-10:
        return float(np.sin(latin1_rad))
    return float(np.log(np.cos(latin1_rad) / np.cos(latin2_rad))
                 / np.log(np.tan(np.pi / 4 + latin2_rad / 2) / np.tan(np.pi / 4 + latin1_rad / 2)))


def rotation_angle_rad(lon_rad, lov_rad: float, n: float):
    """Meridian convergence alpha = n * (lon - lov), lon difference wrapped to (-pi, pi] (rad)."""
    dlon = (np.asarray(lon_rad, float) - lov_rad + np.pi) % (2 * np.pi) - np.pi
    return n * dlon


def grid_to_earth(u_grid, v_grid, alpha_rad):
    """Grid-relative (u, v) to earth-relative (east, north), m/s; ``alpha_rad`` from :func:`rotation_angle_rad`."""
    c, s = np.cos(alpha_rad), np.sin(alpha_rad)
    return c * u_grid + s * v_grid, -s * u_grid + c * v_grid


def earth_to_grid(u_east, v_north, alpha_rad):
    """Inverse of :func:`grid_to_earth`."""
    c, s = np.cos(alpha_rad), np.sin(alpha_rad)
    return c * u_east - s * v_north, s * u_east + c * v_north


@dataclass(frozen=True)
class LambertConformal:
    """Spherical LCC: ``lov_rad`` central meridian, ``latin1_rad``/``latin2_rad`` standard parallels,
    ``lat0_rad`` latitude of the origin of y, ``radius_m`` sphere radius (GRIB shapeOfTheEarth 6: 6371229 m)."""

    lov_rad: float
    latin1_rad: float
    latin2_rad: float
    lat0_rad: float | None = None
    radius_m: float = 6_371_229.0

    @property
    def n(self) -> float:
        return cone_constant(self.latin1_rad, self.latin2_rad)

    @property
    def _F(self) -> float:
        n = self.n
        return np.cos(self.latin1_rad) * np.tan(np.pi / 4 + self.latin1_rad / 2) ** n / n

    def _rho(self, lat_rad):
        return self.radius_m * self._F / np.tan(np.pi / 4 + np.asarray(lat_rad, float) / 2) ** self.n

    @property
    def _rho0(self) -> float:
        return float(self._rho(self.latin1_rad if self.lat0_rad is None else self.lat0_rad))

    def forward(self, lat_rad, lon_rad):
        """(x, y) in metres of points (lat, lon) in radians (Snyder 15-1, 15-2)."""
        rho = self._rho(lat_rad)
        theta = rotation_angle_rad(lon_rad, self.lov_rad, self.n)
        return rho * np.sin(theta), self._rho0 - rho * np.cos(theta)

    def inverse(self, x_m, y_m):
        """(lat, lon) in radians of projected points (x, y) in metres (Snyder 14-4, 15-7 to 15-9)."""
        n = self.n
        x, dy = np.asarray(x_m, float), self._rho0 - np.asarray(y_m, float)
        rho = np.sign(n) * np.hypot(x, dy)
        theta = np.arctan2(np.sign(n) * x, np.sign(n) * dy)
        lat = 2 * np.arctan((self.radius_m * self._F / rho) ** (1 / n)) - np.pi / 2
        lon = self.lov_rad + theta / n
        return lat, (lon + np.pi) % (2 * np.pi) - np.pi

    def rotation_angle_rad(self, lon_rad):
        return rotation_angle_rad(lon_rad, self.lov_rad, self.n)
