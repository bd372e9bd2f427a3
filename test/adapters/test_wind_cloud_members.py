"""Ensemble wind_field clouds (issue 21): the optional ``member`` point field. Clouds are written and read by
an encoder/decoder written HERE (numpy strided views onto the byte buffer), not the product's pack_points,
in layouts the product's packer never generates (both endiannesses, padding, integer member fields, any
point order); the truth is the 5-D (member, time, altitude, lat, lon) winds built here."""

import numpy as np
import pytest
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import Header

from evtol_wind_planner.ensemble import EnsembleWind
from evtol_wind_planner.wind import GridWind
from msg_adapters import AdapterError
from msg_adapters.wind_cloud import cloud_to_grid, grid_to_cloud

T0 = 1_737_000_000.0
NUMBERS = np.array([0, 1, 2, 5, 13])
AXES = {"member": NUMBERS, "time": T0 + 10800.0 * np.arange(3), "altitude": np.array([150.0, 500.0]),
        "latitude": 40.0 + 0.05 * np.arange(4), "longitude": -74.3 + 0.0625 * np.arange(5)}
CODE = {"f4": PointField.FLOAT32, "f8": PointField.FLOAT64, "i1": PointField.INT8, "u1": PointField.UINT8,
        "i2": PointField.INT16, "u2": PointField.UINT16, "i4": PointField.INT32, "u4": PointField.UINT32}


def truth(seed=0):
    rng = np.random.default_rng(seed)
    m, t, z, la, lo = np.meshgrid(*AXES.values(), indexing="ij")
    wn = 2.0 - 0.7 * m + 0.001 * (t - T0) / 3.6 + 0.01 * z + 20 * (la - 40) * (lo + 74) + rng.normal(0, 0.1, m.shape)
    we = -5.0 + 0.3 * m * (la - 40) + 0.004 * z + rng.normal(0, 0.1, m.shape)
    return m, t, z, la, lo, wn, we


def encode(columns, types, height, width, *, big=False, gap=0, row_pad=0):
    """PointCloud2 from ``columns`` name -> 1-D values (height * width points, in order) and ``types`` name ->
    numpy code ('f4', 'f8', 'i4', 'u2', ...); ``gap`` bytes after every field, ``row_pad`` after every row."""
    e = ">" if big else "<"
    offsets, o = {}, 0
    for n in columns:
        offsets[n] = o
        o += np.dtype(types[n]).itemsize + gap
    point_step, row_step = o, width * o + row_pad
    buf = bytearray(height * row_step)
    for n, v in columns.items():
        view = np.ndarray((height, width), e + types[n], buffer=buf, offset=offsets[n], strides=(row_step, point_step))
        view[...] = np.asarray(v).reshape(height, width)
    return PointCloud2(header=Header(frame_id="wgs84"), height=height, width=width, is_bigendian=big,
                       point_step=point_step, row_step=row_step, is_dense=True, data=bytes(buf),
                       fields=[PointField(name=n, offset=offsets[n], datatype=CODE[types[n]], count=1) for n in columns])


def decode(msg, name):
    f = {x.name: x for x in msg.fields}[name]
    code = {v: k for k, v in CODE.items()}[f.datatype]
    return np.ndarray((msg.height, msg.width), (">" if msg.is_bigendian else "<") + code, buffer=bytes(msg.data),
                      offset=f.offset, strides=(msg.row_step, msg.point_step)).astype(float).ravel()


def points(seed=None, keep=None):
    m, t, z, la, lo, wn, we = truth()
    cols = {"wind_north": wn, "member": m, "longitude": lo, "time": t, "altitude": z, "latitude": la, "wind_east": we}
    cols = {k: v.ravel() for k, v in cols.items()}
    perm = np.arange(m.size) if seed is None else np.random.default_rng(seed).permutation(m.size)
    if keep is not None:
        perm = perm[keep(cols, perm)]
    return {k: v[perm] for k, v in cols.items()}


def _types(member="f8", coord="f8"):
    return {"wind_north": "f4", "member": member, "longitude": coord, "time": "f8", "altitude": coord,
            "latitude": coord, "wind_east": "f8"}


@pytest.mark.parametrize("member_type", ["f4", "f8", "i4", "u1", "u2"])
@pytest.mark.parametrize("big, height, gap, row_pad", [(False, 1, 0, 0), (True, 30, 2, 5), (False, 50, 4, 3)])
def test_shuffled_ensemble_cloud_round_trips(member_type, big, height, gap, row_pad):
    cols = points(seed=height)
    msg = encode(cols, _types(member_type), height, cols["member"].size // height, big=big, gap=gap, row_pad=row_pad)
    ens = cloud_to_grid(msg, name="wf")
    m, t, z, la, lo, wn, we = truth()
    assert isinstance(ens, EnsembleWind) and ens.numbers == tuple(NUMBERS) and ens.control_index == 0
    assert ens.name == "wf" and ens.member(3).name == "wf member 5"
    np.testing.assert_array_equal(ens.epochs_s, AXES["time"])
    np.testing.assert_array_equal(ens.levels_m, AXES["altitude"])
    for k in range(NUMBERS.size):
        np.testing.assert_array_equal(ens.member(k).wind_east_mps, we[k])                                # FLOAT64
        np.testing.assert_array_equal(ens.member(k).wind_north_mps, wn[k].astype(np.float32).astype(float))  # FLOAT32


@pytest.mark.parametrize("datatype", ["float32", "float64"])
def test_the_products_ensemble_cloud_reads_back_with_an_independent_decoder(datatype):
    m, t, z, la, lo, wn, we = truth(1)
    members = tuple(GridWind(AXES["latitude"], AXES["longitude"], wn[k], we[k], times_s=AXES["time"],
                             levels_m=AXES["altitude"]) for k in range(NUMBERS.size))
    msg = grid_to_cloud(EnsembleWind(members, tuple(NUMBERS)), datatype)
    types = {f.name: f.datatype for f in msg.fields}
    assert types["member"] == types["altitude"] == CODE["f4" if datatype == "float32" else "f8"]
    assert types["time"] == PointField.FLOAT64
    assert msg.height * msg.width == wn.size
    got = {n: decode(msg, n) for n in ("member", "time", "altitude", "latitude", "longitude", "wind_north", "wind_east")}
    im = np.searchsorted(NUMBERS, got["member"])
    assert np.array_equal(NUMBERS[im], got["member"])                       # integers, exactly
    it = np.searchsorted(AXES["time"], got["time"])
    iz = np.searchsorted(AXES["altitude"], got["altitude"] - 1e-3)
    ia = np.argmin(np.abs(got["latitude"][:, None] - AXES["latitude"][None]), axis=1)
    io = np.argmin(np.abs(got["longitude"][:, None] - AXES["longitude"][None]), axis=1)
    assert len(set(zip(im, it, iz, ia, io))) == wn.size                      # every combination once
    np.testing.assert_allclose(got["wind_north"], wn[im, it, iz, ia, io], rtol=1e-6)
    np.testing.assert_allclose(got["wind_east"], we[im, it, iz, ia, io], rtol=1e-6)


def test_one_member_single_epoch_single_level_and_without_the_field():
    m, t, z, la, lo, wn, we = truth()
    one = points(keep=lambda c, p: (c["member"][p] == 5) & (c["time"][p] == T0) & (c["altitude"][p] == 150.0))
    no_alt = {k: v for k, v in one.items() if k not in ("altitude", "time")}
    ens = cloud_to_grid(encode(no_alt, _types("i4"), 4, 5))
    assert isinstance(ens, EnsembleWind) and ens.numbers == (5,) and ens.control_index is None
    assert ens.levels_m is None and ens.epochs_s is None
    np.testing.assert_array_equal(ens.member(0).wind_east_mps[0], we[3, 0, 0])
    plain = {k: v for k, v in no_alt.items() if k != "member"}
    g = cloud_to_grid(encode(plain, _types(), 4, 5))
    assert isinstance(g, GridWind)                                            # no member field: a GridWind, as before
    np.testing.assert_array_equal(g.wind_east_mps[0], we[3, 0, 0])


# -- rejections: each names the field and the value -----------------------------------------------------
def test_a_member_value_missing_on_some_points_is_named():
    cols = points(seed=2)
    cols["member"] = cols["member"].astype(float)
    cols["member"][17] = np.nan
    with pytest.raises(AdapterError, match=r"^member: value nan at row 0, column 17 is not finite; every point needs "
                                           r"its member number$"):
        cloud_to_grid(encode(cols, _types(), 1, cols["member"].size))


@pytest.mark.parametrize("value, pattern", [(2.5, r"member: value 2\.5 at row 1, column 9 is not a member number "
                                                  r"\(an integer >= 0\)"),
                                            (-1.0, r"member: value -1\.0 at row 1, column 9 is not a member number")])
def test_a_non_integer_or_negative_member_is_named(value, pattern):
    cols = points(seed=3)
    cols["member"] = cols["member"].astype(float)
    cols["member"][9 + cols["member"].size // 2] = value
    with pytest.raises(AdapterError, match=pattern):
        cloud_to_grid(encode(cols, _types(), 2, cols["member"].size // 2))


def test_members_with_different_point_counts_are_named():
    # member 13 lacks its last epoch: 120 points for the others, 80 for it
    cols = points(seed=4, keep=lambda c, p: ~((c["member"][p] == 13) & (c["time"][p] == T0 + 21600.0)))
    with pytest.raises(AdapterError, match=r"^points: member 13 has 80 points but member 0 has 120; every member "
                                           r"needs the same \(time, altitude, latitude, longitude\) grid$"):
        cloud_to_grid(encode(cols, _types("i2"), 1, cols["member"].size))


def test_members_not_forming_a_full_tensor_grid_are_named():
    # member 2 has its 120 points, but one of them is at a latitude no other point has and one combination
    # is missing: the 5-D grid is not full
    cols = points(seed=5)
    k = int(np.flatnonzero((cols["member"] == 2) & (cols["time"] == T0) & (cols["altitude"] == 500.0)
                           & np.isclose(cols["latitude"], 40.05) & np.isclose(cols["longitude"], -74.175))[0])
    cols["member"] = cols["member"].astype(float)
    cols["member"][k] = 1.0          # ... and member 1 gets this point twice, member 2 lacks it
    with pytest.raises(AdapterError, match=r"points: member 2 has 119 points but member 1 has 121"):
        cloud_to_grid(encode(cols, _types(), 1, cols["member"].size))
    cols = points(seed=5)
    cols["time"] = np.where((cols["member"] == 5) & (cols["time"] == T0 + 10800.0), T0 + 5400.0, cols["time"])
    # the same counts, but member 5's middle epoch is 01:30 later where the others have 03:00
    with pytest.raises(AdapterError, match=r"^points: not a full tensor grid: 600 points for the 5 members x 4 epochs x "
                                           r"2 altitude x 4 latitude x 5 longitude combinations of the distinct values "
                                           r"\(800\); no point at member 0, time 1737005400\.0, altitude 150\.0"):
        cloud_to_grid(encode(cols, _types(), 1, cols["member"].size))


def test_a_duplicate_point_names_the_member():
    cols = points(seed=6)
    gone = int(np.flatnonzero((cols["member"] == 5) & (cols["time"] == T0 + 10800.0) & (cols["altitude"] == 500.0)
                               & np.isclose(cols["latitude"], 40.1) & np.isclose(cols["longitude"], -74.3))[0])
    other = int(np.flatnonzero((cols["member"] == 5) & (cols["time"] == T0))[0])
    for c in cols.values():
        c[gone] = c[other]           # member 5's point at 03:00, 500 m, 40.1 N, 74.3 W replaced by a duplicate
    with pytest.raises(AdapterError, match=r"duplicate point at .*\(member 5, time 1737000000\.0, "):
        cloud_to_grid(encode(cols, _types(), 1, cols["member"].size))


def test_an_unsupported_member_datatype_is_named():
    cols = points()
    msg = encode(cols, _types("i4"), 1, cols["member"].size)
    msg.fields = [PointField(name=f.name, offset=f.offset, datatype=99 if f.name == "member" else f.datatype, count=1)
                  for f in msg.fields]
    with pytest.raises(AdapterError, match=r"fields\.member\.datatype: 99 unsupported; FLOAT32 \(7\) or FLOAT64 \(8\), "
                                           r"or an integer type"):
        cloud_to_grid(msg)
    msg = encode({k: v for k, v in cols.items()}, {**_types(), "altitude": "i4"}, 1, cols["member"].size)
    with pytest.raises(AdapterError, match=r"fields\.altitude\.datatype: 5 unsupported; FLOAT32 \(7\) or FLOAT64 "
                                           r"\(8\)$"):
        cloud_to_grid(msg)                                    # integers are for the member field only


def test_size_bounds_count_members_in_the_cloud_not_in_the_grid():
    """max_wind_cloud_points bounds every point (members x epochs x levels x lat x lon = 600 here);
    max_wind_grid_points the horizontal grid (4 x 5 = 20), whatever the members."""
    cols = points(seed=7)
    msg = encode(cols, _types(), 1, cols["member"].size)
    assert len(cloud_to_grid(msg, max_wind_grid_points=20, max_wind_cloud_points=600)) == 5
    with pytest.raises(AdapterError, match=r"^height x width: 1 x 600 = 600 points exceeds max_wind_cloud_points 599$"):
        cloud_to_grid(msg, max_wind_cloud_points=599)
    with pytest.raises(AdapterError, match=r"^latitude x longitude: 4 x 5 = 20 points exceeds max_wind_grid_points 19$"):
        cloud_to_grid(msg, max_wind_grid_points=19)
