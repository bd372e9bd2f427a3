"""A rejected ``wind_field`` over DDS (issue 10, item 2): a ``planner_node`` process alone on its domain, the
probe publishing the wind clouds and the requests.

A cloud without ``wind_east`` is rejected; the next request is still planned and published in the kept field
(the embedded calm default), but its report is WARN and names the rejection; a good cloud clears it.
"""

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Path
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2

from evtol_wind_planner.config import load_aircraft
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.nodes.wind_grid import sample_field
from evtol_wind_planner.paper import routes
from msg_adapters.report import status_values
from msg_adapters.wind_cloud import grid_to_cloud

pytestmark = [pytest.mark.ros]

NODE = "wind_optimal_planner"
NODE_EXECUTABLES = ("planner_node",)            # the probe is the only wind_field publisher
DEPARTURE_S = 1_700_000_000.0                   # a fixed epoch: reproducible stamps, no lag limit
NODE_PARAMS = {"planner_node": {"max_departure_lag_s": 0.0}}
ALT = load_aircraft().cruise_altitude_m
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
REQ = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
MISSING = "fields: missing field 'wind_east'"
CALM = "calm (uniform W_N=0 m/s, W_E=0 m/s)"     # the node's embedded default (config/planner_node.yaml)


def _wind_diags(probe):
    return [s for m in probe.msgs["diag"] for s in m.status if s.name == f"{NODE}: wind field"]


def _request(probe, pub, sec):
    from msg_adapters.mission import mission_to_path
    r = routes("ny")[0]
    rid = f"{sec}.000000000"
    pub.publish(mission_to_path(Mission.from_degrees(r.origin_deg, r.destination_deg, departure_time_s=DEPARTURE_S,
                                                     request_id=rid), ALT))
    got = lambda: [s for m in probe.msgs["report"] for s in m.status if status_values(s)["request_id"] == rid]  # noqa: E731
    probe.wait(got, 240, f"the report of {rid}")
    probe.wait(lambda: any(f"{p.header.stamp.sec}.{p.header.stamp.nanosec:09d}" == rid for p in probe.msgs["path"]),
               60, f"the path of {rid}")
    return got()[-1]


@pytest.mark.timeout(600)
def test_a_rejected_cloud_makes_the_next_report_warn_and_name_it_until_a_good_cloud(probe):
    wind_pub = probe.node.create_publisher(PointCloud2, "wind_field", LATCHED)
    req_pub = probe.node.create_publisher(Path, "mission_request", REQ)
    subs = [probe.subscribe(DiagnosticArray, f"/{NODE}/plan_report", QoSProfile(depth=100), key="report"),
            probe.subscribe(Path, f"/{NODE}/path_geodetic", LATCHED, key="path"),
            probe.subscribe(DiagnosticArray, "/diagnostics", QoSProfile(depth=100), key="diag")]
    for endpoint in (wind_pub, req_pub, *subs):
        probe.wait_matched(endpoint, 1, 120)
    # /diagnostics runs once the node spins: configured and active (autostart)
    probe.wait(lambda: any(s.name == f"{NODE}: planner" and s.message.startswith("active")
                           for m in probe.msgs["diag"] for s in m.status), 240, "the planner active")

    good = grid_to_cloud(sample_field("uniform", uniform_east_mps=-5.0, valid_time_s=DEPARTURE_S))
    bad = grid_to_cloud(sample_field("uniform", uniform_east_mps=-5.0, valid_time_s=DEPARTURE_S))
    bad.fields = [f for f in bad.fields if f.name != "wind_east"]       # the bytes stay, the field is gone
    wind_pub.publish(bad)
    probe.wait(lambda: any(s.level == DiagnosticStatus.ERROR for s in _wind_diags(probe)), 60, "the rejection")
    assert _wind_diags(probe)[-1].message.startswith(f"last wind_field rejected: {MISSING}")

    rejected = _request(probe, req_pub, 601)
    v = status_values(rejected)
    assert rejected.level == DiagnosticStatus.WARN and v["status"] == "OK", rejected.message
    assert f"; WARN last wind_field rejected ({MISSING}; the cloud has [" in rejected.message
    assert rejected.message.endswith(f"); planned in {CALM}")
    assert v["wind_rejected"].startswith(MISSING) and v["warnings"] == 1.0 and v["wind_source"] == CALM

    wind_pub.publish(good)
    # not ERROR any more (WARN 'stale' on /diagnostics: its valid time is years before the node's clock)
    probe.wait(lambda: any(s.level != DiagnosticStatus.ERROR and s.message.startswith("from wind_field")
                           for s in _wind_diags(probe)), 60, "the good cloud in use")
    cleared = _request(probe, req_pub, 602)
    w = status_values(cleared)
    assert cleared.level == DiagnosticStatus.OK and w["status"] == "OK", cleared.message
    assert "WARN" not in cleared.message and w["wind_rejected"] == "" and w["warnings"] == 0.0
    assert w["wind_source"].startswith("wind_field@1700000000") and w["wind_age_s"] == 0.0
