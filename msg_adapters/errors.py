"""The adapters' one error type and the frame names of the interface."""

from __future__ import annotations

GEODETIC_FRAME = "wgs84"   # x = longitude (deg), y = latitude (deg), z = altitude above MSL (m)
ENU_FRAME = "map"          # local east-north-up (m) about the origin announced on ~/enu_origin


class AdapterError(ValueError):
    """A message is malformed; the message names the field, the value and what is allowed."""
