"""The request queue and its worker (evtol_wind_planner.service) as plain Python: no rclpy, no solver. The
wind and zone rules are unit-tested in test_inputs.py; here, what a job the worker takes gets of them.

The planner is a stand-in function, publishing and reporting append to lists; every rule of the README's
"ROS 2 interface" queue section is exercised through the public API (submit, queued, configure, ...).
"""

import math
import subprocess
import sys
import threading
import time

import pytest

from evtol_wind_planner.mission import Mission
from evtol_wind_planner.result import PlanResult
from evtol_wind_planner.service import Job, PlanService
from evtol_wind_planner.wind import uniform

PARAMS = {"mode": "wind_optimal", "speed": "fixed", "default_wind": "calm", "queue_size": 2,
          "max_request_age_s": 60.0, "solve_time_limit_s": 5.0, "max_departure_lag_s": 300.0,
          "max_wind_age_s": 3600.0}
NOW_S = 1_700_000_000.0                      # the host clock the service is given (epoch s)


class StampedWind:
    """A stand-in field with a valid time (the service reads only ``valid_time_s`` and ``describe()``)."""

    def __init__(self, valid_time_s, name="wind_field@x"):
        self.valid_time_s, self.name = valid_time_s, name

    def describe(self):
        return self.name


def _mission(rid, lon=-73.5, departure_s=NOW_S):
    return Mission.from_degrees((40.7, -74.2), (40.7, lon), departure_time_s=departure_s, request_id=rid)


def _ok(mission, wind, mode, speed, max_wall_time_s=None, airspace=None):
    """A stand-in planner: an OK result that records what it was asked (no solve)."""
    return PlanResult(status="OK", message=f"planned with {wind.describe()}", mode=mode, speed=speed,
                      wind_source=wind.describe(), request_id=mission.request_id,
                      details={"asked": (mission.destination_deg[1], max_wall_time_s),
                               "zones": tuple(z.name for z in airspace.zones) if airspace is not None else None})


class Host:
    """What the node would be: lists instead of publishers, a fixed clock."""

    def __init__(self, plan=_ok, **params):
        self.published, self.reported, self.errors, self.published_zones = [], [], [], []
        self.plan = plan
        self.cv = threading.Condition()
        self.now = NOW_S
        self.service = PlanService({**PARAMS, **params}, publish=self.publish, report=self.report,
                                   now_s=lambda: self.now, log_error=self.errors.append, name="test")

    def publish(self, result, wind, zones=None):
        self.published.append((result.request_id, wind.name))
        self.published_zones.append(tuple(z.name for z in zones.zones) if zones is not None else None)
        return time.monotonic()

    def report(self, result):
        with self.cv:
            self.reported.append(result)
            self.cv.notify_all()

    def statuses(self):
        return [(r.request_id, r.status) for r in self.reported]

    def wait_reports(self, n, timeout_s=30.0):
        with self.cv:
            assert self.cv.wait_for(lambda: len(self.reported) >= n, timeout_s), self.statuses()

    def start(self):
        ok, reason, warm = self.service.configure(lambda: self.plan, _mission("warmup"), timeout_s=30.0)
        assert ok, reason
        self.service.activate()
        return warm


@pytest.fixture
def host():
    h = Host()
    yield h
    h.service.stop()


def test_service_module_imports_no_ros():
    code = ("import sys, evtol_wind_planner.service; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('rclpy', 'msg_adapters') or '_msgs' in m))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_unconfigured_service_rejects_with_inactive(host):
    host.service.submit(Job(_mission("1.000000000"), "topic"))
    assert host.statuses() == [("1.000000000", "INACTIVE")]
    assert "unconfigured" in host.reported[0].message
    assert host.service.queued() == [] and host.published == []
    assert host.service.status().received == 1 and host.service.status().failed == 1


def test_same_request_id_supersedes_in_place_and_overflow_is_reported(host):
    host.service.activate()                   # active, but no worker: the queue only fills
    host.service.submit(Job(_mission("1.000000000", lon=-73.5), "topic"))
    host.service.submit(Job(_mission("2.000000000"), "topic"))
    host.service.submit(Job(_mission("1.000000000", lon=-73.6), "topic"))    # replaces the first, keeps its place
    assert host.statuses() == [("1.000000000", "SUPERSEDED")]
    assert "same id 1.000000000" in host.reported[0].message
    queued = host.service.queued()
    assert [m.request_id for m in queued] == ["1.000000000", "2.000000000"]
    assert queued[0].destination_deg[1] == pytest.approx(-73.6)
    host.service.submit(Job(_mission("1.000000000"), "service"))   # another kind: not the same request
    assert host.statuses()[-1] == ("1.000000000", "QUEUE_OVERFLOW")
    assert "queue full (2 of queue_size 2)" in host.reported[-1].message
    assert len(host.service.queued()) == 2


@pytest.mark.parametrize("rid", ["0.000000000", ""])
def test_unset_stamps_are_not_ids_and_never_supersede(rid):
    h = Host(queue_size=3)
    h.service.activate()
    h.service.submit(Job(_mission(rid), "topic"))
    h.service.submit(Job(_mission(rid), "topic"))
    assert len(h.service.queued()) == 2 and h.reported == []


def test_deactivate_reports_every_queued_job_inactive(host):
    host.service.activate()
    done = []
    host.service.submit(Job(_mission("1.000000000"), "topic"))
    host.service.submit(Job(_mission("2.000000000"), "service", on_done=done.append))
    host.service.deactivate()
    assert host.statuses() == [("1.000000000", "INACTIVE"), ("2.000000000", "INACTIVE")]
    assert "deactivated before this request started" in host.reported[0].message
    assert host.service.queued() == [] and host.service.status().state == "inactive"
    assert [j.result.status for j in done] == ["INACTIVE"]      # a waiting service call is answered


def test_worker_plans_in_order_publishes_topic_jobs_only_and_answers_service_jobs(host):
    warm = host.start()
    assert warm.ok and warm.request_id == "warmup" and host.reported == []   # the warm-up is not reported
    assert host.service.status().state == "active"
    answered = threading.Event()
    job = Job(_mission("2.000000000", lon=-73.7), "service", on_done=lambda j: answered.set())
    host.service.submit(Job(_mission("1.000000000", lon=-73.6), "topic"))
    host.service.submit(job)
    host.wait_reports(2)
    assert answered.wait(10) and job.result.status == "OK"
    assert host.statuses() == [("1.000000000", "OK"), ("2.000000000", "OK")]
    assert host.published == [("1.000000000", "calm")]        # the service answer is not published
    assert host.reported[0].details["asked"] == (pytest.approx(-73.6), 5.0)   # solve_time_limit_s passed on
    for r in host.reported:
        assert r.details["queue_wait_ms"] >= 0
    assert "publish_ms" in host.reported[0].details and "publish_ms" not in host.reported[1].details
    s = host.service.status()
    assert (s.received, s.ok, s.failed, s.last.request_id) == (2, 2, 0, "2.000000000")


def test_a_request_that_waited_too_long_is_stale(host):
    host.start()
    host.service.update_params({"max_request_age_s": 1.0})
    host.service.submit(Job(_mission("1.000000000"), "topic", received_s=time.monotonic() - 5.0))
    host.wait_reports(1)
    assert host.statuses() == [("1.000000000", "STALE_REQUEST")] and host.published == []
    assert "more than max_request_age_s 1 s" in host.reported[0].message
    host.service.update_params({"max_request_age_s": 0.0})     # 0 = no limit
    host.service.submit(Job(_mission("2.000000000"), "topic", received_s=time.monotonic() - 1e5))
    host.wait_reports(2)
    assert host.statuses()[-1] == ("2.000000000", "OK")


def test_departure_too_far_in_the_past(host):
    assert host.service.departure_failure(_mission("1.0", departure_s=NOW_S - 299.0), "poses[0]") is None
    r = host.service.departure_failure(_mission("1.0", departure_s=NOW_S - 301.0), "poses[0]")
    assert r.status == "DEPARTURE_IN_PAST"
    assert "poses[0].header.stamp (departure time)" in r.message and "301.0 s in the past" in r.message
    host.service.update_params({"max_departure_lag_s": 0.0})
    assert host.service.departure_failure(_mission("1.0", departure_s=0.0), "start") is None


def test_plan_with_an_old_topic_field_carries_its_age_and_a_stale_warning(host):
    host.start()
    warning = host.service.inputs.set_wind(StampedWind(NOW_S - 7200.0), NOW_S - 10.0, max_wind_age_s=3600.0)
    assert warning == "stale wind: wind_field@x is 7190.0 s old (valid time vs now; max_wind_age_s 3600 s)"
    host.service.submit(Job(_mission("1.000000000"), "topic"))
    host.wait_reports(1)
    r = host.reported[0]
    assert r.status == "OK" and r.details["wind_age_s"] == pytest.approx(7200.0)
    assert r.details["warnings"] == [f"stale wind: {r.wind_source} is 7200.0 s old (departure time minus the "
                                     f"field's valid time); max_wind_age_s 3600 s"]
    assert "; WARN stale wind" in r.message
    s = host.service.status()
    assert s.wind_from_topic and s.wind_age_s == pytest.approx(7200.0) and s.wind_stale
    host.service.update_params({"max_wind_age_s": 0.0})
    assert not host.service.status().wind_stale


def test_default_wind_follows_the_parameter_until_a_field_arrives(host):
    host.service.update_params({"default_wind": "dfw"})
    assert host.service.status().wind.name == "dfw"
    assert host.service.inputs.reject_wind("bad cloud") == host.service.status().wind.describe()
    s = host.service.status()
    assert s.winds_rejected == 1 and s.wind_error == "last wind_field rejected: bad cloud"
    field = uniform(0.0, 0.0, name="wind_field")
    assert host.service.inputs.set_wind(field, NOW_S) is None        # no valid time: 0 s old on arrival
    host.service.update_params({"default_wind": "ny"})
    s = host.service.status()
    assert s.wind is field and s.wind_error == "" and s.wind_received_s == NOW_S


def test_jobs_take_the_inputs_the_service_was_given_and_the_status_shows_them():
    from evtol_wind_planner.inputs import PlanInputs

    inputs = PlanInputs("calm")
    h = Host()
    h.service = PlanService(PARAMS, publish=h.publish, report=h.report, now_s=lambda: NOW_S, inputs=inputs)
    assert h.service.inputs is inputs
    h.start()
    inputs.set_wind(uniform(0.0, 7.0, name="wind_field"), NOW_S)
    inputs.reject_wind("bad cloud")
    h.service.submit(Job(_mission("1.000000000"), "topic"))
    h.wait_reports(1)
    r = h.reported[0]
    assert r.wind_source == "wind_field (uniform W_N=0 m/s, W_E=7 m/s)" and r.details["wind_rejected"] == "bad cloud"
    assert r.details["wind_age_s"] == pytest.approx(0.0)
    s = h.service.status()
    assert (s.wind.name, s.wind_from_topic, s.wind_received_s, s.winds_rejected) == ("wind_field", True, NOW_S, 1)
    assert s.wind_error == "last wind_field rejected: bad cloud" and s.airspace == inputs.airspace
    h.service.stop()


def test_a_solver_exception_and_a_publish_failure_become_reports():
    def plan(mission, *a, **kw):
        if mission.request_id == "1.000000000":
            raise ZeroDivisionError("boom")
        return _ok(mission, *a, **kw)

    h = Host(plan=plan)
    h.start()
    h.service.submit(Job(_mission("1.000000000"), "topic"))
    h.wait_reports(1)
    assert h.statuses() == [("1.000000000", "SOLVER_ERROR")] and h.reported[0].message == "ZeroDivisionError: boom"
    h.service.stop()

    def bad_publish(result, wind, zones):
        raise ValueError("stamp 1e30 s does not fit a Time")

    g = Host()
    g.service = PlanService(PARAMS, publish=bad_publish, report=g.report, now_s=lambda: NOW_S)
    g.start()
    g.service.submit(Job(_mission("2.000000000"), "topic"))
    g.wait_reports(1)
    r = g.reported[0]
    assert r.status == "SOLVER_ERROR" and r.message == "plan not publishable: stamp 1e30 s does not fit a Time"
    assert r.details["queue_wait_ms"] >= 0          # the timing survives the conversion to a failure
    g.service.stop()


def test_a_planner_that_cannot_be_built_fails_the_warm_up():
    h = Host()

    def make():
        raise MemoryError("no room")

    ok, reason, warm = h.service.configure(make, _mission("warmup"), timeout_s=30.0)
    assert not ok and reason == ("warm-up plan failed: RuntimeError: the planner could not be built: "
                                 "MemoryError: no room")
    assert warm.status == "SOLVER_ERROR" and h.service.status().state == "unconfigured"
    assert not h.service.worker_alive


def test_one_worker_only_configure_refused_while_the_previous_is_inside_a_solve():
    entered, release = threading.Event(), threading.Event()

    def held(mission, *a, **kw):
        if mission.request_id == "held":
            entered.set()
            release.wait(30)
        return _ok(mission, *a, **kw)

    h = Host(plan=held)
    h.start()
    h.service.submit(Job(_mission("held"), "topic"))
    assert entered.wait(10)
    h.service.stop(join=False)                       # told to stop, but still inside the solve
    assert h.service.worker_alive
    ok, reason, _ = h.service.configure(lambda: _ok, _mission("warmup"))
    assert not ok and reason == "the previous worker is still finishing a solve; configure again later"
    release.set()
    h.wait_reports(1)
    h.service.stop()
    assert not h.service.worker_alive
    ok, reason, _ = h.service.configure(lambda: _ok, _mission("warmup"), timeout_s=30.0)
    assert ok, reason                                # once it has ended, a new worker may start
    h.service.stop()


def test_a_stop_during_the_warm_up_ends_configure_at_once_and_the_worker_finishes_on_its_own():
    """The process's signal handling (nodes/process.py) stops the service from another thread while
    configure waits for the warm-up: configure returns at once instead of after the warm-up solve."""
    entered, release = threading.Event(), threading.Event()

    def held(mission, *a, **kw):
        entered.set()
        release.wait(30)
        return _ok(mission, *a, **kw)

    h = Host(plan=held)
    got = []
    t = threading.Thread(target=lambda: got.append(h.service.configure(lambda: held, _mission("warmup"),
                                                                       timeout_s=30.0)))
    t.start()
    assert entered.wait(10)
    t0 = time.monotonic()
    h.service.stop(join=False)
    t.join(10)
    assert not t.is_alive() and time.monotonic() - t0 < 5.0
    assert got == [(False, "stopped during the warm-up plan", None)]
    assert h.service.status().state == "unconfigured" and h.service.worker_alive   # still inside its solve
    release.set()
    h.service.stop()
    assert not h.service.worker_alive and h.reported == []


def test_job_kind_is_checked():
    with pytest.raises(ValueError, match=r"Job.kind: 'email' unknown"):
        Job(_mission("1"), "email")
    assert math.isnan(Job(_mission("1"), "topic").started_s)


# -- a rejected wind_field (issue 10, item 2) -------------------------------------------------------------
CALM = "calm (uniform W_N=0 m/s, W_E=0 m/s)"       # how the embedded default (PARAMS) describes itself
MISSING = "fields: missing field 'wind_east'; the cloud has ['latitude', 'longitude', 'wind_north']"


def test_while_the_last_wind_field_is_rejected_every_plan_names_it_and_a_good_field_clears_it():
    def plan(mission, *a, **kw):   # request 3 fails in the solver: the rejection is named on failures too
        r = _ok(mission, *a, **kw)
        return PlanResult.failure("INFEASIBLE", "no", r.mode, r.speed, r.wind_source,
                                  request_id=r.request_id) if mission.request_id == "3.000000000" else r

    h = Host(plan=plan)
    h.start()
    h.service.submit(Job(_mission("1.000000000"), "topic"))
    h.wait_reports(1)
    assert h.reported[0].details.get("warnings") is None and "wind_rejected" not in h.reported[0].details
    assert h.service.inputs.reject_wind(MISSING) == CALM
    for k in (2, 3):
        h.service.submit(Job(_mission(f"{k}.000000000"), "topic"))
    h.wait_reports(3)
    ok, failed = h.reported[1:3]
    warning = f"last wind_field rejected ({MISSING}); planned in {CALM}"
    assert ok.status == "OK" and ok.details["warnings"] == [warning] and ok.details["wind_rejected"] == MISSING
    assert ok.message == f"planned with {CALM}; WARN {warning}"
    assert h.published == [("1.000000000", "calm"), ("2.000000000", "calm")]   # still planned and published
    assert failed.status == "INFEASIBLE" and failed.message == f"no; WARN {warning}"
    assert h.service.status().wind_error == f"last wind_field rejected: {MISSING}"   # /diagnostics: ERROR
    good = uniform(0.0, 3.0, name="wind_field")
    h.service.inputs.set_wind(good, NOW_S)
    h.service.submit(Job(_mission("4.000000000"), "topic"))
    h.wait_reports(4)
    clean = h.reported[3]
    assert clean.status == "OK" and "warnings" not in clean.details and "wind_rejected" not in clean.details
    assert "WARN" not in clean.message and h.service.status().wind_error == ""
    h.service.inputs.reject_wind("data: 6720 bytes, expected 6760")   # now the kept field is the good topic field
    h.service.submit(Job(_mission("5.000000000"), "service"))
    h.wait_reports(5)
    assert h.reported[4].details["warnings"] == [
        "last wind_field rejected (data: 6720 bytes, expected 6760); planned in wind_field (uniform W_N=0 m/s, "
        "W_E=3 m/s)"]
    h.service.stop()


def test_a_rejection_during_a_solve_changes_the_next_request_not_the_one_in_flight():
    entered, release = threading.Event(), threading.Event()

    def held(mission, *a, **kw):
        if mission.request_id in ("1.000000000", "3.000000000"):
            entered.set()
            release.wait(30)
        return _ok(mission, *a, **kw)

    h = Host(plan=held)
    h.start()
    h.service.submit(Job(_mission("1.000000000"), "topic"))
    assert entered.wait(10)
    h.service.inputs.reject_wind("bad cloud")                 # arrives while request 1 is being solved
    h.service.submit(Job(_mission("2.000000000"), "topic"))
    entered.clear()
    release.set()
    h.wait_reports(2)
    assert "warnings" not in h.reported[0].details      # planned in a field nobody had rejected yet
    assert h.reported[1].details["wind_rejected"] == "bad cloud"
    # the other way round: taken while the rejection stood, a good field arrives during its solve
    release.clear()
    h.service.submit(Job(_mission("3.000000000"), "topic"))
    assert entered.wait(10)
    h.service.inputs.set_wind(uniform(1.0, 0.0, name="wind_field"), NOW_S)
    h.service.submit(Job(_mission("4.000000000"), "topic"))
    release.set()
    h.wait_reports(4)
    assert h.reported[2].details["warnings"] == [f"last wind_field rejected (bad cloud); planned in {CALM}"]
    assert h.reported[2].wind_source == CALM
    assert h.reported[3].wind_source == "wind_field (uniform W_N=1 m/s, W_E=0 m/s)"
    assert "warnings" not in h.reported[3].details
    h.service.stop()


def test_a_plan_that_cannot_be_published_keeps_its_warnings():
    def bad_publish(result, wind, zones):
        raise ValueError("stamp 1e30 s does not fit a Time")

    h = Host()
    h.service = PlanService(PARAMS, publish=bad_publish, report=h.report, now_s=lambda: NOW_S)
    h.start()
    h.service.inputs.reject_wind("bad cloud")
    h.service.submit(Job(_mission("1.000000000"), "topic"))
    h.wait_reports(1)
    r = h.reported[0]
    warning = f"last wind_field rejected (bad cloud); planned in {CALM}"
    assert r.status == "SOLVER_ERROR" and r.message == f"plan not publishable: stamp 1e30 s does not fit a Time; " \
                                                       f"WARN {warning}"
    assert r.details["warnings"] == [warning] and r.details["wind_rejected"] == "bad cloud"
    h.service.stop()


def test_the_profile_parameter_reaches_the_planner_and_is_checked():
    asked = []

    def recording(mission, wind, mode, speed, max_wall_time_s=None, **kw):
        asked.append(kw.get("profile", "cruise"))
        return _ok(mission, wind, mode, speed, max_wall_time_s)

    for profile, expected in (("full", "full"), ("cruise", "cruise")):
        h = Host(plan=recording, profile=profile)
        try:
            h.start()
            h.service.submit(Job(_mission("1.000000000"), "topic"))
            h.wait_reports(1)
        finally:
            h.service.stop()
        assert asked[-2:] == [expected, expected]      # the warm-up and the request
    from evtol_wind_planner.nodes.parameters import check, spec

    assert spec()["profile"][0] == "cruise"
    assert check("profile", "full") is None and "climb" in check("profile", "climb")
