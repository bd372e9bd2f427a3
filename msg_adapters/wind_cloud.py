"""sensor_msgs/PointCloud2 <-> :class:`~evtol_wind_planner.wind.GridWind` (the ``wind_field`` topic).

Layout (the interface contract): an *organized* cloud, ``height`` = number of latitudes, ``width`` = number of
longitudes; point (row i, column j) is the sample at latitude i, longitude j. Fields ``latitude``,
``longitude`` (deg), ``wind_north``, ``wind_east`` (m/s, the direction the air moves toward) and optionally
``altitude`` (m above MSL; a single layer, checked for finiteness and otherwise informative), each
FLOAT32 or FLOAT64 with count 1, at any offsets; ``point_step``, ``row_step`` and ``is_bigendian`` are
honoured. ``header.stamp`` is the valid time (zero: none); ``header.frame_id`` is ``wgs84``.

No sensor_msgs_py: points are read and written with numpy structured dtypes built from the PointField list.
"""

from __future__ import annotations

import math

import numpy as np
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import Header

from evtol_wind_planner.wind import GridWind, WindError

from .errors import GEODETIC_FRAME, AdapterError
from .stamps import s_to_time, time_to_s

REQUIRED_FIELDS = ("latitude", "longitude", "wind_north", "wind_east")
OPTIONAL_FIELDS = ("altitude",)
_NUMPY_OF = {PointField.FLOAT32: "f4", PointField.FLOAT64: "f8"}
_DATATYPE_OF = {"float32": PointField.FLOAT32, "float64": PointField.FLOAT64}


def pack_points(columns: dict, datatype: str = "float64", *, offsets: dict | None = None,
                point_step: int | None = None, row_padding: int = 0, big_endian: bool = False,
                header: Header | None = None) -> PointCloud2:
    """An organized PointCloud2 from 2-D arrays of equal shape (height, width), one per field name.

    ``offsets`` (bytes, per field), ``point_step`` and ``row_padding`` (extra bytes per row) let callers
    produce any legal layout; by default fields are packed densely in the order given.
    """
    if datatype not in _DATATYPE_OF:
        raise AdapterError(f"datatype: {datatype!r} unsupported; one of {sorted(_DATATYPE_OF)}")
    names = list(columns)
    arrays = [np.asarray(columns[n], float) for n in names]
    shape = arrays[0].shape
    if len(shape) != 2 or any(a.shape != shape for a in arrays):
        raise AdapterError(f"columns: need 2-D arrays of one shape, got {[a.shape for a in arrays]}")
    size = 4 if datatype == "float32" else 8
    if offsets is None:
        offsets = {n: k * size for k, n in enumerate(names)}
    step = point_step if point_step is not None else max(offsets[n] for n in names) + size
    order = ">" if big_endian else "<"
    dtype = np.dtype({"names": names, "formats": [order + _NUMPY_OF[_DATATYPE_OF[datatype]]] * len(names),
                      "offsets": [offsets[n] for n in names], "itemsize": step})
    height, width = shape
    row_step = width * step + row_padding
    buf = np.zeros(height * row_step, np.uint8)
    rows = buf.reshape(height, row_step)[:, :width * step]
    pts = rows.reshape(-1).view(dtype).reshape(height, width) if row_padding == 0 else None
    if pts is None:
        for i in range(height):
            r = rows[i].view(dtype)
            for n, a in zip(names, arrays):
                r[n] = a[i]
    else:
        for n, a in zip(names, arrays):
            pts[n] = a
    msg = PointCloud2()
    msg.header = header if header is not None else Header(frame_id=GEODETIC_FRAME)
    msg.height, msg.width = height, width
    msg.fields = [PointField(name=n, offset=offsets[n], datatype=_DATATYPE_OF[datatype], count=1) for n in names]
    msg.is_bigendian = big_endian
    msg.point_step = step
    msg.row_step = row_step
    msg.data = buf.tobytes()
    msg.is_dense = True
    return msg


def grid_to_cloud(wind: GridWind, datatype: str = "float64", altitude_m: float | None = None,
                  frame_id: str = GEODETIC_FRAME) -> PointCloud2:
    """A single-epoch GridWind as the ``wind_field`` cloud; ``header.stamp`` = ``wind.valid_time_s`` (or 0)."""
    if wind.n_time != 1:
        raise AdapterError(f"wind: {wind.n_time} epochs; the wind_field cloud carries exactly one")
    lat, lon = np.meshgrid(wind.lat_deg, wind.lon_deg, indexing="ij")
    cols = {"latitude": lat, "longitude": lon, "wind_north": wind.wind_north_mps[0], "wind_east": wind.wind_east_mps[0]}
    if altitude_m is not None:
        cols["altitude"] = np.full(lat.shape, float(altitude_m))
    stamp = s_to_time(wind.valid_time_s) if wind.valid_time_s else s_to_time(0.0)
    return pack_points(cols, datatype, header=Header(stamp=stamp, frame_id=frame_id))


def unpack_points(msg: PointCloud2, names=REQUIRED_FIELDS, optional=OPTIONAL_FIELDS) -> dict:
    """Float64 arrays of shape (height, width) per field of an organized cloud; validates the layout."""
    if msg.height * msg.width == 0 or len(msg.data) == 0:
        raise AdapterError(f"empty cloud: height {msg.height} x width {msg.width}, {len(msg.data)} bytes of data; "
                           f"an organized grid needs at least 2 x 2 points")
    fields = {f.name: f for f in msg.fields}
    for n in names:
        if n not in fields:
            raise AdapterError(f"fields: missing field {n!r}; the cloud has {sorted(fields)} "
                               f"(required: {list(names)})")
    wanted = [n for n in (*names, *optional) if n in fields]
    if msg.height < 2 or msg.width < 2:
        raise AdapterError(f"height x width: {msg.height} x {msg.width}; an organized grid needs at least 2 "
                           f"latitudes (height) and 2 longitudes (width)")
    order = ">" if msg.is_bigendian else "<"
    formats = []
    for n in wanted:
        f = fields[n]
        if f.datatype not in _NUMPY_OF:
            raise AdapterError(f"fields.{n}.datatype: {f.datatype} unsupported; FLOAT32 ({PointField.FLOAT32}) "
                               f"or FLOAT64 ({PointField.FLOAT64})")
        if f.count != 1:
            raise AdapterError(f"fields.{n}.count: {f.count}; must be 1")
        size = 4 if f.datatype == PointField.FLOAT32 else 8
        if f.offset + size > msg.point_step:
            raise AdapterError(f"fields.{n}.offset: {f.offset} + {size} bytes exceeds point_step {msg.point_step}")
        formats.append(order + _NUMPY_OF[f.datatype])
    if msg.row_step < msg.width * msg.point_step:
        raise AdapterError(f"row_step: {msg.row_step} < width {msg.width} x point_step {msg.point_step}")
    data = np.frombuffer(bytes(msg.data), np.uint8)
    if data.size != msg.height * msg.row_step:
        raise AdapterError(f"data: {data.size} bytes, expected height {msg.height} x row_step {msg.row_step} "
                           f"= {msg.height * msg.row_step}")
    dtype = np.dtype({"names": wanted, "formats": formats, "offsets": [fields[n].offset for n in wanted],
                      "itemsize": msg.point_step})
    rows = data[:msg.height * msg.row_step].reshape(msg.height, msg.row_step)[:, :msg.width * msg.point_step]
    pts = np.ascontiguousarray(rows).reshape(-1).view(dtype).reshape(msg.height, msg.width)
    out = {}
    for n in wanted:
        a = pts[n].astype(float)
        bad = ~np.isfinite(a)
        if bad.any():
            i, j = np.argwhere(bad)[0]
            raise AdapterError(f"{n}: value {float(a[i, j])!r} at row {i}, column {j} is not finite")
        out[n] = a
    return out


def _axis(values: np.ndarray, along: int, name: str, float32: bool) -> np.ndarray:
    """The grid axis from a 2-D field that must be constant across ``1 - along`` and regular along ``along``."""
    v = np.moveaxis(values, along, 0)          # (n_axis, n_other)
    axis = np.array(v[:, 0], float)
    tol = (4 * np.finfo(np.float32).eps if float32 else 1e-12) * max(1.0, float(np.max(np.abs(axis))))
    dev = np.abs(v - axis[:, None])
    if dev.max() > tol:
        i, j = np.unravel_index(np.argmax(dev), dev.shape)
        where = f"row {i}, column {j}" if along == 0 else f"row {j}, column {i}"
        raise AdapterError(f"{name}: not a grid: value {float(v[i, j])!r} at {where} differs from {float(axis[i])!r} on the same "
                           f"{'row' if along == 0 else 'column'} (height = latitudes, width = longitudes)")
    d = np.diff(axis)
    if np.any(d <= 0):
        k = int(np.argmax(d <= 0))
        raise AdapterError(f"{name}: not a grid: {float(axis[k])!r} then {float(axis[k + 1])!r} at index {k + 1}; must increase "
                           f"strictly along the {'rows' if along == 0 else 'columns'}")
    regular = np.linspace(axis[0], axis[-1], axis.size)
    if np.max(np.abs(axis - regular)) > max(tol, 1e-9 * abs(d.mean())):
        k = int(np.argmax(np.abs(axis - regular)))
        raise AdapterError(f"{name}: not a regular grid: {float(axis[k])!r} at index {k}, expected {float(regular[k])!r} for "
                           f"even spacing")
    return axis if not float32 else regular


def cloud_to_grid(msg: PointCloud2, name: str = "wind_field") -> GridWind:
    """The GridWind of a ``wind_field`` cloud; raises AdapterError naming what is malformed."""
    if msg.header.frame_id != GEODETIC_FRAME:
        raise AdapterError(f"header.frame_id: {msg.header.frame_id!r}; the wind_field cloud must be in "
                           f"{GEODETIC_FRAME!r}")
    cols = unpack_points(msg)
    float32 = any(f.datatype == PointField.FLOAT32 for f in msg.fields if f.name in ("latitude", "longitude"))
    lat = _axis(cols["latitude"], 0, "latitude", float32)
    lon = _axis(cols["longitude"], 1, "longitude", float32)
    if lat[0] < -90 or lat[-1] > 90:
        raise AdapterError(f"latitude: {float(lat[0] if lat[0] < -90 else lat[-1])!r} deg outside [-90, 90]")
    if lon[0] < -180 or lon[-1] > 180:
        raise AdapterError(f"longitude: {float(lon[0] if lon[0] < -180 else lon[-1])!r} deg outside [-180, 180]")
    t = time_to_s(msg.header.stamp)
    try:
        return GridWind(lat, lon, cols["wind_north"], cols["wind_east"], valid_time_s=t if t > 0 else None,
                        name=name)
    except WindError as e:  # the core's check, restated in the adapter's terms
        raise AdapterError(f"wind_field: {e}") from e


def cloud_altitude_m(msg: PointCloud2) -> float | None:
    """The (single) altitude layer of a cloud, or None when it has no ``altitude`` field."""
    if not any(f.name == "altitude" for f in msg.fields):
        return None
    alt = unpack_points(msg)["altitude"]
    return float(np.mean(alt)) if math.isfinite(float(np.mean(alt))) else None
