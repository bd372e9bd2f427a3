"""An ensemble ``wind_field`` over DDS (issue 21): a ``planner_node`` process alone on its domain, the probe
publishing a cloud with a ``member`` field and the requests. Before, every plan in it failed with SOLVER_ERROR
("'EnsembleWind' object has no attribute 'contains'"); now the report carries the plan's odds.

Truth: the NY headwind route (Table 5) runs due south along a meridian; members with uniform north winds W_N fly its
arc d in d / (V - W_N) each (a north wind is a headwind), at the power of level flight, so the member with
the largest W_N needs the most; the same cloud planned by the core in this process gives the same report."""

import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Path
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2

from evtol_wind_planner.config import load_aircraft
from evtol_wind_planner.ensemble import EnsembleWind
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.odds import ENSEMBLE_KEYS
from evtol_wind_planner.wind import GridWind
from msg_adapters.report import status_values
from msg_adapters.wind_cloud import cloud_to_grid, grid_to_cloud

pytestmark = [pytest.mark.ros]

NODE = "wind_optimal_planner"
NODE_EXECUTABLES = ("planner_node",)
DEPARTURE_S = 1_700_000_000.0
NODE_PARAMS = {"planner_node": {"max_departure_lag_s": 0.0, "ensemble_risk": "worst"}}
ALT = load_aircraft().cruise_altitude_m
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
REQ = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
W_NORTH = (2.0, -6.0, -3.0, 0.0, 7.0)          # member numbers 0..4; the mean is 0
ORIGIN, DESTINATION = (40.703869, -74.176071), (40.203523, -74.176071)   # Table 5's headwind route, due south


def _ensemble():
    lat = np.linspace(DESTINATION[0] - 0.3, ORIGIN[0] + 0.3, 9)
    lon = np.linspace(ORIGIN[1] - 0.4, ORIGIN[1] + 0.4, 9)
    shape = (lat.size, lon.size)
    return EnsembleWind(tuple(GridWind(lat, lon, np.full(shape, w), np.zeros(shape), valid_time_s=DEPARTURE_S)
                              for w in W_NORTH), tuple(range(len(W_NORTH))), name="uniform members")


def _request(probe, pub, sec):
    from msg_adapters.mission import mission_to_path
    rid = f"{sec}.000000000"
    mission = Mission.from_degrees(ORIGIN, DESTINATION, departure_time_s=DEPARTURE_S, request_id=rid)
    pub.publish(mission_to_path(mission, ALT))
    got = lambda: [s for m in probe.msgs["report"] for s in m.status if status_values(s)["request_id"] == rid]  # noqa: E731
    probe.wait(got, 240, f"the report of {rid}")
    return mission, got()[-1]


@pytest.mark.timeout(600)
def test_an_ensemble_wind_field_is_planned_and_its_odds_reported(probe, core_planner):
    wind_pub = probe.node.create_publisher(PointCloud2, "wind_field", LATCHED)
    req_pub = probe.node.create_publisher(Path, "mission_request", REQ)
    subs = [probe.subscribe(DiagnosticArray, f"/{NODE}/plan_report", QoSProfile(depth=100), key="report"),
            probe.subscribe(DiagnosticArray, "/diagnostics", QoSProfile(depth=100), key="diag")]
    for endpoint in (wind_pub, req_pub, *subs):
        probe.wait_matched(endpoint, 1, 120)
    probe.wait(lambda: any(s.name == f"{NODE}: planner" and s.message.startswith("active")
                           for m in probe.msgs["diag"] for s in m.status), 240, "the planner active")
    cloud = grid_to_cloud(_ensemble(), altitude_m=ALT)
    wind_pub.publish(cloud)
    probe.wait(lambda: any(s.name == f"{NODE}: wind field" and s.message.startswith("from wind_field")
                           for m in probe.msgs["diag"] for s in m.status), 60, "the ensemble in use")

    mission, report = _request(probe, req_pub, 701)
    v = status_values(report)
    assert v["status"] == "OK" and report.level == DiagnosticStatus.OK, report.message
    assert v["ensemble_members"] == 5 and v["ensemble_members_failed"] == 0
    assert v["ensemble_nominal"] == "mean" and v["ensemble_risk"] == "worst" and v["ensemble_plan"] == "nominal"
    # by hand: durations d / (V - W_N); the worst member is W_N = +7 (number 4)
    V = load_aircraft().cruise_airspeed_mps
    d = mission.distance_m(ALT)
    assert v["duration_p95_s"] == pytest.approx(d / (V - max(W_NORTH)), rel=1e-6)
    assert v["energy_risk_MJ"] == v["energy_max_MJ"] == v["energy_p95_MJ"]        # N = 5: the p95 is the max
    assert v["energy_max_MJ"] / v["energy_MJ"] == pytest.approx(V / (V - max(W_NORTH)), rel=1e-6)
    # the same cloud, planned by the core here: every key the same
    ens = cloud_to_grid(cloud)
    ref = core_planner.plan(mission, ens, "wind_optimal", "fixed", ensemble={"risk": "worst"})
    for k in ENSEMBLE_KEYS:
        want = ref.details["ensemble"][k]
        if isinstance(want, (int, float)):
            assert v[k] == pytest.approx(want, rel=1e-6, abs=1e-12), k
        else:
            assert str(v[k]) == str(want), k
    assert not math.isnan(v["soc_at_landing_p05"])
