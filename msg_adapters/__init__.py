"""Message adapters: the only code that knows ROS message layouts.

Each direction is a pure function (message in, core data out, or the reverse); none creates a node. Every
malformed message raises :class:`AdapterError` (a ``ValueError``) whose text names the field, the value and
what is allowed. The adapters import only the core's plain data (``wind``, ``mission``, ``result``,
``geodesy``) and the common_interfaces message classes.

Frames: ``wgs84`` is geodetic (x = longitude deg, y = latitude deg, z = altitude above MSL m); ``map`` is a
local ENU frame (x east, y north, z up, m) whose origin is announced as a sensor_msgs/NavSatFix.
"""

from .errors import AdapterError, GEODETIC_FRAME, ENU_FRAME

__all__ = ["AdapterError", "GEODETIC_FRAME", "ENU_FRAME"]
