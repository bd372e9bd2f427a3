"""In flight (issue 19) without ROS: the aircraft-state registry (evtol_wind_planner.inputs), jobs planned from
the aircraft's state (service.py) and the re-plan policy (replan.py), through the service's public API with a
stand-in planner that records what it was asked and flies a straight line (no solve)."""

import math
import threading
import time

import numpy as np
import pytest

from evtol_wind_planner import geodesy
from evtol_wind_planner.airspace import Airspace
from evtol_wind_planner.mission import Mission, StartState
from evtol_wind_planner.result import PlanResult, Summary, Trajectory
from evtol_wind_planner.service import Job, PlanService
from evtol_wind_planner.wind import uniform

NOW_S = 1_700_000_000.0
ALT = 487.68
V = 50.0
PARAMS = {"mode": "wind_optimal", "speed": "fixed", "default_wind": "calm", "queue_size": 5,
          "max_request_age_s": 60.0, "solve_time_limit_s": 5.0, "max_departure_lag_s": 300.0,
          "max_wind_age_s": 0.0, "max_state_age_s": 2.0, "replan": "on_change", "replan_cross_track_m": 150.0,
          "replan_along_track_s": 15.0, "replan_min_interval_s": 0.0}
ORIGIN, DEST = (40.70, -74.17), (40.20, -74.17)       # due south, 55.6 km: 1112 s at 50 m/s


def _straight(mission: Mission, n: int = 33) -> Trajectory:
    """The great circle from the mission's origin at V, its samples at the mission's departure on."""
    lat, lon = geodesy.intermediate_point(mission.origin_lat, mission.origin_lon, mission.destination_lat,
                                          mission.destination_lon, np.linspace(0, 1, n))
    t = mission.departure_time_s + np.linspace(0, mission.distance_m(ALT) / V, n)
    z = np.zeros(n)
    return Trajectory(t, lat, lon, z + V, z + math.pi, z + math.pi, z + V, z, z, z, z, z, z, z, z)


class Host:
    """The node's part: lists instead of publishers, a settable clock, a planner that can be held."""

    def __init__(self, **params):
        self.reported, self.asked, self.cv = [], [], threading.Condition()
        self.now = NOW_S
        self.gate = threading.Event()
        self.gate.set()
        self.service = PlanService({**PARAMS, **params}, publish=lambda r, w, z: time.monotonic(), report=self.report,
                                   now_s=lambda: self.now, name="test")
        self.inputs = self.service.inputs
        ok, reason, _ = self.service.configure(lambda: self.plan, _mission("warmup"), timeout_s=30.0)
        assert ok, reason
        self.service.activate()

    def plan(self, mission, wind, mode, speed, max_wall_time_s=None, airspace=None, warm_start=None):
        self.gate.wait(30)
        self.asked.append((mission, wind, warm_start))
        return PlanResult(status="OK", message="planned", mode=mode, speed=speed, wind_source=wind.describe(),
                          request_id=mission.request_id, trajectory=_straight(mission),
                          summary=Summary(1.0, 1.0, 1.0, 1.0, "OK", 1, 1.0, 0.0))

    def report(self, result):
        with self.cv:
            self.reported.append(result)
            self.cv.notify_all()

    def wait_reports(self, n, timeout_s=30.0):
        with self.cv:
            assert self.cv.wait_for(lambda: len(self.reported) >= n, timeout_s), [r.status for r in self.reported]
        return self.reported[n - 1]

    def state(self, lat_deg, lon_deg, t_s, heading=math.pi, ground=(-V, 0.0)):
        return self.inputs.set_state(StartState(math.radians(lat_deg), math.radians(lon_deg), ALT, t_s,
                                                heading_rad=heading, ground_velocity_mps=ground), self.now,
                                     self.service.params["max_state_age_s"])

    def close(self):
        self.gate.set()
        self.service.stop()


@pytest.fixture
def host():
    h = Host()
    yield h
    h.close()


def _mission(rid, **kw):
    return Mission.from_degrees(ORIGIN, DEST, departure_time_s=NOW_S, request_id=rid, **kw)


def _template(rid="5.000000000"):
    """A request from frame aircraft as the adapter gives it: the destination, the id, an RTA."""
    return Mission.from_degrees(DEST, DEST, request_id=rid).with_arrival(NOW_S + 1200.0, NOW_S + 1260.0)


# -- jobs from the aircraft's state ------------------------------------------------------------------
def test_a_job_from_the_state_takes_the_latest_state_when_the_worker_takes_it_not_when_it_came(host):
    host.inputs.set_wind(uniform(3.0, 4.0), host.now)
    host.inputs.set_battery(0.62, NOW_S, host.now)
    host.gate.clear()                                   # the worker is busy with another request
    host.service.submit(Job(_mission("1.000000000"), "topic"))
    host.state(40.60, -74.17, NOW_S)                    # the state when the request comes
    host.service.submit(Job(_template(), "topic", from_state=True))
    host.state(40.59, -74.17, NOW_S + 1.0)              # a newer one while it waits
    host.gate.set()
    r = host.wait_reports(2)
    assert r.status == "OK" and r.request_id == "5.000000000"
    m, wind, _ = host.asked[-1]
    s = m.start
    assert math.degrees(s.lat_rad) == pytest.approx(40.59) and s.time_s == NOW_S + 1.0
    assert m.origin_deg == pytest.approx((40.59, -74.17)) and m.departure_time_s == NOW_S + 1.0
    assert m.destination_deg == pytest.approx(DEST) and m.arrival_window_s == (NOW_S + 1200.0, NOW_S + 1260.0)
    # heading: the state's; airspeed: |ground velocity - wind| = |(-50 - 3, 0 - 4)| in the job's field
    assert s.heading_rad == math.pi and s.airspeed_mps == pytest.approx(math.hypot(53.0, 4.0), rel=1e-12)
    assert s.soc == 0.62 and wind.describe() == uniform(3.0, 4.0).describe()
    assert r.details["state_age_s"] == pytest.approx(-1.0)     # stamped 1 s ahead of the service's clock
    assert r.warnings == []


def test_no_state_or_a_stale_one_is_state_unavailable_by_name(host):
    host.service.submit(Job(_template("1.000000000"), "topic", from_state=True))
    r = host.wait_reports(1)
    assert r.status == "STATE_UNAVAILABLE" and not r.ok
    assert r.message == "mission_request from frame 'aircraft': no aircraft_state received"
    assert host.state(40.6, -74.17, NOW_S - 10.0) == ("stale: header.stamp 1699999990.000 s is 10.00 s old on "
                                                       "arrival; at most max_state_age_s 2 s")
    host.service.submit(Job(_template("2.000000000"), "topic", from_state=True))
    r = host.wait_reports(2)
    assert r.status == "STATE_UNAVAILABLE" and "(the last one was rejected: stale: header.stamp" in r.message
    assert r.details["state_rejected"].startswith("stale") and "last aircraft_state rejected (stale" in r.message
    assert host.state(40.6, -74.17, NOW_S) is None      # good on arrival ...
    host.now += 5.0                                     # ... 5 s old when the worker takes the job
    host.service.submit(Job(_template("3.000000000"), "topic", from_state=True))
    r = host.wait_reports(3)
    assert r.status == "STATE_UNAVAILABLE"
    assert r.message.endswith("the latest aircraft_state (stamp 1700000000.000 s) is 5.00 s old; at most "
                              "max_state_age_s 2 s")
    assert [m.request_id for m, _, _ in host.asked] == ["warmup"]        # none of them was planned


def test_a_rejected_state_or_battery_is_named_on_the_plan_made_from_the_last_good_one(host):
    host.inputs.set_configured_soc(0.9)
    host.state(40.6, -74.17, NOW_S)
    host.inputs.reject_state("header.frame_id: 'map'; aircraft_state must be in 'wgs84'")
    host.inputs.set_battery(None, NOW_S, host.now)      # NaN: unknown
    host.service.submit(Job(_template("1.000000000"), "topic", from_state=True))
    r = host.wait_reports(1)
    assert r.status == "OK"
    assert r.details["state_rejected"] == "header.frame_id: 'map'; aircraft_state must be in 'wgs84'"
    assert r.warnings == ["last aircraft_state rejected (header.frame_id: 'map'; aircraft_state must be in 'wgs84'); "
                          "planned from the state stamped 1700000000.000 s",
                          "battery_state percentage unknown (NaN): planned with the configured initial state of "
                          "charge 0.9"]
    assert host.asked[-1][0].start.soc == 0.9           # the configured charge, as the warning says
    host.inputs.set_battery(0.55, NOW_S, host.now)
    host.inputs.reject_battery("percentage: 1.5 outside [0, 1] (the state of charge; NaN = unknown)")
    host.state(40.6, -74.17, NOW_S)                     # a good state clears its rejection
    host.now += 3.0                                     # the charge is 3 s old: still used, with a word
    host.state(40.59, -74.17, host.now)
    host.service.submit(Job(_template("2.000000000"), "topic", from_state=True))
    r = host.wait_reports(2)
    assert "state_rejected" not in r.details and r.details["battery_rejected"].startswith("percentage: 1.5")
    assert r.warnings == ["last battery_state rejected (percentage: 1.5 outside [0, 1] (the state of charge; NaN = "
                          "unknown)); planned with state of charge 0.55",
                          "battery_state is 3.0 s old (max_state_age_s 2 s): planned with its state of charge 0.55"]
    assert host.asked[-1][0].start.soc == 0.55


def test_a_wgs84_request_takes_no_state(host):
    host.state(40.6, -74.17, NOW_S)
    host.service.submit(Job(_mission("1.000000000"), "topic"))
    r = host.wait_reports(1)
    assert host.asked[-1][0].start is None and "state_age_s" not in r.details


# -- re-plans ----------------------------------------------------------------------------------------
def _fly(host, rid="1.000000000", **kw):
    """A wgs84 mission planned and published: the active mission. Returns its trajectory."""
    n = len(host.reported)
    host.service.submit(Job(_mission(rid, **kw), "topic"))
    r = host.wait_reports(n + 1)
    assert r.ok
    return r.trajectory


def _on_plan(tr, k, late_s=0.0, east_m=0.0):
    """The state at sample k of the plan, ``late_s`` later, ``east_m`` east of it (deg, deg, s)."""
    lat, lon = float(tr.lat_rad[k]), float(tr.lon_rad[k])
    lon += east_m / ((geodesy.EARTH_RADIUS_M + ALT) * math.cos(lat))
    return math.degrees(lat), math.degrees(lon), float(tr.t_s[k]) + late_s


def test_a_new_wind_replans_the_active_mission_from_the_next_state_with_its_id_destination_and_rta(host):
    tr = _fly(host, airspeed_mps=None)
    host.state(*_on_plan(tr, 10))
    assert host.service.state_arrived() is None           # on the plan, nothing changed
    host.inputs.set_wind(uniform(0.0, 5.0), host.now)
    job = host.service.state_arrived()                     # the same state again, evaluated after the wind
    assert job is not None and job.replan_reason == "wind_field"
    r = host.wait_reports(2)
    assert r.request_id == "1.000000000" and r.details["replan_reason"] == "wind_field"
    m, wind, warm = host.asked[-1]
    assert m.start is not None and m.origin_deg == pytest.approx(_on_plan(tr, 10)[:2])
    assert m.destination_deg == pytest.approx(DEST) and warm is not None and warm.trajectory is tr
    assert wind.describe() == uniform(0.0, 5.0).describe()
    host.state(*_on_plan(r.trajectory, 2))                 # on the new plan: nothing more
    assert host.service.state_arrived() is None
    assert host.service.status().replan.replans == 1 and host.service.status().replan.active == "1.000000000"


def test_leaving_the_plan_across_or_along_replans_naming_how_far(host):
    tr = _fly(host)
    host.state(*_on_plan(tr, 8, east_m=140.0))
    assert host.service.state_arrived() is None            # 140 m: within replan_cross_track_m 150
    host.state(*_on_plan(tr, 8, east_m=400.0))
    job = host.service.state_arrived()
    assert job.replan_reason == "cross_track 400.0 m > 150 m" and job.from_state
    r = host.wait_reports(2)
    assert r.details["replan_reason"] == "cross_track 400.0 m > 150 m"
    tr2 = r.trajectory
    host.state(*_on_plan(tr2, 6, late_s=30.0))
    assert host.service.state_arrived().replan_reason == "along_track 30.0 s behind the plan > 15 s"
    r = host.wait_reports(3)
    host.state(*_on_plan(r.trajectory, 6, late_s=-20.0))
    assert host.service.state_arrived().replan_reason == "along_track 20.0 s ahead of the plan > 15 s"
    r = host.wait_reports(4)
    host.inputs.set_topic_airspace(_far_zone())           # a new zone set: the zones changed
    host.state(*_on_plan(r.trajectory, 3, east_m=1000.0))
    assert host.service.state_arrived().replan_reason == "airspace; cross_track 1000.0 m > 150 m"
    assert host.wait_reports(5).details["replan_reason"] == "airspace; cross_track 1000.0 m > 150 m"


def test_at_most_one_replan_at_a_time_and_per_interval(host):
    tr = _fly(host)
    host.gate.clear()                                      # the re-plan will be held in the planner
    host.state(*_on_plan(tr, 8, east_m=400.0))
    assert host.service.state_arrived() is not None
    host.state(*_on_plan(tr, 9, east_m=500.0))
    assert host.service.state_arrived() is None            # one is planning
    host.gate.set()
    host.wait_reports(2)
    host.service.update_params({"replan_min_interval_s": 3600.0})
    host.state(*_on_plan(host.reported[-1].trajectory, 5, east_m=900.0))
    assert host.service.state_arrived() is None            # the interval since the last one is not over
    host.service.update_params({"replan_min_interval_s": 0.0})
    reason = host.service.state_arrived().replan_reason                                    # the drift persisted
    assert reason.startswith("cross_track ") and float(reason.split()[1]) == pytest.approx(900.0, abs=0.5)


def test_replan_off_a_state_before_departure_the_last_seconds_and_after_arrival_replan_nothing(host):
    tr = _fly(host)
    host.inputs.set_wind(uniform(0.0, 5.0), host.now)     # a reason there is, but ...
    host.service.update_params({"replan": "off"})
    host.state(*_on_plan(tr, 10))
    assert host.service.state_arrived() is None            # ... off
    host.service.update_params({"replan": "on_change"})
    host.state(*_on_plan(tr, 0, late_s=-1.0))
    assert host.service.state_arrived() is None            # not yet departed on it
    host.state(*_on_plan(tr, 32, late_s=-5.0))
    assert host.service.state_arrived() is None            # 5 s before its end (FINAL_S 10 s)
    host.state(*_on_plan(tr, 32, late_s=1.0))
    assert host.service.state_arrived() is None            # flown: no longer active
    assert host.service.status().replan.active == ""
    host.state(*_on_plan(tr, 10))
    assert host.service.state_arrived() is None


def test_a_failed_replan_keeps_the_active_mission_and_is_reported_with_its_reason(host):
    tr = _fly(host)
    host.service.update_params({"max_state_age_s": 1.0})
    lat, lon, t = _on_plan(tr, 8, east_m=400.0)
    host.now = t            # the state arrives as it is stamped ...
    host.state(lat, lon, t)
    host.now = t + 10.0     # ... and is 10 s old when the worker takes the re-plan it fired (a stalled worker)
    host.service.state_arrived()
    r = host.wait_reports(2)
    assert r.status == "STATE_UNAVAILABLE" and r.details["replan_reason"] == "cross_track 400.0 m > 150 m"
    assert r.message.startswith("re-plan (cross_track 400.0 m > 150 m): the latest aircraft_state")
    assert host.service.status().replan.active == "1.000000000" and not host.service.status().replan.outstanding


def _far_zone():
    return Airspace.from_geojson({"type": "FeatureCollection", "features": [
        {"type": "Feature", "geometry": {"type": "Point", "coordinates": [-73.0, 41.5]},
         "properties": {"name": "far", "radius_m": 500.0}}]}, "airspace topic")


def test_the_same_wind_field_or_zones_again_is_no_change_to_replan_for(host):
    from evtol_wind_planner.wind import GridWind
    lat, lon = np.linspace(40.0, 41.0, 5), np.linspace(-74.5, -73.5, 5)
    wn, we = np.full((5, 5), 3.0), np.full((5, 5), -2.0)
    zones = _far_zone()
    host.inputs.set_wind(GridWind(lat, lon, wn, we, valid_time_s=NOW_S, name="wind_field@a"), host.now)
    host.inputs.set_topic_airspace(zones)
    tr = _fly(host)
    version = host.inputs.wind.version
    # a latched cloud delivered again (another object, the same samples and stamp), the same zones again
    again = GridWind(lat, lon, wn.copy(), we.copy(), valid_time_s=NOW_S, name="wind_field@a")
    host.inputs.set_wind(again, host.now + 5)
    host.inputs.set_topic_airspace(Airspace(zones.zones, "airspace topic"))
    assert host.inputs.wind.version == version and host.inputs.wind.received_s == host.now   # as old as it was
    host.state(*_on_plan(tr, 10))
    assert host.service.state_arrived() is None
    # one sample different: a new field
    we2 = we.copy()
    we2[2, 2] += 0.5
    host.inputs.set_wind(GridWind(lat, lon, wn, we2, valid_time_s=NOW_S, name="wind_field@a"), host.now + 6)
    assert host.inputs.wind.version == version + 1
    assert host.service.state_arrived().replan_reason == "wind_field"
