"""The ``airspace`` topic: std_msgs/String holding a GeoJSON document <-> :class:`~evtol_wind_planner.airspace.Airspace`.

Why std_msgs/String: common_interfaces has no type for a polygon with a name, an altitude band and a time
window (geometry_msgs/Polygon has neither names nor a CRS; a MarkerArray is for display). A GeoJSON
FeatureCollection (RFC 7946, the file format of ``plan --airspace``, the README's "Airspace") carries all of
it, is what airspace tools export, and keeps one reader for files and messages.

Contract: ``data`` is one FeatureCollection (UTF-8 JSON); an empty ``features`` list clears the zones.
Publish it latched - durability TRANSIENT_LOCAL, reliability RELIABLE, depth 1 - so a planner started later
receives the current zones. A malformed document raises :class:`~msg_adapters.errors.AdapterError` naming
the feature (index and name), the field and the value; the whole message is then rejected (no zone is
dropped silently, the previous zones stay in force).
"""

from __future__ import annotations

import json

from std_msgs.msg import String

from evtol_wind_planner.airspace import Airspace, AirspaceError

from .errors import AdapterError

SOURCE = "airspace topic"


def string_to_airspace(msg: String, source: str = SOURCE) -> Airspace:
    """The zones of an ``airspace`` message (raises AdapterError)."""
    if not isinstance(msg, String):
        raise AdapterError(f"{source}: expected std_msgs/String, got {type(msg).__name__}")
    if not msg.data.strip():
        raise AdapterError(f"{source}: data is empty; send a GeoJSON FeatureCollection (no features: no zones)")
    try:
        return Airspace.from_geojson(msg.data, source)
    except AirspaceError as exc:
        raise AdapterError(str(exc)) from None


def airspace_to_string(airspace: Airspace) -> String:
    """The ``airspace`` message of a set of zones (ISO times become UNIX seconds)."""
    return String(data=json.dumps(airspace.to_geojson()))
