"""Weather data in: GRIB2/NetCDF readers, the 1600 ft level, wind rotation, resampling, the paper's
strongest-epoch search and linear fit (Section IV.A), and a synthetic RAP-like file generator."""

from .analysis import DEFAULT_STD_THRESHOLD_MPS, WindAnalysis, analyze, strongest_epoch
from .data import CRUISE_ALTITUDE_M, NativeWind, WindData, iso_utc, parse_iso
from .lambert import LambertConformal, cone_constant, earth_to_grid, grid_to_earth, rotation_angle_rad
from .readers import detect_format, read_native, read_wind

__all__ = ["read_wind", "read_native", "detect_format", "WindData", "NativeWind", "analyze", "strongest_epoch",
           "WindAnalysis", "DEFAULT_STD_THRESHOLD_MPS", "CRUISE_ALTITUDE_M", "LambertConformal", "cone_constant",
           "rotation_angle_rad", "grid_to_earth", "earth_to_grid", "iso_utc", "parse_iso"]
