"""Weather data in: GRIB2/NetCDF readers, the 1600 ft level (or several heights MSL), wind rotation through
pyproj, the ISA fallback for isobaric levels without gh, resampling, the paper's strongest-epoch search and
linear fit (Section IV.A), and a synthetic RAP-like file generator."""

from .analysis import DEFAULT_STD_THRESHOLD_MPS, WindAnalysis, analyze, strongest_epoch
from .data import CRUISE_ALTITUDE_M, NativeWind, WindData, WindLevels, iso_utc, parse_iso
from .isa import pressure_altitude_m
from .projection import GridProjection, UnsupportedGrid, earth_to_grid, from_cf, from_grib, grid_to_earth
from .readers import detect_format, read_native, read_wind, read_wind_levels

__all__ = ["read_wind", "read_wind_levels", "read_native", "detect_format", "WindData", "WindLevels",
           "NativeWind", "analyze", "strongest_epoch", "WindAnalysis", "DEFAULT_STD_THRESHOLD_MPS",
           "CRUISE_ALTITUDE_M", "GridProjection", "UnsupportedGrid", "from_grib", "from_cf", "grid_to_earth",
           "earth_to_grid", "pressure_altitude_m", "iso_utc", "parse_iso"]
