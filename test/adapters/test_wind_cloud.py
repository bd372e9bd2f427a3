"""PointCloud2 <-> GridWind: round trips (both float widths, any layout) and every malformed case."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sensor_msgs.msg import PointCloud2, PointField

from evtol_wind_planner.nodes.wind_grid import grid_axes, sample_field
from evtol_wind_planner.wind import GridWind
from msg_adapters import AdapterError
from msg_adapters.wind_cloud import cloud_altitude_m, cloud_to_grid, grid_to_cloud, pack_points, unpack_points


def _grid(n_lat=4, n_lon=5, lat0=40.0, lon0=-74.0, dlat=0.1, dlon=0.12, seed=0):
    rng = np.random.default_rng(seed)
    lat = lat0 + dlat * np.arange(n_lat)
    lon = lon0 + dlon * np.arange(n_lon)
    return GridWind(lat, lon, rng.uniform(-30, 30, (n_lat, n_lon)), rng.uniform(-30, 30, (n_lat, n_lon)),
                    name="test")


def _columns(g):
    la, lo = np.meshgrid(g.lat_deg, g.lon_deg, indexing="ij")
    return {"latitude": la, "longitude": lo, "wind_north": g.wind_north_mps[0], "wind_east": g.wind_east_mps[0]}


def test_layout_is_organized_lat_rows_lon_columns():
    g = _grid(3, 4)
    m = grid_to_cloud(g)
    assert (m.height, m.width) == (3, 4)
    assert m.header.frame_id == "wgs84"
    assert [f.name for f in m.fields] == ["latitude", "longitude", "wind_north", "wind_east"]
    assert all(f.datatype == PointField.FLOAT64 and f.count == 1 for f in m.fields)
    assert m.point_step == 32 and m.row_step == 4 * 32 and len(m.data) == 3 * 4 * 32
    # point (row 1, column 2): latitude 1, longitude 2, read by hand from the bytes
    off = 1 * m.row_step + 2 * m.point_step
    vals = np.frombuffer(bytes(m.data[off:off + 32]), "<f8")
    assert vals[0] == g.lat_deg[1] and vals[1] == g.lon_deg[2]
    assert vals[2] == g.wind_north_mps[0, 1, 2] and vals[3] == g.wind_east_mps[0, 1, 2]


def test_float64_round_trip_is_exact_and_keeps_valid_time():
    g = sample_field("ny", valid_time_s=1_700_000_000.25)
    m = grid_to_cloud(g, "float64", altitude_m=1600 * 0.3048)   # the cruise layer, 1600 ft
    back = cloud_to_grid(m)
    np.testing.assert_array_equal(back.lat_deg, g.lat_deg)
    np.testing.assert_array_equal(back.lon_deg, g.lon_deg)
    np.testing.assert_array_equal(back.wind_north_mps, g.wind_north_mps)
    np.testing.assert_array_equal(back.wind_east_mps, g.wind_east_mps)
    assert back.valid_time_s == pytest.approx(1_700_000_000.25, abs=1e-6)
    assert cloud_altitude_m(m) == pytest.approx(1600 * 0.3048)


def test_float32_round_trip_within_single_precision():
    g = sample_field("dfw-simulated")
    m = grid_to_cloud(g, "float32")
    assert all(f.datatype == PointField.FLOAT32 for f in m.fields) and m.point_step == 16
    back = cloud_to_grid(m)
    np.testing.assert_allclose(back.lat_deg, g.lat_deg, rtol=0, atol=1e-5)
    np.testing.assert_allclose(back.lon_deg, g.lon_deg, rtol=0, atol=1e-5)
    np.testing.assert_allclose(back.wind_north_mps, g.wind_north_mps, rtol=1e-6, atol=1e-5)
    np.testing.assert_allclose(back.wind_east_mps, g.wind_east_mps, rtol=1e-6, atol=1e-5)
    assert back.valid_time_s is None


@settings(max_examples=60, deadline=None)
@given(n_lat=st.integers(2, 9), n_lon=st.integers(2, 9), lat0=st.floats(-80, 70), lon0=st.floats(-179, 150),
       dlat=st.floats(0.001, 1.0), dlon=st.floats(0.001, 1.0), seed=st.integers(0, 2 ** 16),
       datatype=st.sampled_from(["float32", "float64"]), big=st.booleans(), pad=st.integers(0, 3),
       row_pad=st.integers(0, 9), shuffle=st.booleans())
def test_round_trip_any_layout(n_lat, n_lon, lat0, lon0, dlat, dlon, seed, datatype, big, pad, row_pad, shuffle):
    g = _grid(n_lat, n_lon, lat0, lon0, dlat, dlon, seed)
    cols = _columns(g)
    size = 4 if datatype == "float32" else 8
    names = list(cols)[::-1] if shuffle else list(cols)
    offsets = {n: k * (size + pad * 4) for k, n in enumerate(names)}
    m = pack_points({n: cols[n] for n in names}, datatype, offsets=offsets,
                    point_step=max(offsets.values()) + size + pad * 4, row_padding=row_pad, big_endian=big)
    back = cloud_to_grid(m)
    if datatype == "float64":
        np.testing.assert_array_equal(back.wind_north_mps, g.wind_north_mps)
        np.testing.assert_array_equal(back.wind_east_mps, g.wind_east_mps)
        np.testing.assert_allclose(back.lat_deg, g.lat_deg, rtol=0, atol=1e-9)
    else:
        np.testing.assert_allclose(back.wind_north_mps, g.wind_north_mps, rtol=1e-6, atol=1e-5)
        np.testing.assert_allclose(back.lat_deg, g.lat_deg, rtol=0, atol=1e-4)
        np.testing.assert_allclose(back.lon_deg, g.lon_deg, rtol=0, atol=1e-4)


def test_mixed_float_widths_are_accepted():
    g = _grid()
    m64 = grid_to_cloud(g, "float64")
    m32 = pack_points({"wind_north": _columns(g)["wind_north"]}, "float32")
    # wind_north as FLOAT32 at the end of a float64 point
    cols = unpack_points(m64)
    m = pack_points({k: cols[k] for k in ("latitude", "longitude", "wind_east")}, "float64", point_step=28)
    data = bytearray(m.data)
    wn = np.asarray(_columns(g)["wind_north"], "<f4")
    for i in range(m.height):
        for j in range(m.width):
            o = i * m.row_step + j * m.point_step + 24
            data[o:o + 4] = wn[i, j].tobytes()
    m.data = bytes(data)
    m.fields.append(PointField(name="wind_north", offset=24, datatype=PointField.FLOAT32, count=1))
    back = cloud_to_grid(m)
    np.testing.assert_allclose(back.wind_north_mps[0], wn.astype(float))
    assert m32.point_step == 4


# -- malformed clouds -------------------------------------------------------------------------------
def _cloud(**changes):
    g = _grid()
    cols = _columns(g)
    for k, v in changes.items():
        if v is None:
            cols.pop(k)
        else:
            cols[k] = v(cols[k])
    return pack_points(cols)


@pytest.mark.parametrize("missing", ["latitude", "longitude", "wind_north", "wind_east"])
def test_missing_field_is_named(missing):
    with pytest.raises(AdapterError, match=f"missing field '{missing}'"):
        cloud_to_grid(_cloud(**{missing: None}))


@pytest.mark.parametrize("name", ["latitude", "wind_north", "wind_east"])
def test_nan_is_named_with_its_position(name):
    def poison(a):
        a = a.copy()
        a[2, 3] = math.nan
        return a
    with pytest.raises(AdapterError, match=rf"{name}: value nan at row 2, column 3"):
        cloud_to_grid(_cloud(**{name: poison}))


def test_latitude_varying_along_a_row_is_not_a_grid():
    def skew(a):
        a = a.copy()
        a[1, 2] += 0.01
        return a
    # the moved point leaves its (latitude 40.1, longitude -73.76) combination empty
    with pytest.raises(AdapterError, match=r"not a full tensor grid: .* no point at latitude 40\.1, longitude -73\.76"):
        cloud_to_grid(_cloud(latitude=skew))


def test_rows_in_reverse_order_are_the_same_grid():
    # any point order is a grid (issue 10): reversing the rows must not change the field
    g = _grid()
    cols = {k: v[::-1].copy() for k, v in _columns(g).items()}
    back = cloud_to_grid(pack_points(cols))
    np.testing.assert_array_equal(back.lat_deg, g.lat_deg)
    np.testing.assert_array_equal(back.wind_north_mps, g.wind_north_mps)


def test_irregular_spacing_is_rejected():
    def bend(a):
        a = a.copy()
        a[:, 2] += 0.03
        return a
    with pytest.raises(AdapterError, match="longitude: not a regular grid"):
        cloud_to_grid(_cloud(longitude=bend))


def test_unorganized_cloud_is_the_same_grid():
    # height 1 (an unorganized cloud) with the points in the same byte order: the same field
    g = _grid()
    m = grid_to_cloud(g)
    m.width, m.height = m.width * m.height, 1
    m.row_step = m.width * m.point_step
    back = cloud_to_grid(m)
    np.testing.assert_array_equal(back.wind_east_mps, g.wind_east_mps)


def test_wrong_frame_is_named():
    m = grid_to_cloud(_grid())
    m.header.frame_id = "map"
    with pytest.raises(AdapterError, match="header.frame_id: 'map'"):
        cloud_to_grid(m)


def test_latitude_out_of_range():
    g = _grid()
    cols = _columns(g)
    cols["latitude"] = cols["latitude"] + 50.0   # 90 .. 90.3
    with pytest.raises(AdapterError, match=r"latitude: .* outside \[-90, 90\]"):
        cloud_to_grid(pack_points(cols))


def test_unsupported_datatype_and_short_data():
    m = grid_to_cloud(_grid())
    m.fields[2].datatype = PointField.INT32
    with pytest.raises(AdapterError, match="fields.wind_north.datatype"):
        cloud_to_grid(m)
    m = grid_to_cloud(_grid())
    m.data = bytes(m.data)[:-8]
    with pytest.raises(AdapterError, match="data: .* bytes"):
        cloud_to_grid(m)
    m = grid_to_cloud(_grid())
    m.fields[3].offset = m.point_step - 4
    with pytest.raises(AdapterError, match="fields.wind_east.offset"):
        cloud_to_grid(m)


def test_grid_axes_match_the_requested_spacing():
    lat, lon = grid_axes((40.0, -74.0), 10_000.0, 100_000.0)
    assert lat.size == lon.size == 11
    assert lat[5] == pytest.approx(40.0) and lon[5] == pytest.approx(-74.0)
    from evtol_wind_planner import geodesy
    d_lat = geodesy.distance_m(math.radians(lat[0]), math.radians(lon[5]), math.radians(lat[1]), math.radians(lon[5]))
    d_lon = geodesy.distance_m(math.radians(40.0), math.radians(lon[0]), math.radians(40.0), math.radians(lon[1]))
    assert d_lat == pytest.approx(10_000.0, rel=1e-9)
    assert d_lon == pytest.approx(10_000.0, rel=1e-4)


def test_paper_grids_cover_the_paper_routes():
    from evtol_wind_planner.paper import routes
    for case in ("ny", "dfw", "dfw-simulated"):
        g = sample_field(case)
        for r in routes(case):
            for la, lo in (r.origin_deg, r.destination_deg):
                assert g.lat_deg[0] < la < g.lat_deg[-1] and g.lon_deg[0] < lo < g.lon_deg[-1], (case, r.scenario)


def test_empty_message_is_rejected():
    with pytest.raises(AdapterError):
        cloud_to_grid(PointCloud2(header=grid_to_cloud(_grid()).header))
