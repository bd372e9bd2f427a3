"""4-D wind_field clouds (time, altitude, latitude, longitude), written and read by an encoder/decoder
written HERE with numpy strided views - not the product's pack_points - in layouts the product's packer
never generates: both endiannesses, padding between fields, row_step > width * point_step, height > 1,
mixed float32/float64, any point order. Issue 13: round trips must not pack with the product's own packer."""

import math

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import Header

from evtol_wind_planner.wind import GridWind
from msg_adapters import AdapterError
from msg_adapters.wind_cloud import cloud_to_grid, grid_to_cloud

T0 = 1_737_000_000.0   # 2025-01-16 03:20 UTC
AXES = {"time": T0 + 3600.0 * np.arange(3), "altitude": np.array([150.0, 450.0, 1000.0]),
        "latitude": 40.0 + 0.05 * np.arange(5), "longitude": -74.3 + 0.0625 * np.arange(6)}


def truth(seed=0):
    """Winds on the 4-D grid, (time, altitude, lat, lon): a known, non-separable function plus noise."""
    rng = np.random.default_rng(seed)
    t, z, la, lo = np.meshgrid(*AXES.values(), indexing="ij")
    wn = 3.0 + 0.002 * (t - T0) / 3.6 + 0.01 * z + 20 * (la - 40) * (lo + 74) + rng.normal(0, 0.1, t.shape)
    we = -5.0 + 0.004 * z - 30 * (la - 40) + rng.normal(0, 0.1, t.shape)
    return t, z, la, lo, wn, we


def encode(columns, types, height, width, *, big=False, gap=0, row_pad=0, stamp_s=0.0):
    """An independent PointCloud2 encoder: ``columns`` name -> 1-D values (height * width points in
    order), ``types`` name -> 'f4' | 'f8'; ``gap`` bytes of padding after every field; ``row_pad`` bytes
    after every row. Each field is written through a strided numpy view onto the byte buffer."""
    e = ">" if big else "<"
    offsets, o = {}, 0
    for n in columns:
        offsets[n] = o
        o += int(types[n][1]) + gap
    point_step = o
    row_step = width * point_step + row_pad
    buf = bytearray(height * row_step)
    for n, v in columns.items():
        view = np.ndarray((height, width), e + types[n], buffer=buf, offset=offsets[n], strides=(row_step, point_step))
        view[...] = np.asarray(v, float).reshape(height, width)
    dt = {"f4": PointField.FLOAT32, "f8": PointField.FLOAT64}
    sec = int(stamp_s)
    return PointCloud2(header=Header(frame_id="wgs84", stamp=Time(sec=sec, nanosec=int(round((stamp_s - sec) * 1e9)))),
                       height=height, width=width, is_bigendian=big, point_step=point_step, row_step=row_step,
                       fields=[PointField(name=n, offset=offsets[n], datatype=dt[types[n]], count=1) for n in columns],
                       data=bytes(buf), is_dense=True)


def decode(msg, name):
    """An independent reader of one field (strided view), for checking the product's writer."""
    f = {x.name: x for x in msg.fields}[name]
    code = {PointField.FLOAT32: "f4", PointField.FLOAT64: "f8"}[f.datatype]
    return np.ndarray((msg.height, msg.width), (">" if msg.is_bigendian else "<") + code, buffer=bytes(msg.data),
                      offset=f.offset, strides=(msg.row_step, msg.point_step)).astype(float).ravel()


def points(order_seed=None, drop=None, duplicate=None):
    t, z, la, lo, wn, we = truth()
    cols = {"wind_east": we.ravel(), "altitude": z.ravel(), "latitude": la.ravel(), "time": t.ravel(),
            "wind_north": wn.ravel(), "longitude": lo.ravel()}
    n = wn.size
    perm = np.arange(n) if order_seed is None else np.random.default_rng(order_seed).permutation(n)
    if drop is not None:
        perm = np.delete(perm, drop)
    if duplicate is not None:
        perm = np.concatenate([perm, [perm[duplicate]]])
    return {k: v[perm] for k, v in cols.items()}


@pytest.mark.parametrize("big", [False, True])
@pytest.mark.parametrize("coord", ["f4", "f8"])
@pytest.mark.parametrize("height, gap, row_pad", [(1, 0, 0), (18, 4, 12), (90, 2, 3), (270, 0, 7)])
def test_shuffled_4d_cloud_in_foreign_layouts_round_trips(big, coord, height, gap, row_pad):
    cols = points(order_seed=height)
    types = {"wind_east": "f8", "altitude": coord, "latitude": coord, "time": "f8", "wind_north": "f4",
             "longitude": coord}
    width = cols["time"].size // height
    g = cloud_to_grid(encode(cols, types, height, width, big=big, gap=gap, row_pad=row_pad))
    t, z, la, lo, wn, we = truth()
    np.testing.assert_array_equal(g.times_s, AXES["time"])
    tol = 1e-4 if coord == "f4" else 0.0   # float32 degrees: ~4e-6 deg quantisation (and the axis is snapped)
    np.testing.assert_allclose(g.lat_deg, AXES["latitude"], rtol=0, atol=tol)
    np.testing.assert_allclose(g.lon_deg, AXES["longitude"], rtol=0, atol=tol)
    np.testing.assert_allclose(g.levels_m, AXES["altitude"], rtol=0, atol=1e-4 if coord == "f4" else 0.0)
    assert g.wind_north_mps.shape == (3, 3, 5, 6)
    np.testing.assert_array_equal(g.wind_east_mps, we)                                   # FLOAT64: exact
    np.testing.assert_array_equal(g.wind_north_mps, wn.astype(np.float32).astype(float))  # FLOAT32: its rounding


def test_the_products_4d_cloud_reads_back_with_an_independent_decoder():
    t, z, la, lo, wn, we = truth(1)
    g = GridWind(AXES["latitude"], AXES["longitude"], wn, we, times_s=AXES["time"], levels_m=AXES["altitude"])
    m = grid_to_cloud(g, "float32")
    assert {f.name: f.datatype for f in m.fields}["time"] == PointField.FLOAT64
    got = {n: decode(m, n) for n in ("time", "altitude", "latitude", "longitude", "wind_north", "wind_east")}
    # every point carries the wind of its own (time, altitude, lat, lon), looked up here by value
    it = np.searchsorted(AXES["time"], got["time"])
    iz = np.searchsorted(AXES["altitude"], got["altitude"] - 1e-3)
    ia = np.argmin(np.abs(got["latitude"][:, None] - AXES["latitude"][None]), axis=1)
    io = np.argmin(np.abs(got["longitude"][:, None] - AXES["longitude"][None]), axis=1)
    assert len(set(zip(it, iz, ia, io))) == wn.size                        # a full grid, each point once
    np.testing.assert_allclose(got["wind_north"], wn[it, iz, ia, io], rtol=1e-6)
    np.testing.assert_allclose(got["wind_east"], we[it, iz, ia, io], rtol=1e-6)
    assert m.header.stamp.sec == int(T0)


def test_without_time_the_stamp_is_the_valid_time_and_one_time_value_is_one_epoch():
    cols = points()
    keep = cols["time"] == T0
    one = {k: v[keep] for k, v in cols.items()}
    no_time = {k: v for k, v in one.items() if k != "time"}
    types = {k: "f8" for k in one}
    g = cloud_to_grid(encode(no_time, types, 9, one["time"].size // 9, stamp_s=1_700_000_000.5))
    assert g.n_time == 1 and g.valid_time_s == pytest.approx(1_700_000_000.5, abs=1e-6)
    g = cloud_to_grid(encode(one, types, 9, one["time"].size // 9))
    assert g.n_time == 1 and g.valid_time_s == T0


def test_cruise_level_is_linear_in_height_and_clamped():
    t, z, la, lo, wn, we = truth(2)
    g = cloud_to_grid(encode(points(), {k: "f8" for k in points()}, 10, 27))
    w = (487.68 - 450.0) / (1000.0 - 450.0)    # the cruise altitude between the 450 m and 1000 m levels
    h = g.at_altitude(487.68)
    t, z, la, lo, wn, we = truth()
    np.testing.assert_allclose(h.wind_north_mps, (1 - w) * wn[:, 1] + w * wn[:, 2], rtol=1e-14)
    assert h.levels_used_m() == (450.0, 1000.0) and h.levels_m is None
    np.testing.assert_array_equal(g.at_altitude(50.0).wind_east_mps, we[:, 0])      # below the lowest: held
    np.testing.assert_array_equal(g.at_altitude(5000.0).wind_east_mps, we[:, 2])    # above the highest: held


# -- rejections: each names the field and the value ---------------------------------------------------
def _reject(cols, pattern, types=None, height=10):
    types = types or {k: "f8" for k in cols}
    width = cols["latitude"].size // height
    n = height * width
    with pytest.raises(AdapterError, match=pattern):
        cloud_to_grid(encode({k: v[:n] for k, v in cols.items()}, types, height, width))


def test_a_missing_combination_is_named():
    cols = points(order_seed=3)
    gone = {k: float(v[5]) for k, v in cols.items()}
    cols = points(order_seed=3, drop=5)
    cols = {k: np.concatenate([v, v[:1]]) for k, v in cols.items()}   # keep the count: one point twice instead
    with pytest.raises(AdapterError, match="duplicate point"):
        cloud_to_grid(encode(cols, {k: "f8" for k in cols}, 10, 27))
    cols = points(order_seed=3, drop=5)
    with pytest.raises(AdapterError, match=rf"no point at time {gone['time']!r}, altitude {gone['altitude']!r}, "
                                           rf"latitude {gone['latitude']!r}, longitude {gone['longitude']!r}".replace(".", r"\.")):
        cloud_to_grid(encode(cols, {k: "f8" for k in cols}, 1, 269))


def test_a_duplicate_point_is_named():
    cols = points(order_seed=4, duplicate=7)
    with pytest.raises(AdapterError, match=r"duplicate point at row 0, column 270 \(time "):
        cloud_to_grid(encode(cols, {k: "f8" for k in cols}, 1, 271))


def test_irregular_epochs_are_rejected():
    cols = points()
    cols["time"] = np.where(cols["time"] == T0 + 7200.0, T0 + 9000.0, cols["time"])
    _reject(cols, r"time: not a regular grid: 1737003600\.0 at index 1, expected 1737004500\.0")


def test_irregular_latitudes_are_rejected():
    cols = points()
    cols["latitude"] = np.where(np.isclose(cols["latitude"], 40.1), 40.12, cols["latitude"])
    _reject(cols, r"latitude: not a regular grid: 40\.12 at index 2")


def test_float32_time_is_rejected():
    cols = points()
    _reject(cols, r"fields\.time\.datatype: 7; the time field must be FLOAT64",
            types={**{k: "f8" for k in cols}, "time": "f4"})


def test_unpacking_is_vectorised_on_a_large_cloud():
    # 201 x 201 x 6 epochs shuffled: a functional check that the big case decodes right (its speed is
    # measured in benchmarks/bench_plan.py, cloud_unpack_ms)
    lat = 40 + 0.01 * np.arange(201)
    lon = -75 + 0.01 * np.arange(201)
    tt = T0 + 3600.0 * np.arange(6)
    T, LA, LO = np.meshgrid(tt, lat, lon, indexing="ij")
    wn = np.sin(LA) * (T - T0) / 3600.0
    perm = np.random.default_rng(0).permutation(T.size)
    cols = {"latitude": LA.ravel()[perm], "longitude": LO.ravel()[perm], "time": T.ravel()[perm],
            "wind_north": wn.ravel()[perm], "wind_east": -wn.ravel()[perm]}
    g = cloud_to_grid(encode(cols, {k: "f8" for k in cols}, 201, 1206))
    assert g.shape == (6, 201, 201)
    np.testing.assert_array_equal(g.wind_north_mps, wn)
    assert math.isclose(g.lon_deg[-1], -73.0, abs_tol=1e-9)
