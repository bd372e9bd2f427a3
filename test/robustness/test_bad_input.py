"""Bad input never crashes the planner node and is answered precisely (issue 6, "Bad input").

Against an in-process PlannerNode with its real worker thread: every malformed mission request gets exactly
one ERROR report on ``~/plan_report`` whose message names the field and the value; every malformed wind
field is rejected with the reason (on ``/diagnostics`` and in the log) while the last good field stays in use;
coverage, wind-at-the-airspeed-bound and stale winds are reported; the node keeps serving afterwards.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticStatus
from nav_msgs.srv import GetPlan
from sensor_msgs.msg import PointCloud2, PointField

from evtol_wind_planner.nodes.wind_grid import DEFAULT_CENTER_DEG, sample_field
from evtol_wind_planner.wind import GridWind
from msg_adapters.report import status_values
from msg_adapters.stamps import s_to_time
from msg_adapters.wind_cloud import grid_to_cloud, pack_points

from robust_helpers import ALT, now_s, ny_path

ERROR, WARN, OK = DiagnosticStatus.ERROR, DiagnosticStatus.WARN, DiagnosticStatus.OK
NY = DEFAULT_CENTER_DEG["ny"]
_next = iter(range(1000, 100000))


def rid():
    return f"{next(_next)}.000000000"


PLAN_TOPICS = ("~/path", "~/path_geodetic", "~/enu_origin", "~/markers")


def record_publications(live) -> dict:
    """Every message the node publishes on its plan topics from now on (topic -> ``.msgs``)."""
    return live.published(PLAN_TOPICS)


# -- mission requests --------------------------------------------------------------------------------
def _set(path, k, **xyz):
    for axis, v in xyz.items():
        setattr(path.poses[k].pose.position, axis, v)
    return path


def _stamp(path, t):
    path.poses[0].header.stamp = s_to_time(t)
    return path


def _north(path, dlat):
    path.poses[-1].pose.position.x = path.poses[0].pose.position.x
    path.poses[-1].pose.position.y = path.poses[0].pose.position.y + dlat
    return path


MISSION_CASES = {
    # name: (mutation, status, regexes the message must match: the field and the value)
    "no poses": (lambda p: setattr(p, "poses", []) or p, "INVALID_MISSION", [r"poses: 0 pose\(s\)"]),
    "one pose": (lambda p: setattr(p, "poses", p.poses[:1]) or p, "INVALID_MISSION", [r"poses: 1 pose\(s\)"]),
    "wrong frame": (lambda p: setattr(p.header, "frame_id", "map") or p, "INVALID_MISSION",
                    [r"header\.frame_id: 'map'"]),
    "wrong pose frame": (lambda p: setattr(p.poses[0].header, "frame_id", "odom") or p, "INVALID_MISSION",
                         [r"poses\[0\]\.header\.frame_id: 'odom'"]),
    "latitude 91": (lambda p: _set(p, 0, y=91.0), "INVALID_MISSION",
                    [r"poses\[0\]\.pose\.position\.y \(latitude deg\): 91\.0 outside \[-90, 90\]"]),
    "latitude -90.5": (lambda p: _set(p, -1, y=-90.5), "INVALID_MISSION",
                       [r"poses\[-1\]\.pose\.position\.y \(latitude deg\): -90\.5 outside"]),
    "longitude 181": (lambda p: _set(p, -1, x=181.0), "INVALID_MISSION",
                      [r"poses\[-1\]\.pose\.position\.x \(longitude deg\): 181\.0 outside \[-180, 180\]"]),
    "longitude -200": (lambda p: _set(p, 0, x=-200.0), "INVALID_MISSION",
                       [r"poses\[0\]\.pose\.position\.x \(longitude deg\): -200\.0"]),
    "latitude NaN": (lambda p: _set(p, 0, y=math.nan), "INVALID_MISSION",
                     [r"poses\[0\]\.pose\.position\.y \(latitude deg\): nan is not finite"]),
    "longitude inf": (lambda p: _set(p, -1, x=math.inf), "INVALID_MISSION",
                      [r"poses\[-1\]\.pose\.position\.x \(longitude deg\): inf is not finite"]),
    "altitude -inf": (lambda p: _set(p, 0, z=-math.inf), "INVALID_MISSION",
                      [r"poses\[0\]\.pose\.position\.z \(altitude m\): -inf is not finite"]),
    "identical end points": (lambda p: _north(p, 0.0), "INVALID_MISSION",
                             [r"identical end points \(40\.703869, -74\.176071\) deg"]),
    "near-identical end points (50 m)": (lambda p: _north(p, 0.00045), "INVALID_MISSION",
                                         [r"end points 5\d\.\d m apart", r"minimum 100 m"]),
    "route longer than 100 nm": (lambda p: _north(p, 2.0), "INVALID_MISSION",
                                 [r"route length 120\.\d nm exceeds the maximum 100\.0 nm"]),
    "departure 1000 s in the past": (lambda p: _stamp(p, now_s() - 1000.0), "DEPARTURE_IN_PAST",
                                     [r"poses\[0\]\.header\.stamp \(departure time\): \d+\.\d{3} s is 10\d\d\.\d s "
                                      r"in the past", r"max_departure_lag_s 300 s"]),
    "departure in 2001": (lambda p: _stamp(p, 1e9), "DEPARTURE_IN_PAST",
                          [r"departure time\): 1000000000\.000 s"]),
}


@pytest.mark.timeout(300)
@pytest.mark.parametrize("case", list(MISSION_CASES))
def test_malformed_mission_gets_one_error_report_naming_field_and_value(live, case):
    mutate, status, patterns = MISSION_CASES[case]
    r = rid()
    published = record_publications(live)
    live.node.on_mission_request(mutate(ny_path(r)))
    rep = live.wait_report(r)
    v = status_values(rep)
    assert v["status"] == status, rep.message
    assert rep.level == ERROR
    assert rep.message.startswith(f"{status}: ")
    for pat in patterns:
        assert re.search(pat, rep.message), (pat, rep.message)
    assert v["iterations"] == "" and v["energy_MJ"] == ""          # refused before any solve
    live.wait_idle()
    assert len(live.statuses(r)) == 1                               # exactly one report
    assert {t: rec.msgs for t, rec in published.items()} == {t: [] for t in PLAN_TOPICS}   # nothing published


@pytest.mark.timeout(300)
def test_departures_within_the_tolerance_and_in_the_future_are_planned(live):
    published = record_publications(live)
    for k, t in enumerate((now_s() - 10.0, now_s() + 3600.0, 0.0)):
        r = rid()
        live.node.on_mission_request(_stamp(ny_path(r), t) if t else ny_path(r))
        rep = live.wait_report(r)
        assert status_values(rep)["status"] == "OK" and rep.level == OK, rep.message
        live.wait_idle()
        # each OK topic request publishes its plan once on every plan topic (what the malformed-mission
        # test counts, so that it can see a publication)
        assert [len(rec.msgs) for rec in published.values()] == [k + 1] * len(PLAN_TOPICS)


@pytest.mark.timeout(120)
def test_malformed_get_plan_is_answered_empty_with_a_report(live):
    req = GetPlan.Request()
    p = ny_path("0.000000000")
    req.start, req.goal = p.poses[0], p.poses[-1]
    req.start.pose.position.y = 123.0
    r = rid()
    req.goal.header.stamp = s_to_time(float(r.split(".")[0]))
    coro = live.node.on_get_plan(req, GetPlan.Response())  # an async service callback
    with pytest.raises(StopIteration) as done:  # a malformed request is answered without awaiting the worker
        coro.send(None)
    resp = done.value.value
    assert len(resp.plan.poses) == 0
    rep = live.wait_report(r)
    assert status_values(rep)["status"] == "INVALID_MISSION" and rep.level == ERROR
    assert "start.pose.position.y (latitude deg): 123.0 outside" in rep.message


@pytest.mark.timeout(120)
def test_a_good_get_plan_is_answered_but_never_published(live):
    """~/get_plan answers only its caller: an OK plan, nothing on the plan topics."""
    import time

    published = record_publications(live)
    req = GetPlan.Request()
    p = ny_path("0.000000000")
    req.start, req.goal = p.poses[0], p.poses[-1]
    r = rid()
    req.goal.header.stamp = s_to_time(float(r.split(".")[0]))
    coro = live.node.on_get_plan(req, GetPlan.Response())  # drive the coroutine as an executor would
    deadline = time.monotonic() + 100.0
    with pytest.raises(StopIteration) as done:
        while time.monotonic() < deadline:
            coro.send(None)
            time.sleep(0.01)  # polling the awaited future with a bound, not a synchronisation sleep
    assert len(done.value.value.plan.poses) > 10
    assert status_values(live.wait_report(r))["status"] == "OK"
    live.wait_idle()
    assert {t: rec.msgs for t, rec in published.items()} == {t: [] for t in PLAN_TOPICS}


# -- wind fields -------------------------------------------------------------------------------------
def _grid(wn=3.0, we=-4.0, valid=None, center=NY, extent=120_000.0):
    return sample_field("uniform", center, 10_000.0, extent, wn, we, valid)


def _columns(g):
    lat, lon = np.meshgrid(g.lat_deg, g.lon_deg, indexing="ij")
    return {"latitude": lat, "longitude": lon, "wind_north": g.wind_north_mps[0].copy(),
            "wind_east": g.wind_east_mps[0].copy()}


def _packed(mutate_cols=None, datatype="float64"):
    cols = _columns(_grid())
    if mutate_cols:
        mutate_cols(cols)
    return pack_points(cols, datatype)


def _cloud(mutate):
    m = grid_to_cloud(_grid(), altitude_m=ALT)
    return mutate(m) or m


def _drop(name):
    return lambda m: setattr(m, "fields", [f for f in m.fields if f.name != name])


def _field(name, **kw):
    def f(m):
        for x in m.fields:
            if x.name == name:
                for k, v in kw.items():
                    setattr(x, k, v)
    return f


def _put(name, i, j, value):
    def f(cols):
        cols[name][i, j] = value
    return f


def _irregular(cols):
    cols["longitude"][:, 4] += 0.02


def _duplicate(cols):
    cols["longitude"][:, 5] = cols["longitude"][:, 4]


def _skew(cols):
    cols["latitude"][2, 7] += 0.01


WIND_CASES = {
    "empty cloud": (lambda: PointCloud2(header=grid_to_cloud(_grid()).header), [r"empty cloud: height 0 x width 0"]),
    "missing wind_north": (lambda: _cloud(_drop("wind_north")), [r"fields: missing field 'wind_north'"]),
    "missing wind_east": (lambda: _cloud(_drop("wind_east")), [r"fields: missing field 'wind_east'"]),
    "missing latitude": (lambda: _cloud(_drop("latitude")), [r"fields: missing field 'latitude'"]),
    "missing longitude": (lambda: _cloud(_drop("longitude")), [r"fields: missing field 'longitude'"]),
    "INT32 latitude": (lambda: _cloud(_field("latitude", datatype=PointField.INT32)),
                       [r"fields\.latitude\.datatype: 5 unsupported"]),
    "UINT8 wind_east": (lambda: _cloud(_field("wind_east", datatype=PointField.UINT8)),
                        [r"fields\.wind_east\.datatype: 2 unsupported"]),
    "count 3": (lambda: _cloud(_field("wind_north", count=3)), [r"fields\.wind_north\.count: 3"]),
    "point_step too small": (lambda: _cloud(lambda m: setattr(m, "point_step", 16)),
                             [r"fields\.wind_north\.offset: 16 \+ 8 bytes exceeds point_step 16"]),
    "row_step below width x point_step": (lambda: _cloud(lambda m: setattr(m, "row_step", m.row_step - 8)),
                                          [r"row_step: 512 < width 13 x point_step 40"]),
    "row_step beyond the data": (lambda: _cloud(lambda m: setattr(m, "row_step", m.row_step + 8)),
                                 [r"data: 6760 bytes, expected height 13 x row_step 528 = 6864"]),
    "data truncated": (lambda: _cloud(lambda m: setattr(m, "data", bytes(m.data)[:-40])),
                       [r"data: 6720 bytes, expected height 13 x row_step 520 = 6760"]),
    "data too long": (lambda: _cloud(lambda m: setattr(m, "data", bytes(m.data) + bytes(8))),
                      [r"data: 6768 bytes, expected .* = 6760"]),
    "height larger than the data": (lambda: _cloud(lambda m: setattr(m, "height", 14)),
                                    [r"data: 6760 bytes, expected height 14 x row_step 520 = 7280"]),
    "NaN wind_north": (lambda: _packed(_put("wind_north", 3, 4, math.nan)),
                       [r"wind_north: value nan at row 3, column 4 is not finite"]),
    "+inf latitude": (lambda: _packed(_put("latitude", 0, 1, math.inf)),
                      [r"latitude: value inf at row 0, column 1 is not finite"]),
    "-inf wind_east (float32)": (lambda: _packed(_put("wind_east", 12, 12, -math.inf), "float32"),
                                 [r"wind_east: value -inf at row 12, column 12 is not finite"]),
    # (rows in any order are a grid since issue 10: the points need only form a full tensor grid)
    "duplicated longitudes": (lambda: _packed(_duplicate),
                              [r"not a tensor grid: duplicate point at row 0, column 5 \(latitude (-?\d+\.\d+), "
                               r"longitude (-?\d+\.\d+)\), the same as at row 0, column 4 \(latitude \1, longitude \2\)"]),
    "irregular longitudes": (lambda: _packed(_irregular), [r"longitude: not a regular grid: .* at index 4"]),
    "latitude varies along a row": (lambda: _packed(_skew),
                                    [r"not a full tensor grid: 169 points for the 14 latitude x 13 longitude "
                                     r"combinations .*; no point at latitude"]),
    "wrong frame": (lambda: _cloud(lambda m: setattr(m.header, "frame_id", "map")), [r"header\.frame_id: 'map'"]),
    "latitude out of range": (lambda: _packed(lambda c: c.update(latitude=c["latitude"] + 50.0)),
                              [r"latitude: 9\d\.\d+ deg outside \[-90, 90\]"]),
}


@pytest.mark.timeout(300)
def test_malformed_wind_fields_are_rejected_with_the_reason_and_the_last_good_field_is_kept(live):
    good = grid_to_cloud(_grid(valid=now_s()))
    live.node.on_wind_field(good)
    kept = live.node.service.status().wind
    assert kept.name.startswith("wind_field@")
    d = live.diagnostics()["wind field"]
    assert d.level == OK and d.message == "from wind_field"
    n0 = live.node.service.status().winds_rejected
    for k, (make, patterns) in enumerate(WIND_CASES.items()):
        name, (build, pats) = make, patterns
        live.node.on_wind_field(build())
        assert live.node.service.status().wind is kept, name                     # the last good field stays in use
        assert live.node.service.status().winds_rejected == n0 + k + 1, name
        d = live.diagnostics()["wind field"]
        assert d.level == ERROR, name
        assert d.message.startswith("last wind_field rejected: "), (name, d.message)
        for pat in pats:
            assert re.search(pat, d.message), (name, pat, d.message)
        assert {kv.key: kv.value for kv in d.values}["wind source"] == kept.describe()
    # ... and the node keeps serving with it, each report WARN and naming the last rejection (issue 10)
    r = rid()
    live.node.on_mission_request(ny_path(r))
    rep = live.wait_report(r)
    v = status_values(rep)
    assert v["status"] == "OK" and v["wind_source"] == kept.describe(), rep.message
    last = live.node.service.status().wind_error.removeprefix("last wind_field rejected: ")
    assert rep.level == WARN and v["wind_rejected"] == last
    assert rep.message.endswith(f"; WARN last wind_field rejected ({last}); planned in {kept.describe()}")
    live.node.on_wind_field(good)                                    # a good field clears the error
    assert live.diagnostics()["wind field"].level == OK
    r = rid()
    live.node.on_mission_request(ny_path(r))
    rep = live.wait_report(r)
    assert rep.level == OK and status_values(rep)["wind_rejected"] == "", rep.message


@pytest.mark.timeout(300)
def test_grid_not_covering_the_mission_names_the_end_point_outside(live):
    live.node.on_wind_field(grid_to_cloud(_grid(valid=now_s())))
    for which, k in (("destination", -1), ("origin", 0)):
        r = rid()
        p = ny_path(r)
        p.poses[k].pose.position.x += 1.0 if which == "destination" else -1.0   # ~84 km: outside the 60 km half-side
        live.node.on_mission_request(p)
        rep = live.wait_report(r)
        v = status_values(rep)
        assert v["status"] == "WIND_COVERAGE" and rep.level == ERROR, rep.message
        lon = p.poses[k].pose.position.x
        assert re.search(rf"{which} \(40\.70\d+, {lon:.5f}\) deg lies outside the wind field wind_field@", rep.message), \
            rep.message
        assert v["iterations"] == ""


@pytest.mark.timeout(300)
@pytest.mark.parametrize("wind_east", [50.41, 60.0])
def test_wind_at_or_above_the_airspeed_bound_is_infeasible_before_solving(live, wind_east):
    live.node.on_wind_field(grid_to_cloud(_grid(wn=0.0, we=wind_east, valid=now_s())))
    r = rid()
    live.node.on_mission_request(ny_path(r))
    rep = live.wait_report(r)
    v = status_values(rep)
    assert v["status"] == "WIND_INFEASIBLE" and rep.level == ERROR, rep.message
    assert re.search(rf"wind speed {wind_east:.1f} m/s at \(.*\) deg on the route is at or above the airspeed "
                     r"bound 50\.4 m/s", rep.message), rep.message
    assert v["iterations"] == "" and v["solve_time_ms"] == ""    # said before solving


@pytest.mark.timeout(300)
def test_a_stale_wind_field_gives_a_warn_report_saying_how_old(live):
    t = now_s()
    live.node.on_wind_field(grid_to_cloud(_grid(valid=t - 7200.0)))
    d = live.diagnostics()["wind field"]
    assert d.level == WARN and "stale wind" in d.message, d.message
    age_diag = float({kv.key: kv.value for kv in d.values}["wind age (s)"])
    assert 7200.0 <= age_diag < 7200.0 + 600
    r = rid()
    live.node.on_mission_request(ny_path(r))
    rep = live.wait_report(r)
    v = status_values(rep)
    assert v["status"] == "OK" and rep.level == WARN, rep.message       # planned, but flagged
    assert 7200.0 <= v["wind_age_s"] < 7200.0 + 600
    assert re.search(r"WARN stale wind: wind_field@\d+\.\d+ .* is 72\d\d\.\d s old .* max_wind_age_s 3600 s",
                     rep.message), rep.message
    # a fresh field: level OK again, a small age
    live.node.on_wind_field(grid_to_cloud(_grid(valid=now_s())))
    r = rid()
    live.node.on_mission_request(ny_path(r))
    rep = live.wait_report(r)
    v = status_values(rep)
    assert v["status"] == "OK" and rep.level == OK and 0 <= v["wind_age_s"] < 600 and "stale" not in rep.message
    # an unstamped field: its age is the time since it arrived
    live.node.on_wind_field(grid_to_cloud(_grid()))
    r = rid()
    live.node.on_mission_request(ny_path(r))
    v = status_values(live.wait_report(r))
    assert v["status"] == "OK" and 0 <= v["wind_age_s"] < 600


# -- solver outcomes: the last iterate is never published ----------------------------------------------
@pytest.mark.timeout(300)
@pytest.mark.parametrize("status", ["INFEASIBLE", "MAX_ITERATIONS", "TIMEOUT", "SOLVER_ERROR", "RESIM_MISS"])
def test_a_failed_solve_with_a_last_iterate_is_reported_and_never_published(live, status):
    import dataclasses

    def failing(real, *a, **kw):
        r = real(*a, **kw)
        assert r.trajectory is not None                    # a full "last iterate" comes with the failure
        return dataclasses.replace(r, status=status, message=f"injected {status} (last iterate attached)")
    published = live.published(("~/path_geodetic", "~/path"))
    live.node.on_wind_field(grid_to_cloud(_grid(valid=now_s())))
    r = rid()
    with live.planning_with(failing):
        live.node.on_mission_request(ny_path(r))
        rep = live.wait_report(r)
        live.wait_idle()
    v = status_values(rep)
    assert v["status"] == status and rep.level == ERROR and rep.message == f"{status}: injected {status} (last iterate attached)"
    assert [p.msgs for p in published.values()] == [[], []]    # nothing on ~/path_geodetic or ~/path
    r = rid()
    live.node.on_mission_request(ny_path(r))
    assert status_values(live.wait_report(r))["status"] == "OK"


@pytest.mark.timeout(300)
def test_an_exception_inside_a_solve_is_a_solver_error_and_the_worker_survives(live):
    def boom(real, *a, **kw):
        raise FloatingPointError("injected failure inside the solve")
    r = rid()
    with live.planning_with(boom):
        live.node.on_mission_request(ny_path(r))
        rep = live.wait_report(r)
    assert status_values(rep)["status"] == "SOLVER_ERROR" and rep.level == ERROR
    assert rep.message == "SOLVER_ERROR: FloatingPointError: injected failure inside the solve"
    r = rid()
    live.node.on_mission_request(ny_path(r))
    assert status_values(live.wait_report(r))["status"] == "OK"


@pytest.mark.timeout(120)
def test_a_wind_grid_larger_than_max_wind_grid_points_is_rejected(live):
    live.node.on_wind_field(grid_to_cloud(_grid(valid=now_s())))
    kept = live.node.service.status().wind
    big = _grid(extent=2_020_000.0)                   # 10 km spacing over 2020 km: 203 x 203 points
    m = grid_to_cloud(big)
    # the cloud really is 203 x 203 (41209 points), one row and column past the node's limit 201 x 201
    assert (big.lat_deg.size, big.lon_deg.size) == (203, 203)
    assert live.node.get_parameter("max_wind_grid_points").value == 40401 == 201 * 201
    live.node.on_wind_field(m)
    assert live.node.service.status().wind is kept
    d = live.diagnostics()["wind field"]
    assert d.level == ERROR
    assert "latitude x longitude: 203 x 203 = 41209 points exceeds max_wind_grid_points 40401" in d.message


def _forecast_cloud(n_epochs: int):
    """A 201 x 201 horizontal grid (1 km spacing over 200 km) with ``n_epochs`` hourly epochs, as float32."""
    g = sample_field("uniform", NY, 1000.0, 200_000.0, 3.0, -4.0)
    assert g.lat_deg.size == g.lon_deg.size == 201
    times = now_s() + 3600.0 * np.arange(n_epochs)
    wn = np.stack([g.wind_north_mps[0] + 0.5 * k for k in range(n_epochs)])
    return grid_to_cloud(GridWind(g.lat_deg, g.lon_deg, wn, np.stack([g.wind_east_mps[0]] * n_epochs),
                                  times_s=times, name="forecast"), "float32")


@pytest.mark.timeout(120)
def test_a_201_by_201_cloud_of_6_epochs_is_served_by_the_default_limits(live):
    """The forecasts issue's cloud: 242406 points in all, 40401 horizontally - within both default bounds."""
    m = _forecast_cloud(6)
    assert m.height * m.width == 6 * 201 * 201
    live.node.on_wind_field(m)
    w = live.node.service.status().wind
    assert isinstance(w, GridWind) and w.shape == (6, 201, 201)
    assert live.diagnostics()["wind field"].level != ERROR


@pytest.mark.timeout(120)
def test_a_cloud_larger_than_max_wind_cloud_points_is_rejected_before_unpacking(live, monkeypatch):
    live.node.on_wind_field(grid_to_cloud(_grid(valid=now_s())))
    kept = live.node.service.status().wind
    m = _forecast_cloud(25)                         # 201 x 201 x 25 = 1010025 > 969624 = 201 x 201 x 24
    n = 25 * 201 * 201
    assert m.height * m.width == n
    import msg_adapters.wind_cloud as wc

    def never(*a, **kw):
        raise AssertionError("unpacked although the cloud is too large")
    monkeypatch.setattr(wc, "unpack_points", never)   # the bound is checked before any point is read
    live.node.on_wind_field(m)
    assert live.node.service.status().wind is kept
    d = live.diagnostics()["wind field"]
    assert d.level == ERROR
    assert f"height x width: {m.height} x {m.width} = {n} points exceeds max_wind_cloud_points 969624" in d.message
