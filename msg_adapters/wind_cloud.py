"""sensor_msgs/PointCloud2 <-> :class:`~evtol_wind_planner.wind.GridWind` (the ``wind_field`` topic), or
:class:`~evtol_wind_planner.ensemble.EnsembleWind` for an ensemble forecast.

Layout (the interface contract). Every point is one sample: fields ``latitude``, ``longitude`` (deg),
``wind_north``, ``wind_east`` (m/s, the direction the air moves toward), optionally ``time`` (FLOAT64, UNIX
s UTC: the sample's valid time) and ``altitude`` (m above MSL); each FLOAT32 or FLOAT64 (``time``: FLOAT64
only, a FLOAT32 cannot hold a UNIX time to the second) with count 1, at any offsets; ``point_step``,
``row_step`` (>= width x point_step; the bytes between rows are padding), ``height`` (any, >= 1) and
``is_bigendian`` are honoured. The points must form a *full tensor grid* over (time, altitude, latitude,
longitude) in any order: every combination of the distinct values of the four axes exactly once. Latitude,
longitude and time must be evenly spaced (the core's spline and its linear blending in time need it);
altitude levels may have any spacing. A missing combination, a duplicate point or an axis that cannot be
made regular is rejected with an :class:`AdapterError` naming the field and the value. Without ``time``,
``header.stamp`` is the valid time (zero: none); with it the stamp is only the message's time.
``header.frame_id`` is ``wgs84``. More than one altitude gives a multi-level field
(:meth:`GridWind.at_altitude` picks the cruise level); a single altitude is informative
(:func:`cloud_altitude_m`).

Ensembles (issue 21): an optional ``member`` field holds each point's member number (the centre's: GRIB
``perturbationNumber``, control 0; an integer >= 0), FLOAT32 or FLOAT64 like the other fields (integers
are exact in both up to 2^24), or an integer type (INT8 .. UINT32). With it the points form a full tensor
grid over (member, time, altitude, latitude, longitude), in any order: every member has the same number
of points, on the same (time, altitude, latitude, longitude) grid. The cloud is then an
:class:`EnsembleWind` (of one member, too, when the field is present); without the field a GridWind, as
before. A member value that is not finite, not an integer or negative, or members of different point
counts or grids, are rejected naming the field, the value and where.

:func:`grid_to_cloud` writes one row per (member, time, altitude, latitude) and one column per longitude.
No sensor_msgs_py: points are read and written with numpy structured dtypes built from the PointField list,
vectorised (a 201 x 201 x 6-epoch cloud unpacks in milliseconds).
"""

from __future__ import annotations

import math

import numpy as np
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import Header

from evtol_wind_planner.ensemble import EnsembleWind
from evtol_wind_planner.wind import GridWind, WindError

from .errors import GEODETIC_FRAME, AdapterError
from .stamps import s_to_time, time_to_s

REQUIRED_FIELDS = ("latitude", "longitude", "wind_north", "wind_east")
OPTIONAL_FIELDS = ("altitude", "time", "member")
AXES = ("member", "time", "altitude", "latitude", "longitude")     # the grid's axes, outermost first
_NUMPY_OF = {PointField.FLOAT32: "f4", PointField.FLOAT64: "f8"}
# the member field may also be an integer type (its values are member numbers)
_INT_NUMPY_OF = {PointField.INT8: "i1", PointField.UINT8: "u1", PointField.INT16: "i2", PointField.UINT16: "u2",
                 PointField.INT32: "i4", PointField.UINT32: "u4"}
_DATATYPE_OF = {"float32": PointField.FLOAT32, "float64": PointField.FLOAT64}
_SIZE_OF = {PointField.FLOAT32: 4, PointField.FLOAT64: 8, PointField.INT8: 1, PointField.UINT8: 1,
            PointField.INT16: 2, PointField.UINT16: 2, PointField.INT32: 4, PointField.UINT32: 4}


def pack_points(columns: dict, datatype: str = "float64", *, offsets: dict | None = None,
                point_step: int | None = None, row_padding: int = 0, big_endian: bool = False,
                header: Header | None = None, datatypes: dict | None = None) -> PointCloud2:
    """A PointCloud2 from 2-D arrays of equal shape (height, width), one per field name.

    ``datatype`` for every field unless ``datatypes`` (name -> "float32"/"float64") says otherwise;
    ``offsets`` (bytes, per field), ``point_step`` and ``row_padding`` (extra bytes per row) let callers
    produce any legal layout; by default fields are packed densely in the order given.
    """
    types = {n: (datatypes or {}).get(n, datatype) for n in columns}
    for n, t in types.items():
        if t not in _DATATYPE_OF:
            raise AdapterError(f"datatype of {n}: {t!r} unsupported; one of {sorted(_DATATYPE_OF)}")
    names = list(columns)
    arrays = [np.asarray(columns[n], float) for n in names]
    shape = arrays[0].shape
    if len(shape) != 2 or any(a.shape != shape for a in arrays):
        raise AdapterError(f"columns: need 2-D arrays of one shape, got {[a.shape for a in arrays]}")
    sizes = {n: _SIZE_OF[_DATATYPE_OF[types[n]]] for n in names}
    if offsets is None:
        offsets, o = {}, 0
        for n in names:
            offsets[n] = o
            o += sizes[n]
    step = point_step if point_step is not None else max(offsets[n] + sizes[n] for n in names)
    order = ">" if big_endian else "<"
    dtype = np.dtype({"names": names, "formats": [order + _NUMPY_OF[_DATATYPE_OF[types[n]]] for n in names],
                      "offsets": [offsets[n] for n in names], "itemsize": step})
    height, width = shape
    row_step = width * step + row_padding
    pts = np.zeros(height, np.dtype([("p", dtype, (width,)), ("pad", np.uint8, (row_padding,))])
                   if row_padding else np.dtype((dtype, (width,))))
    rows = pts["p"] if row_padding else pts
    for n, a in zip(names, arrays):
        rows[n] = a
    msg = PointCloud2()
    msg.header = header if header is not None else Header(frame_id=GEODETIC_FRAME)
    msg.height, msg.width = height, width
    msg.fields = [PointField(name=n, offset=offsets[n], datatype=_DATATYPE_OF[types[n]], count=1) for n in names]
    msg.is_bigendian = big_endian
    msg.point_step = step
    msg.row_step = row_step
    msg.data = pts.tobytes()
    msg.is_dense = True
    return msg


def grid_to_cloud(wind: GridWind | EnsembleWind, datatype: str = "float64", altitude_m: float | None = None,
                  frame_id: str = GEODETIC_FRAME, stamp_s: float | None = None) -> PointCloud2:
    """A GridWind (any epochs and levels) - or an EnsembleWind of such members - as the ``wind_field`` cloud.

    A single epoch: no ``time`` field, ``header.stamp`` = ``wind.valid_time_s`` (or 0). Several epochs: a
    FLOAT64 ``time`` field and ``header.stamp`` = ``stamp_s`` (default: the first epoch). ``altitude``: the
    field's levels, or the single ``altitude_m`` given. An EnsembleWind adds a ``member`` field (its member
    numbers, in ``datatype`` as ``altitude``). Rows: ([member,] time, altitude, latitude); columns: longitude.
    """
    ensemble = isinstance(wind, EnsembleWind)
    fields = wind.members if ensemble else (wind,)
    ref = fields[0]
    n_t, n_lat, n_lon = ref.shape
    levels = ref.levels_m if ref.levels_m is not None else (
        None if altitude_m is None else np.array([float(altitude_m)]))
    n_z = 1 if levels is None else levels.size
    n_m = len(fields)
    shape5 = (n_m, n_t, n_z, n_lat, n_lon)
    rows = n_m * n_t * n_z * n_lat
    wn = np.stack([f.wind_north_mps.reshape(shape5[1:]) for f in fields])
    we = np.stack([f.wind_east_mps.reshape(shape5[1:]) for f in fields])
    axis = lambda a, k: np.broadcast_to(np.reshape(a, [-1 if i == k else 1 for i in range(5)]), shape5).reshape(rows, n_lon)  # noqa: E731
    cols = {"latitude": axis(ref.lat_deg, 3), "longitude": axis(ref.lon_deg, 4),
            "wind_north": wn.reshape(rows, n_lon), "wind_east": we.reshape(rows, n_lon)}
    if levels is not None:
        cols["altitude"] = axis(levels, 2)
    types = {}
    if n_t > 1:
        cols["time"] = axis(ref.times_s, 1)
        types["time"] = "float64"
        stamp = s_to_time(float(ref.times_s[0]) if stamp_s is None else stamp_s)
    else:
        stamp = s_to_time(ref.valid_time_s) if ref.valid_time_s else s_to_time(0.0)
    if ensemble:
        cols["member"] = axis(np.asarray(wind.numbers, float), 0)
    return pack_points(cols, datatype, header=Header(stamp=stamp, frame_id=frame_id), datatypes=types)


def unpack_points(msg: PointCloud2, names=REQUIRED_FIELDS, optional=OPTIONAL_FIELDS) -> dict:
    """Float64 arrays of shape (height, width) per field of a cloud; validates the layout."""
    if msg.height * msg.width == 0 or len(msg.data) == 0:
        raise AdapterError(f"empty cloud: height {msg.height} x width {msg.width}, {len(msg.data)} bytes of data; "
                           f"a grid needs at least 2 x 2 points")
    fields = {f.name: f for f in msg.fields}
    for n in names:
        if n not in fields:
            raise AdapterError(f"fields: missing field {n!r}; the cloud has {sorted(fields)} "
                               f"(required: {list(names)})")
    wanted = [n for n in (*names, *optional) if n in fields]
    order = ">" if msg.is_bigendian else "<"
    formats = []
    for n in wanted:
        f = fields[n]
        if n == "member" and f.datatype in _INT_NUMPY_OF:
            formats.append(order + _INT_NUMPY_OF[f.datatype])
        elif f.datatype not in _NUMPY_OF:
            extra = ", or an integer type (INT8 .. UINT32)" if n == "member" else ""
            raise AdapterError(f"fields.{n}.datatype: {f.datatype} unsupported; FLOAT32 ({PointField.FLOAT32}) "
                               f"or FLOAT64 ({PointField.FLOAT64}){extra}")
        else:
            formats.append(order + _NUMPY_OF[f.datatype])
        if n == "time" and f.datatype != PointField.FLOAT64:
            raise AdapterError(f"fields.time.datatype: {f.datatype}; the time field must be FLOAT64 "
                               f"({PointField.FLOAT64}): a FLOAT32 cannot hold UNIX seconds")
        if f.count != 1:
            raise AdapterError(f"fields.{n}.count: {f.count}; must be 1")
        size = _SIZE_OF[f.datatype]
        if f.offset + size > msg.point_step:
            raise AdapterError(f"fields.{n}.offset: {f.offset} + {size} bytes exceeds point_step {msg.point_step}")
    if msg.row_step < msg.width * msg.point_step:
        raise AdapterError(f"row_step: {msg.row_step} < width {msg.width} x point_step {msg.point_step}")
    data = msg.data
    data = data if isinstance(data, (bytes, bytearray, memoryview)) else bytes(data)
    n_bytes = len(data)
    if n_bytes != msg.height * msg.row_step:
        raise AdapterError(f"data: {n_bytes} bytes, expected height {msg.height} x row_step {msg.row_step} "
                           f"= {msg.height * msg.row_step}")
    dtype = np.dtype({"names": wanted, "formats": formats, "offsets": [fields[n].offset for n in wanted],
                      "itemsize": msg.point_step})
    row = np.dtype({"names": ["p"], "formats": [(dtype, (msg.width,))], "offsets": [0], "itemsize": msg.row_step})
    pts = np.frombuffer(data, row, count=msg.height)["p"]      # (height, width), a view: no copy of the bytes
    out = {}
    for n in wanted:
        a = pts[n].astype(float)
        bad = ~np.isfinite(a)
        if bad.any():
            i, j = np.argwhere(bad)[0]
            why = "; every point needs its member number" if n == "member" else ""
            raise AdapterError(f"{n}: value {float(a[i, j])!r} at row {i}, column {j} is not finite{why}")
        out[n] = a
    return out


def _distinct(values: np.ndarray, name: str, tol: float) -> np.ndarray:
    """The distinct values of one coordinate (ascending), equal within ``tol`` merged."""
    import pandas as pd  # a hash-based unique: O(n), where np.unique sorts all points

    u = np.sort(pd.unique(values.ravel()))
    if u.size > 1:
        keep = np.concatenate([[True], np.diff(u) > tol])
        u = u[keep]
    return u


def _index(values: np.ndarray, axis: np.ndarray, tol: float) -> np.ndarray:
    """Each value's index on ``axis`` (the nearest distinct value)."""
    if axis.size == 1:
        return np.zeros(values.size, np.int64)
    i = np.clip(np.searchsorted(axis, values, side="left"), 1, axis.size - 1)
    i = np.where(np.abs(values - axis[i - 1]) <= np.abs(values - axis[i]), i - 1, i)
    return i


def _regular(axis: np.ndarray, name: str, tol: float, snap: bool) -> np.ndarray:
    if axis.size < 2:
        return axis
    d = np.diff(axis)
    regular = np.linspace(axis[0], axis[-1], axis.size)
    if np.max(np.abs(axis - regular)) > max(tol, 1e-9 * abs(d.mean())):
        k = int(np.argmax(np.abs(axis - regular)))
        raise AdapterError(f"{name}: not a regular grid: {float(axis[k])!r} at index {k}, expected {float(regular[k])!r} "
                           f"for even spacing ({axis.size} distinct values from {float(axis[0])!r} to "
                           f"{float(axis[-1])!r})")
    return regular if snap else axis


def _where(cols: dict, k: int, width: int) -> str:
    return f"row {k // width}, column {k % width} (" + ", ".join(
        f"{n} {_value(n, cols[n].ravel()[k])}" for n in AXES if n in cols) + ")"


def _value(name: str, v) -> str:
    return str(int(v)) if name == "member" else repr(float(v))


def _members(cols: dict, width: int) -> np.ndarray:
    """The member numbers of the points (int64), checked: integers >= 0."""
    m = cols["member"].ravel()
    bad = (m != np.round(m)) | (m < 0)
    if bad.any():
        k = int(np.argmax(bad))
        raise AdapterError(f"member: value {float(m[k])!r} at row {k // width}, column {k % width} is not a member "
                           f"number (an integer >= 0)")
    return m.astype(np.int64)


def cloud_to_grid(msg: PointCloud2, name: str = "wind_field", *, max_wind_grid_points: int | None = None,
                  max_wind_cloud_points: int | None = None) -> GridWind | EnsembleWind:
    """The GridWind of a ``wind_field`` cloud (several epochs and levels allowed) - an EnsembleWind when it
    has a ``member`` field; raises AdapterError naming what is malformed.

    Size bounds (None: none; the planner node's parameters of the same names): ``max_wind_cloud_points``
    bounds all the points of the cloud (height x width: every member, epoch and level), checked before
    anything is unpacked; ``max_wind_grid_points`` bounds the horizontal grid (latitudes x longitudes; the
    members and epochs do not count), checked once the axes are known, before the field is assembled."""
    if msg.header.frame_id != GEODETIC_FRAME:
        raise AdapterError(f"header.frame_id: {msg.header.frame_id!r}; the wind_field cloud must be in "
                           f"{GEODETIC_FRAME!r}")
    n_cloud = int(msg.height) * int(msg.width)
    if max_wind_cloud_points is not None and n_cloud > max_wind_cloud_points:
        raise AdapterError(f"height x width: {msg.height} x {msg.width} = {n_cloud} points exceeds "
                           f"max_wind_cloud_points {max_wind_cloud_points}")
    cols = unpack_points(msg)
    f32 = {f.name for f in msg.fields if f.datatype == PointField.FLOAT32}
    axes, idx = {}, {}
    if "member" in cols:
        m = _members(cols, msg.width)
        axes["member"], inverse, counts_m = np.unique(m, return_inverse=True, return_counts=True)
        idx["member"] = inverse.ravel()
        if counts_m.min() != counts_m.max():
            lo, hi = int(np.argmin(counts_m)), int(np.argmax(counts_m))
            raise AdapterError(f"points: member {int(axes['member'][lo])} has {int(counts_m[lo])} points but member "
                               f"{int(axes['member'][hi])} has {int(counts_m[hi])}; every member needs the same "
                               f"(time, altitude, latitude, longitude) grid")
    for n in ("time", "altitude", "latitude", "longitude"):
        if n not in cols:
            continue
        v = cols[n].ravel()
        scale = max(1.0, float(np.max(np.abs(v))))
        tol = (4 * np.finfo(np.float32).eps if n in f32 else 1e-12) * scale
        axes[n] = _distinct(v, n, tol)
        idx[n] = _index(v, axes[n], tol)
    shape = tuple(axes[n].size if n in axes else 1 for n in AXES)
    n_lat, n_lon = shape[3], shape[4]
    if max_wind_grid_points is not None and n_lat * n_lon > max_wind_grid_points:
        raise AdapterError(f"latitude x longitude: {n_lat} x {n_lon} = {n_lat * n_lon} points "
                           f"exceeds max_wind_grid_points {max_wind_grid_points}")
    n_pts = cols["latitude"].size
    lin = np.zeros(n_pts, np.int64)
    for n, size in zip(AXES, shape):
        lin = lin * size + (idx[n] if n in idx else 0)
    total = int(np.prod(shape))
    counts = np.bincount(lin, minlength=total)
    dims = " x ".join(f"{s} {dict(time='epochs', member='members').get(n, n)}" for s, n in zip(shape, AXES)
                      if n in axes)
    if counts.max() > 1:
        k = int(np.argmax(counts > 1))
        first = np.flatnonzero(lin == k)[:2]
        raise AdapterError(f"points: not a tensor grid: duplicate point at {_where(cols, int(first[1]), msg.width)}, "
                           f"the same as at {_where(cols, int(first[0]), msg.width)} (axes: {dims})")
    if total != n_pts or counts.min() == 0:
        k = int(np.argmin(counts))
        at = np.unravel_index(k, shape)
        missing = ", ".join(f"{n} {_value(n, axes[n][i])}" for n, i in zip(AXES, at) if n in axes)
        raise AdapterError(f"points: not a full tensor grid: {n_pts} points for the {dims} combinations of the "
                           f"distinct values ({total}); no point at {missing}")
    if n_lat < 2 or n_lon < 2:
        raise AdapterError(f"points: {n_lat} latitude(s) x {n_lon} longitude(s); a grid needs at least 2 of each")
    lat = _regular(axes["latitude"], "latitude", (4 * np.finfo(np.float32).eps if "latitude" in f32 else 1e-12)
                   * max(1.0, float(np.max(np.abs(axes["latitude"])))), "latitude" in f32)
    lon = _regular(axes["longitude"], "longitude", (4 * np.finfo(np.float32).eps if "longitude" in f32 else 1e-12)
                   * max(1.0, float(np.max(np.abs(axes["longitude"])))), "longitude" in f32)
    if lat[0] < -90 or lat[-1] > 90:
        raise AdapterError(f"latitude: {float(lat[0] if lat[0] < -90 else lat[-1])!r} deg outside [-90, 90]")
    if lon[0] < -180 or lon[-1] > 180:
        raise AdapterError(f"longitude: {float(lon[0] if lon[0] < -180 else lon[-1])!r} deg outside [-180, 180]")
    times = None
    if "time" in axes:
        times = _regular(axes["time"], "time", 1e-3, False)
        if times[0] <= 0:
            raise AdapterError(f"time: {float(times[0])!r} s; valid times are UNIX seconds (> 0)")
    order = np.empty(total, np.int64)
    order[lin] = np.arange(n_pts)
    wn = cols["wind_north"].ravel()[order].reshape(shape)
    we = cols["wind_east"].ravel()[order].reshape(shape)
    levels = axes["altitude"] if "altitude" in axes and axes["altitude"].size > 1 else None
    if levels is None:
        wn, we = wn[:, :, 0], we[:, :, 0]
    stamp = time_to_s(msg.header.stamp)
    valid = None
    if times is None:
        valid = stamp if stamp > 0 else None
    elif times.size == 1:
        valid, times = float(times[0]), None

    def grid(k: int, label: str) -> GridWind:
        a, b = wn[k], we[k]
        return GridWind(lat, lon, a if a.shape[0] > 1 else a[0], b if b.shape[0] > 1 else b[0], times_s=times,
                        valid_time_s=valid, name=label, levels_m=levels)
    try:
        if "member" not in axes:
            return grid(0, name)
        numbers = tuple(int(n) for n in axes["member"])
        return EnsembleWind(tuple(grid(k, f"{name} member {n}") for k, n in enumerate(numbers)), numbers, name=name)
    except WindError as e:  # the core's check, restated in the adapter's terms
        raise AdapterError(f"wind_field: {e}") from e


def cloud_altitude_m(msg: PointCloud2) -> float | None:
    """The (single) altitude layer of a cloud, or None when it has no ``altitude`` field (or several)."""
    if not any(f.name == "altitude" for f in msg.fields):
        return None
    alt = unpack_points(msg)["altitude"]
    if np.ptp(alt) > 1e-3 * max(1.0, abs(float(np.mean(alt)))):
        return None
    return float(np.mean(alt)) if math.isfinite(float(np.mean(alt))) else None
