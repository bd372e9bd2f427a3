"""A mission: cruise from the top of climb above the origin to the top of descent above the destination -
or, in flight, from where the aircraft is (:class:`StartState`) - optionally to an arrival slot.

Angles are radians inside; :meth:`Mission.from_degrees` is the edge where degrees come in.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from . import geodesy
from .config import MAX_SECTOR_HALF_WIDTH_RAD, MIN_SECTOR_HALF_WIDTH_RAD, MIN_SURFACE_SLOPE

OPTIMISATION_MODES = ("wind_optimal", "great_circle")   # the collocation's modes (the planner nodes serve them)
MODES = (*OPTIMISATION_MODES, "baseline")                # baseline: the great circle flown by the wind triangle
SPEEDS = ("fixed", "free")
PROFILES = ("cruise", "full")   # cruise: the paper's top of climb to top of descent; full: vertiport to vertiport


class MissionError(ValueError):
    """A mission is malformed; the message names the field, the value and what is allowed."""


@dataclass(frozen=True)
class PadSettings:
    """A vertiport's approach/departure surface (``profile: full``; None: ``full_mission``'s setting): the radius
    of its final approach and take-off area (m), the slope (horizontal per vertical) and extent (m) of the
    surface rising from the FATO's edge; optionally its published bearing: the true course (rad, clockwise from
    north) the aircraft flies out of the pad (the origin) or into it (the destination: the final approach
    course, the approach path lying on the reciprocal side) - within the extent the path then stays within
    ``sector_half_width_rad`` of it (None: ``full_mission.sector_half_width_rad``; evtol_wind_planner.surfaces)."""

    fato_radius_m: float | None = None
    surface_slope: float | None = None
    surface_extent_m: float | None = None
    bearing_rad: float | None = None
    sector_half_width_rad: float | None = None

    def __post_init__(self):
        for name, lo, hi in (("bearing_rad", -2 * math.pi, 2 * math.pi),
                             ("sector_half_width_rad", MIN_SECTOR_HALF_WIDTH_RAD, MAX_SECTOR_HALF_WIDTH_RAD)):
            v = getattr(self, name)
            if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
                                  or not lo <= v <= hi):
                raise MissionError(f"pad {name}: {v!r} must be a finite angle in [{lo:.4g}, {hi:.4g}] rad "
                                   f"([{math.degrees(lo):g}, {math.degrees(hi):g}] deg)")
        for name in ("fato_radius_m", "surface_slope", "surface_extent_m"):
            v = getattr(self, name)
            if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
                                  or v < (MIN_SURFACE_SLOPE if name == "surface_slope" else 0.0)):
                raise MissionError(f"pad {name}: {v!r} must be a finite number >= "
                                   f"{MIN_SURFACE_SLOPE if name == 'surface_slope' else 0:g}")


@dataclass(frozen=True)
class StartState:
    """Where the aircraft is: a plan from here instead of from the origin's pad or top of climb.

    Position (rad) and altitude (m MSL) at ``time_s`` (UNIX s); the horizontal air velocity as
    ``airspeed_mps`` and true ``heading_rad`` (clockwise from north), or as the ground velocity
    ``ground_velocity_mps`` = (north, east) from which the wind at the point gives the air velocity; the
    vertical rate (m/s, up); the battery as a state of charge ``soc`` (0-1) or the energy used so far
    (``energy_used_J``, from the battery's configured initial state of charge). Plain data: the planner checks
    it against the envelope (:func:`evtol_wind_planner.checks.request_failure`) - a state outside it is a
    named INVALID_MISSION, never an exception."""

    lat_rad: float
    lon_rad: float
    altitude_m: float
    time_s: float
    airspeed_mps: float | None = None
    heading_rad: float | None = None
    ground_velocity_mps: tuple[float, float] | None = None
    climb_rate_mps: float = 0.0
    soc: float | None = None
    energy_used_J: float | None = None

    def air_velocity_mps(self, wind) -> tuple[float, float]:
        """(north, east) horizontal air velocity (m/s): from airspeed and heading, else the ground velocity
        minus ``wind`` (a WindField at this state's height) at the state's point and time."""
        if self.airspeed_mps is not None and self.heading_rad is not None:
            return (self.airspeed_mps * math.cos(self.heading_rad), self.airspeed_mps * math.sin(self.heading_rad))
        wn, we = (float(v) for v in wind.wind_mps(self.lat_rad, self.lon_rad, self.time_s))
        vn, ve = self.ground_velocity_mps
        return vn - wn, ve - we

    def as_dict(self) -> dict:
        """The state at the edge (degrees), for reports."""
        return {"lat_deg": math.degrees(self.lat_rad), "lon_deg": math.degrees(self.lon_rad),
                "altitude_m": self.altitude_m, "time_s": self.time_s, "airspeed_mps": self.airspeed_mps,
                "heading_deg": None if self.heading_rad is None else math.degrees(self.heading_rad),
                "ground_velocity_mps": None if self.ground_velocity_mps is None else list(self.ground_velocity_mps),
                "climb_rate_mps": self.climb_rate_mps, "soc": self.soc, "energy_used_J": self.energy_used_J}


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
    origin_pad: PadSettings | None = None         # the vertiports' approach/departure surfaces (profile: full)
    destination_pad: PadSettings | None = None
    start: StartState | None = None               # in flight: plan from this state (origin = its position)
    arrival_window_s: tuple[float, float] | None = None   # required time of arrival: [earliest, latest] UNIX s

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
        if self.arrival_window_s is not None:
            lo, hi = self.arrival_window_s
            if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
                raise MissionError(f"arrival_window_s: {self.arrival_window_s!r} must be finite [earliest, latest]")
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

    def from_state(self, state: StartState) -> "Mission":
        """This mission flown from ``state``: the origin is the state's position, the departure its time.
        Raises :class:`MissionError` naming the field when the position or time is not a finite number (the
        rest of the state is checked by the planner: a named INVALID_MISSION)."""
        for name in ("lat_rad", "lon_rad", "time_s"):
            v = getattr(state, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise MissionError(f"start state {name}: value {v!r} is not a finite number")
        return dataclasses.replace(self, origin_lat=state.lat_rad, origin_lon=state.lon_rad,
                                   departure_time_s=state.time_s, start=state)

    def with_arrival(self, earliest_s: float, latest_s: float | None = None) -> "Mission":
        """This mission with a required time of arrival: the window [earliest, latest] (UNIX s), or an exact
        time within 1 s when ``latest_s`` is None."""
        window = (earliest_s - 1.0, earliest_s + 1.0) if latest_s is None else (earliest_s, latest_s)
        return dataclasses.replace(self, arrival_window_s=(float(window[0]), float(window[1])))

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
