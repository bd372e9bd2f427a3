"""A mission: cruise from the top of climb above the origin to the top of descent above the destination.

Angles are radians inside; :meth:`Mission.from_degrees` is the edge where degrees come in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import geodesy

OPTIMISATION_MODES = ("wind_optimal", "great_circle")   # the collocation's modes (the planner nodes serve them)
MODES = (*OPTIMISATION_MODES, "baseline")                # baseline: the great circle flown by the wind triangle
SPEEDS = ("fixed", "free")
PROFILES = ("cruise", "full")   # cruise: the paper's top of climb to top of descent; full: vertiport to vertiport


class MissionError(ValueError):
    """A mission is malformed; the message names the field, the value and what is allowed."""


@dataclass(frozen=True)
class Mission:
    """End points (rad), departure epoch (s), and an optional requested cruise airspeed (m/s).

    ``airspeed_mps`` None means the aircraft's V_cruise (Table 1); it is the held airspeed for
    ``speed=fixed`` and the airspeed at both ends of a ``speed=free`` plan.
    """

    origin_lat: float
    origin_lon: float
    destination_lat: float
    destination_lon: float
    departure_time_s: float = 0.0
    airspeed_mps: float | None = None
    request_id: str = ""
    origin_elevation_m: float | None = None       # vertiport elevations, m MSL (profile: full; None: 0)
    destination_elevation_m: float | None = None

    def __post_init__(self):
        for name in ("origin_lat", "origin_lon", "destination_lat", "destination_lon", "departure_time_s"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise MissionError(f"{name}: value {v!r} is not a finite number")
        for name in ("origin_lat", "destination_lat"):
            v = getattr(self, name)
            if abs(v) > math.pi / 2 + 1e-12:
                raise MissionError(f"{name}: {math.degrees(v):.6f} deg outside [-90, 90]")
        for name in ("origin_lon", "destination_lon"):
            v = getattr(self, name)
            if abs(v) > math.pi + 1e-12:
                raise MissionError(f"{name}: {math.degrees(v):.6f} deg outside [-180, 180]")
        if self.airspeed_mps is not None and not (math.isfinite(self.airspeed_mps) and self.airspeed_mps > 0):
            raise MissionError(f"airspeed_mps: value {self.airspeed_mps!r} must be a positive number")
        for name in ("origin_elevation_m", "destination_elevation_m"):
            v = getattr(self, name)
            if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
                                  or not -610.0 <= v <= 11000.0):
                raise MissionError(f"{name}: value {v!r} must be a finite elevation in [-610, 11000] m MSL")

    @classmethod
    def from_degrees(cls, origin_deg, destination_deg, departure_time_s: float = 0.0,
                     airspeed_mps: float | None = None, request_id: str = "",
                     origin_elevation_m: float | None = None, destination_elevation_m: float | None = None) -> "Mission":
        """``origin_deg`` and ``destination_deg`` are (latitude, longitude) in degrees; elevations m MSL."""
        (la1, lo1), (la2, lo2) = origin_deg, destination_deg
        for name, v in (("origin latitude", la1), ("origin longitude", lo1),
                        ("destination latitude", la2), ("destination longitude", lo2)):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise MissionError(f"{name}: value {v!r} is not a finite number")
        for name, v, lim in (("origin latitude", la1, 90), ("destination latitude", la2, 90),
                             ("origin longitude", lo1, 180), ("destination longitude", lo2, 180)):
            if abs(v) > lim:
                raise MissionError(f"{name}: {v!r} deg outside [-{lim}, {lim}]")
        return cls(math.radians(la1), math.radians(lo1), math.radians(la2), math.radians(lo2),
                   float(departure_time_s), airspeed_mps, request_id, origin_elevation_m, destination_elevation_m)

    @property
    def origin_deg(self) -> tuple[float, float]:
        return math.degrees(self.origin_lat), math.degrees(self.origin_lon)

    @property
    def destination_deg(self) -> tuple[float, float]:
        return math.degrees(self.destination_lat), math.degrees(self.destination_lon)

    def central_angle_rad(self) -> float:
        return float(geodesy.central_angle_rad(self.origin_lat, self.origin_lon,
                                               self.destination_lat, self.destination_lon))

    def distance_m(self, altitude_m: float = 0.0) -> float:
        """Great-circle distance at ``altitude_m`` (the sphere R_Earth + h)."""
        return (geodesy.EARTH_RADIUS_M + altitude_m) * self.central_angle_rad()

    def scale_position(self, lat, lon):
        """(xi_n, xi_e): positions (rad) in this mission's route frame (:func:`geodesy.scale_position`)."""
        return geodesy.scale_position(lat, lon, self.origin_lat, self.origin_lon, self.central_angle_rad())

    def initial_course_rad(self) -> float:
        return float(geodesy.initial_course_rad(self.origin_lat, self.origin_lon,
                                                self.destination_lat, self.destination_lon))
