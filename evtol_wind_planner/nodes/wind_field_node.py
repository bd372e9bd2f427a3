"""``wind_field_node`` (node name ``wind_field_source``): publishes one wind field on ``wind_field``.

The field is one of the paper's (``dfw``, ``ny``, ``dfw-simulated``), ``calm`` or ``uniform``
(``uniform_wind_north_mps``/``uniform_wind_east_mps``), sampled on a square grid (``grid_spacing_m``,
``grid_extent_m``, centred on ``center_lat_deg``/``center_lon_deg``; NaN = the field's default centre, see
:mod:`.wind_grid`) - or, with ``file`` set, a GRIB2/NetCDF forecast: every epoch, at the altitudes
``levels`` (m MSL; the default [NaN]: the file's own levels up to ``levels_top_m`` - the top of the altitude
band - and the next level above, with ``altitude_m`` among them: what a full mission flies; the node knows no
pad, so every level below), over ``region`` (lat0, lat1, lon0, lon1 deg; NaN = a ``grid_extent_m`` square
about the centre, the data's centre when ``center_*`` is NaN), resampled every ``grid_spacing_m``, as one 4-D cloud
(``time`` and ``altitude`` point fields, :mod:`msg_adapters.wind_cloud`); an ensemble file (or ``file`` a
directory / glob of one file per member) publishes every member, with a ``member`` point field. Latched (reliable, transient local, depth 1), so late joiners get it; republished on
every accepted parameter change. ``header.stamp`` = ``valid_time_s`` (0: none).
"""

from __future__ import annotations

import math
import sys

from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from sensor_msgs.msg import PointCloud2

from evtol_wind_planner.config import load_aircraft, load_config
from evtol_wind_planner.wind import WindError
from msg_adapters import AdapterError
from msg_adapters.wind_cloud import grid_to_cloud

from .qos import LATCHED
from .process import run_node
from .wind_grid import DEFAULT_CENTER_DEG, DEFAULT_EXTENT_M, DEFAULT_SPACING_M, FIELDS, sample_field

CRUISE_ALTITUDE_M = load_aircraft().cruise_altitude_m   # the installed config/aircraft.yaml's (1600 ft)
# the top of altitude: optimal's band, the installed config/planner.yaml's full_mission.max_cruise_altitude_m
BAND_TOP_M = load_config().planner.full_mission.max_cruise_altitude_m

PARAMS = {
    "field": ("ny", f"wind field: {' | '.join(FIELDS)}"),
    "grid_spacing_m": (DEFAULT_SPACING_M, "distance between grid samples (m)"),
    "grid_extent_m": (DEFAULT_EXTENT_M, "side of the square grid (m)"),
    "center_lat_deg": (math.nan, "grid centre latitude (deg); NaN = the field's default centre"),
    "center_lon_deg": (math.nan, "grid centre longitude (deg); NaN = the field's default centre"),
    "uniform_wind_north_mps": (0.0, "field=uniform: wind toward north (m/s)"),
    "uniform_wind_east_mps": (0.0, "field=uniform: wind toward east (m/s)"),
    "altitude_m": (CRUISE_ALTITUDE_M, "altitude of the layer (m above MSL), published in the altitude field"),
    "valid_time_s": (0.0, "valid time (epoch s) stamped on the cloud; 0 = none"),
    "point_type": ("float64", "point field type: float64 | float32"),
    "file": ("", "a GRIB2/NetCDF forecast file to publish (every epoch and ensemble member; a directory or glob: "
                 "one file per member; empty = the field parameter)"),
    "region": ([math.nan] * 4, "file: lat0, lat1, lon0, lon1 (deg); NaN = a grid_extent_m square about the centre"),
    "levels": ([math.nan], "file: altitudes (m MSL) to publish; more than one gives a multi-level cloud; [NaN] = "
                           "the file's own levels up to levels_top_m and the next above, altitude_m among them"),
    "levels_top_m": (BAND_TOP_M, "file, levels [NaN]: the highest height a plan flies (m MSL; default the top of "
                                 "planner.yaml's altitude band, full_mission.max_cruise_altitude_m)"),
}


def build_cloud(p: dict) -> PointCloud2:
    """The cloud for a parameter set; raises WindError / AdapterError with the reason."""
    if p["point_type"] not in ("float64", "float32"):
        raise WindError(f"point_type: {p['point_type']!r}; float64 or float32")
    if p["file"]:
        return grid_to_cloud(file_grid(p), p["point_type"])
    if p["field"] not in FIELDS:
        raise WindError(f"field: {p['field']!r} unknown; one of {list(FIELDS)}")
    la, lo = p["center_lat_deg"], p["center_lon_deg"]
    center = DEFAULT_CENTER_DEG[p["field"]] if math.isnan(la) or math.isnan(lo) else (la, lo)
    if abs(center[0]) >= 89 or abs(center[1]) > 180:
        raise WindError(f"center: ({center[0]!r}, {center[1]!r}) deg; latitude within +-89, longitude +-180")
    grid = sample_field(p["field"], center, p["grid_spacing_m"], p["grid_extent_m"], p["uniform_wind_north_mps"],
                        p["uniform_wind_east_mps"], p["valid_time_s"] or None)
    if grid.lat_deg.size > 201:
        raise WindError(f"grid: {grid.lat_deg.size} x {grid.lon_deg.size} samples; at most 201 per axis")
    return grid_to_cloud(grid, p["point_type"], altitude_m=p["altitude_m"])


def file_grid(p: dict):
    """The forecast of ``p["file"]`` as a GridWind (every epoch, the ``levels``, the ``region``), or an
    EnsembleWind of every member for an ensemble."""
    from evtol_wind_planner.weather.forecast import read_forecast, region_around

    region = [float(v) for v in p["region"]]
    if len(region) != 4:
        raise WindError(f"region: {region!r}; lat0, lat1, lon0, lon1 in degrees (NaN = about the centre)")
    half = 0.5 * p["grid_extent_m"]
    if any(math.isnan(v) for v in region):
        la, lo = p["center_lat_deg"], p["center_lon_deg"]
        box = None if math.isnan(la) or math.isnan(lo) else region_around((la, lo), half)
    else:
        box, half = tuple(region), None
    levels = [float(z) for z in p["levels"]]
    span = None
    if len(levels) == 1 and math.isnan(levels[0]):   # the file's own levels (the node knows no pad: all below)
        top = float(p["levels_top_m"])
        if not math.isfinite(top):
            raise WindError(f"levels_top_m: {top!r}; a finite height (m MSL)")
        levels, span = [float(p["altitude_m"])], (-math.inf, top)
    grid = read_forecast(p["file"], box, levels, p["grid_spacing_m"] / 1000.0,
                         half_size_m=half if box is None else None, name=p["file"], span_m=span)
    if grid.lat_deg.size > 201 or grid.lon_deg.size > 201:
        raise WindError(f"grid: {grid.lat_deg.size} x {grid.lon_deg.size} samples; at most 201 per axis "
                        f"(a smaller region or a coarser grid_spacing_m)")
    return grid


class WindFieldNode(Node):
    def __init__(self, **kwargs):
        super().__init__("wind_field_source", **kwargs)
        for name, (default, text) in PARAMS.items():
            self.declare_parameter(name, default, ParameterDescriptor(description=text))
        self._pub = self.create_publisher(PointCloud2, "wind_field", LATCHED)
        self._params = {n: self.get_parameter(n).value for n in PARAMS}
        self._cloud = build_cloud(self._params)  # a bad parameter file fails here, with the reason
        self.add_on_set_parameters_callback(self._on_set)
        self._pub.publish(self._cloud)
        self.get_logger().info(self._summary())
        self._republish = None

    def _summary(self) -> str:
        p = self._params
        what = p["file"] or p["field"]
        return (f"publishing {what}: {self._cloud.height * self._cloud.width} points "
                f"({self._cloud.height}x{self._cloud.width}, {p['grid_spacing_m']:g} m spacing, {p['point_type']})")

    def _on_set(self, params) -> SetParametersResult:
        new = dict(self._params)
        for q in params:
            if q.name in new:
                new[q.name] = q.value
        try:
            cloud = build_cloud(new)
        except (WindError, AdapterError, TypeError) as e:
            return SetParametersResult(successful=False, reason=str(e))
        self._params, self._cloud = new, cloud
        # publish after the parameter service has answered (and the new values are stored)
        if self._republish is not None:
            self._republish.cancel()
        self._republish = self.create_timer(0.0, self._publish_once)
        return SetParametersResult(successful=True)

    def _publish_once(self):
        if self._republish is not None:
            self._republish.cancel()
            self.destroy_timer(self._republish)
            self._republish = None
        self._pub.publish(self._cloud)
        self.get_logger().info(self._summary())


def main(args=None) -> int:
    return run_node("wind_field_source", WindFieldNode, args=args)


if __name__ == "__main__":
    sys.exit(main())
