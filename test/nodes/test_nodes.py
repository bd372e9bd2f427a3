"""Launch tests: wind_field_node, planner_node and great_circle_node as real processes, driven over DDS.

The tests run in file order against one set of processes (module fixtures): plans for the paper's NY missions,
the late joiner, ~/get_plan during a topic solve, a wind update, parameters, queue and age reports, the
lifecycle, and finally the shutdown by signal.
"""

import math
import signal

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState
from nav_msgs.msg import Path
from nav_msgs.srv import GetPlan
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import NavSatFix, PointCloud2

from evtol_wind_planner import geodesy
from evtol_wind_planner.config import load_aircraft
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.paper import routes
from msg_adapters.mission import mission_to_path
from msg_adapters.path import enu_path_arrays, geodetic_path_arrays, navsatfix_to_origin
from msg_adapters.report import status_values
from msg_adapters.stamps import s_to_time
from msg_adapters.wind_cloud import cloud_to_grid

pytestmark = [pytest.mark.ros]

ALT = load_aircraft().cruise_altitude_m   # the nodes' cruise altitude: config/aircraft.yaml is its source
PLANNERS = {"wind_optimal": "wind_optimal_planner", "great_circle": "great_circle_planner"}
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
KEEP = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
REQ = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
DEPARTURE_S = 1_700_000_000.0
# the missions here depart at a fixed epoch in the past (reproducible stamps): no departure-lag limit
NODE_PARAMS = {name: {"max_departure_lag_s": 0.0} for name in ("planner_node", "great_circle_node")}


def _rid(sec):
    return f"{sec}.000000000"


@pytest.fixture(scope="module")
def io(probe):
    """Subscriptions to every output, a mission publisher, all matched before the first request."""
    probe.subscribe(PointCloud2, "wind_field", KEEP, key="wind")
    probe.subscribe(DiagnosticArray, "/diagnostics", QoSProfile(depth=100), key="diag")
    subs = []
    for mode, node in PLANNERS.items():
        for topic in ("path", "path_geodetic", "enu_origin"):
            t = NavSatFix if topic == "enu_origin" else Path
            subs.append(probe.subscribe(t, f"/{node}/{topic}", KEEP, key=f"{mode}/{topic}"))
        subs.append(probe.subscribe(DiagnosticArray, f"/{node}/plan_report", QoSProfile(depth=100),
                                    key=f"{mode}/report"))
    pub = probe.node.create_publisher(Path, "mission_request", REQ)
    probe.wait_matched(pub, 2, 60, "both planners subscribed to mission_request")
    for s in subs:
        probe.wait_matched(s, 1, 60, f"the publisher of {s.topic_name}")
    return pub


def reports(probe, mode, rid=None):
    out = [s for m in probe.msgs[f"{mode}/report"] for s in m.status]
    return [s for s in out if rid is None or status_values(s)["request_id"] == rid]


def wait_reports(probe, mode, rids, timeout_s=240):
    probe.wait(lambda: all(reports(probe, mode, r) for r in rids), timeout_s, f"{mode} reports for {rids}")
    return {r: reports(probe, mode, r)[-1] for r in rids}


def wait_wind(probe, fragment, timeout_s=60):
    """Both planners announce (on /diagnostics) a wind source containing ``fragment``."""
    def seen(node):
        for m in probe.msgs["diag"]:
            for s in m.status:
                if s.name == f"{node}: wind field" and fragment in {kv.key: kv.value for kv in s.values}["wind source"]:
                    return True
        return False
    probe.wait(lambda: all(seen(n) for n in PLANNERS.values()), timeout_s, f"planners using wind {fragment!r}")


def path_for(probe, mode, rid, topic="path_geodetic"):
    probe.wait(lambda: any(_stamp_id(p) == rid for p in probe.msgs[f"{mode}/{topic}"]), 120, f"{mode} {topic} {rid}")
    return [p for p in probe.msgs[f"{mode}/{topic}"] if _stamp_id(p) == rid][-1]


def _stamp_id(msg):
    return f"{msg.header.stamp.sec}.{msg.header.stamp.nanosec:09d}"


def mission(route, sec, departure_s=DEPARTURE_S):
    return Mission.from_degrees(route.origin_deg, route.destination_deg, departure_time_s=departure_s,
                                request_id=_rid(sec))


def set_params(probe, node, **values):
    req = SetParameters.Request(parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in values.items()])
    return probe.call(SetParameters, f"/{node}/set_parameters", req).results


# -- plans -----------------------------------------------------------------------------------------
@pytest.mark.timeout(600)
def test_ny_missions_plan_on_both_planners_and_match_the_core(probe, io, core_planner):
    probe.wait(lambda: probe.msgs["wind"], 60, "the latched wind_field")
    wind = cloud_to_grid(probe.msgs["wind"][-1])
    wait_wind(probe, "wind_field")
    ny = routes("ny")
    ids = [_rid(101 + k) for k in range(len(ny))]
    for k, r in enumerate(ny):
        io.publish(mission_to_path(mission(r, 101 + k), ALT))
    core = {(mode, k): core_planner.plan(mission(r, 101 + k), wind, mode, "fixed")
            for k, r in enumerate(ny) for mode in PLANNERS}   # the core, same missions and the same wind
    got = {mode: wait_reports(probe, mode, ids) for mode in PLANNERS}
    for k, r in enumerate(ny):
        energy = {}
        for mode in PLANNERS:
            v = status_values(got[mode][ids[k]])
            assert v["status"] == "OK", (mode, r.scenario, got[mode][ids[k]].message)
            assert v["mode"] == mode and v["speed"] == "fixed" and v["wind_source"].startswith("wind_field")
            ref = core[(mode, k)]
            assert ref.ok
            assert v["energy_MJ"] == pytest.approx(ref.summary.energy_MJ, rel=1e-6)
            assert v["duration_s"] == pytest.approx(ref.summary.duration_s, rel=1e-6)
            energy[mode] = v["energy_MJ"]
            # the report's latency breakdown (ms): the plan contains the solve; waiting and publishing took time
            assert v["plan_time_ms"] >= v["solve_time_ms"] > 0 and v["queue_wait_ms"] >= 0 and v["publish_ms"] > 0
            # geodetic path: begins at the origin, ends within 50 m of the destination, increasing stamps
            g = geodetic_path_arrays(path_for(probe, mode, ids[k]))
            la, lo = np.radians(g["lat_deg"]), np.radians(g["lon_deg"])
            (la0, lo0), (la1, lo1) = np.radians(r.origin_deg), np.radians(r.destination_deg)
            assert geodesy.distance_m(la[0], lo[0], la0, lo0, ALT) < 1.0
            assert geodesy.distance_m(la[-1], lo[-1], la1, lo1, ALT) < 50.0
            assert np.all(np.diff(g["t_s"]) > 0) and g["t_s"][0] == pytest.approx(DEPARTURE_S, abs=1e-6)
            assert g["t_s"][-1] - g["t_s"][0] == pytest.approx(ref.summary.duration_s, rel=1e-6)
            np.testing.assert_allclose(g["lat_deg"], np.degrees(ref.trajectory.lat_rad), atol=1e-7)
            # the map path: starts at the announced ENU origin, ends at the destination
            origin = navsatfix_to_origin(probe.msgs[f"{mode}/enu_origin"][-1])
            e = enu_path_arrays(path_for(probe, mode, ids[k], "path"), origin)
            assert math.hypot(e["x_m"][0], e["y_m"][0]) < 1.0
            assert geodesy.distance_m(np.radians(e["lat_deg"][-1]), np.radians(e["lon_deg"][-1]), la1, lo1, ALT) < 50.0
            assert np.all(np.diff(e["t_s"]) > 0)
        assert energy["wind_optimal"] <= energy["great_circle"] * (1 + 1e-9), r.scenario
    # the headwind route is where the wind-optimal path gains most (paper, Fig. 7)
    assert status_values(got["wind_optimal"][ids[1]])["energy_MJ"] < status_values(got["great_circle"][ids[1]])["energy_MJ"] * 0.995


@pytest.mark.timeout(120)
def test_late_joining_subscriber_gets_the_last_path(probe, io):
    for mode, node in PLANNERS.items():
        key = f"late/{mode}"
        sub = probe.subscribe(Path, f"/{node}/path_geodetic", LATCHED, key=key)
        probe.wait(lambda: probe.msgs[key], 60, f"the latched path of {node}")
        last = probe.msgs[f"{mode}/path_geodetic"][-1]
        got = probe.msgs[key][0]
        assert _stamp_id(got) == _stamp_id(last) == _rid(103)
        assert [p.pose.position.y for p in got.poses] == [p.pose.position.y for p in last.poses]
        probe.node.destroy_subscription(sub)


@pytest.mark.timeout(300)
def test_get_plan_answers_with_the_topic_path_while_a_topic_request_is_solved(probe, io):
    r = routes("ny")[1]
    for sec in (211, 212, 201):   # a few topic requests ahead in the queue, 201 the same mission as the call
        io.publish(mission_to_path(mission(r, sec), ALT))
    req = GetPlan.Request()
    m = mission_to_path(mission(r, 202), ALT)
    req.start, req.goal = m.poses[0], m.poses[-1]
    req.goal.header.stamp = s_to_time(202.0)
    client = probe.node.create_client(GetPlan, "/wind_optimal_planner/get_plan")
    assert client.wait_for_service(timeout_sec=60)
    future = client.call_async(req)
    solving = not reports(probe, "wind_optimal", _rid(201))  # the topic request is still being planned
    response = probe.result(future, 240, "the get_plan answer")
    topic = path_for(probe, "wind_optimal", _rid(201))
    assert solving
    assert response.plan.header.frame_id == "wgs84" and len(response.plan.poses) == len(topic.poses) > 2
    a, b = geodetic_path_arrays(response.plan), geodetic_path_arrays(topic)
    for k in ("t_s", "lat_deg", "lon_deg", "alt_m", "heading_rad"):
        np.testing.assert_allclose(a[k], b[k], rtol=0, atol=1e-9)
    rep = wait_reports(probe, "wind_optimal", [_rid(202)])[_rid(202)]
    assert status_values(rep)["status"] == "OK"
    # the service answer is not published on the topics
    assert not any(_stamp_id(p) == _rid(202) for p in probe.msgs["wind_optimal/path_geodetic"])
    probe.node.destroy_client(client)


@pytest.mark.timeout(300)
def test_wind_update_between_two_requests_changes_the_second_plan(probe, io, core_planner):
    r = routes("ny")[0]
    io.publish(mission_to_path(mission(r, 301), ALT))
    first = status_values(wait_reports(probe, "great_circle", [_rid(301)])[_rid(301)])
    n_wind = len(probe.msgs["wind"])
    res = set_params(probe, "wind_field_source", field="uniform", uniform_wind_north_mps=0.0,
                     uniform_wind_east_mps=-20.0, valid_time_s=DEPARTURE_S)
    assert res[0].successful, res[0].reason
    probe.wait(lambda: len(probe.msgs["wind"]) > n_wind, 60, "the republished wind_field")
    wait_wind(probe, "wind_field@1700000000")
    io.publish(mission_to_path(mission(r, 302), ALT))
    second = status_values(wait_reports(probe, "great_circle", [_rid(302)])[_rid(302)])
    assert first["status"] == second["status"] == "OK"
    assert second["wind_source"] != first["wind_source"] and "@1700000000" in second["wind_source"]
    # a 20 m/s headwind on an eastbound route: more energy than in the NY field
    assert second["energy_MJ"] > first["energy_MJ"] * 1.2
    ref = core_planner.plan(mission(r, 302), cloud_to_grid(probe.msgs["wind"][-1]), "great_circle", "fixed")
    assert second["energy_MJ"] == pytest.approx(ref.summary.energy_MJ, rel=1e-6)


@pytest.mark.timeout(120)
def test_parameters_are_validated_with_a_reason(probe, io):
    res = set_params(probe, "wind_optimal_planner", speed="warp")
    assert not res[0].successful and "speed" in res[0].reason and "warp" in res[0].reason
    res = set_params(probe, "wind_optimal_planner", default_wind="mars")
    assert not res[0].successful and "default_wind" in res[0].reason
    res = set_params(probe, "wind_optimal_planner", queue_size=0)
    assert not res[0].successful
    res = set_params(probe, "wind_optimal_planner", autostart=False)
    assert not res[0].successful  # read-only
    res = set_params(probe, "wind_field_source", field="jupiter")
    assert not res[0].successful and "field" in res[0].reason


@pytest.mark.timeout(300)
def test_queue_overflow_and_stale_requests_are_reported(probe, io):
    assert set_params(probe, "great_circle_planner", queue_size=1)[0].successful
    r = routes("ny")[2]
    ids = [_rid(401 + k) for k in range(8)]   # a burst: the worker cannot finish one solve per message
    for k in range(8):
        io.publish(mission_to_path(mission(r, 401 + k), ALT))
    got = wait_reports(probe, "great_circle", ids)
    status = [status_values(got[i])["status"] for i in ids]
    assert all(len(reports(probe, "great_circle", i)) == 1 for i in ids)   # one report each, none dropped
    assert "QUEUE_OVERFLOW" in status and status[0] == "OK" and set(status) <= {"OK", "QUEUE_OVERFLOW"}
    over = [got[i] for i in ids if status_values(got[i])["status"] == "QUEUE_OVERFLOW"][0]
    assert over.level == b"\x02" and "queue full" in over.message
    assert set_params(probe, "great_circle_planner", queue_size=10, max_request_age_s=1e-9)[0].successful
    io.publish(mission_to_path(mission(r, 450), ALT))
    stale = wait_reports(probe, "great_circle", [_rid(450)])[_rid(450)]
    assert set_params(probe, "great_circle_planner", max_request_age_s=60.0)[0].successful
    assert status_values(stale)["status"] == "STALE_REQUEST" and stale.level == b"\x02"


def _transition(probe, node, tid):
    return probe.call(ChangeState, f"/{node}/change_state",
                      ChangeState.Request(transition=Transition(id=tid)), timeout_s=120).success


def _state(probe, node):
    return probe.call(GetState, f"/{node}/get_state", GetState.Request()).current_state.id


@pytest.mark.timeout(400)
def test_lifecycle_transitions_and_inactive_reports(probe, io):
    node, r = "great_circle_planner", routes("ny")[2]
    assert _state(probe, node) == State.PRIMARY_STATE_ACTIVE          # autostart
    assert _transition(probe, node, Transition.TRANSITION_DEACTIVATE)
    assert _transition(probe, node, Transition.TRANSITION_CLEANUP)
    assert _state(probe, node) == State.PRIMARY_STATE_UNCONFIGURED
    assert _transition(probe, node, Transition.TRANSITION_CONFIGURE)
    assert _state(probe, node) == State.PRIMARY_STATE_INACTIVE
    assert _transition(probe, node, Transition.TRANSITION_ACTIVATE)
    assert _state(probe, node) == State.PRIMARY_STATE_ACTIVE
    io.publish(mission_to_path(mission(r, 501), ALT))
    assert status_values(wait_reports(probe, "great_circle", [_rid(501)])[_rid(501)])["status"] == "OK"
    assert _transition(probe, node, Transition.TRANSITION_DEACTIVATE)
    assert _state(probe, node) == State.PRIMARY_STATE_INACTIVE
    # inactive: a topic request and a service call each get an explicit INACTIVE ERROR report
    n_paths = len(probe.msgs["great_circle/path_geodetic"])
    io.publish(mission_to_path(mission(r, 502), ALT))
    rep = wait_reports(probe, "great_circle", [_rid(502)])[_rid(502)]
    assert status_values(rep)["status"] == "INACTIVE" and rep.level == b"\x02" and "inactive" in rep.message
    req = GetPlan.Request()
    m = mission_to_path(mission(r, 503), ALT)
    req.start, req.goal = m.poses[0], m.poses[-1]
    req.goal.header.stamp = s_to_time(503.0)
    resp = probe.call(GetPlan, f"/{node}/get_plan", req)
    assert len(resp.plan.poses) == 0
    assert status_values(wait_reports(probe, "great_circle", [_rid(503)])[_rid(503)])["status"] == "INACTIVE"
    assert len(probe.msgs["great_circle/path_geodetic"]) == n_paths
    assert _transition(probe, node, Transition.TRANSITION_ACTIVATE)
    assert _transition(probe, node, Transition.TRANSITION_DEACTIVATE)
    assert _transition(probe, node, Transition.TRANSITION_CLEANUP)
    assert _state(probe, node) == State.PRIMARY_STATE_UNCONFIGURED
    io.publish(mission_to_path(mission(r, 504), ALT))
    assert "unconfigured" in wait_reports(probe, "great_circle", [_rid(504)])[_rid(504)].message


@pytest.mark.timeout(120)
def test_malformed_request_gets_an_error_report(probe, io):
    msg = mission_to_path(mission(routes("ny")[0], 601), ALT)
    msg.poses = msg.poses[:1]
    io.publish(msg)
    rep = wait_reports(probe, "wind_optimal", [_rid(601)])[_rid(601)]
    assert status_values(rep)["status"] == "INVALID_MISSION" and "poses: 1 pose(s)" in rep.message


@pytest.mark.timeout(300)
def test_timeout_is_reported_and_never_published(probe, io):
    r = routes("ny")[0]
    assert set_params(probe, "wind_optimal_planner", solve_time_limit_s=0.001)[0].successful
    io.publish(mission_to_path(mission(r, 801), ALT))
    rep = wait_reports(probe, "wind_optimal", [_rid(801)])[_rid(801)]
    assert status_values(rep)["status"] == "TIMEOUT" and rep.level == b"\x02"
    assert set_params(probe, "wind_optimal_planner", solve_time_limit_s=30.0)[0].successful
    io.publish(mission_to_path(mission(r, 802), ALT))
    assert status_values(wait_reports(probe, "wind_optimal", [_rid(802)])[_rid(802)])["status"] == "OK"
    path_for(probe, "wind_optimal", _rid(802))   # published after anything 801 could have published
    assert not any(_stamp_id(p) == _rid(801) for p in probe.msgs["wind_optimal/path_geodetic"])
    assert not any(_stamp_id(p) == _rid(801) for p in probe.msgs["wind_optimal/path"])


@pytest.mark.timeout(120)
def test_signals_shut_every_node_down_cleanly(probe, io, procs):
    # the wind-optimal planner with a solve in flight, the others idle; SIGINT and SIGTERM
    io.publish(mission_to_path(mission(routes("ny")[1], 701), ALT))
    procs["planner_node"].send_signal(signal.SIGINT)
    procs["great_circle_node"].send_signal(signal.SIGTERM)
    procs["wind_field_node"].send_signal(signal.SIGINT)
    for name in ("planner_node", "great_circle_node", "wind_field_node"):
        assert procs[name].wait(timeout=10) == 0, name
