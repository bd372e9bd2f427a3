"""Keep-out zones over DDS (issue 12, "a zone inserted over DDS while requests are being served"): a
``planner_node`` and a ``great_circle_node`` process on a private domain; the probe publishes the requests
and the latched ``airspace`` topic (std_msgs/String, GeoJSON).

The great-circle planner starts with ``airspace_file`` (a ``-p`` override) holding one zone on the
headwind route. Between requests on the crosswind route the probe inserts a zone on that route's great
circle: the wind-optimal plan before it considers no zone, the plan after keeps clear of it (checked here
with our own haversine on every published point), the great-circle planner answers AIRSPACE_CONFLICT
naming it. A malformed airspace message is rejected (both planners' /diagnostics say why) and both keep
serving with the zones in force; an empty collection clears the topic's zone, not the file's.
"""

import json
import shutil
import tempfile
from pathlib import Path as FilePath

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Path
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from evtol_wind_planner.config import load_aircraft, load_planner
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.paper import routes
from msg_adapters.mission import mission_to_path
from msg_adapters.report import status_values

pytestmark = [pytest.mark.ros]

NODE_EXECUTABLES = ("planner_node", "great_circle_node")   # no wind source: both plan in the embedded calm
PLANNERS = {"wo": "wind_optimal_planner", "gc": "great_circle_planner"}
ALT = load_aircraft().cruise_altitude_m
MARGIN_M = load_planner().airspace.margin_m   # config/planner.yaml: the zones' margin in the NLP
R_M = 6_371_008.8 + ALT                     # the cruise sphere (README "The model": R_Earth + h)
DEPARTURE_S = 1_700_000_000.0
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
KEEP = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
REQ = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
CROSS, HEAD = routes("ny")[0], routes("ny")[1]      # east along 40.70 N; south along 74.18 W (same origin)


def _circle(name, lat_deg, lon_deg, radius_m):
    return {"type": "Feature", "geometry": {"type": "Point", "coordinates": [lon_deg, lat_deg]},
            "properties": {"name": name, "radius_m": radius_m}}


def _midpoint(route):
    (la0, lo0), (la1, lo1) = route.origin_deg, route.destination_deg
    return 0.5 * (la0 + la1), 0.5 * (lo0 + lo1)   # within ~50 m of the great circle's midpoint on 30 nm


# the great-circle planner's file: a 2 km zone on the headwind route, ~7 km outside the crosswind route's
# reachable corridor (the ellipse of paths <= 1.5 x the route): it is no zone for crosswind requests
FILE_ZONE = _circle("standing-head", *_midpoint(HEAD), 2000.0)
ZONE_FILE = FilePath(tempfile.mkdtemp(prefix="airspace_node_test_")) / "standing.geojson"
TFR = _circle("tfr-cross", *_midpoint(CROSS), 3000.0)          # on the crosswind great circle
NODE_PARAMS = {"planner_node": {"max_departure_lag_s": 0.0},
               "great_circle_node": {"max_departure_lag_s": 0.0, "airspace_file": str(ZONE_FILE)}}


def _haversine_m(lat1_deg, lon1_deg, lat2_deg, lon2_deg):
    p1, p2, l1, l2 = map(np.radians, (lat1_deg, lat2_deg, lon1_deg, lon2_deg))
    a = np.sin((p2 - p1) / 2) ** 2 + np.cos(p1) * np.cos(p2) * np.sin((l2 - l1) / 2) ** 2
    return 2 * R_M * np.arcsin(np.sqrt(a))


@pytest.fixture(scope="module", autouse=True)
def _zone_file():
    # written before the processes start (autouse fixtures come first in their scope)
    ZONE_FILE.write_text(json.dumps({"type": "FeatureCollection", "features": [FILE_ZONE]}))
    yield
    shutil.rmtree(ZONE_FILE.parent, ignore_errors=True)


def _stamp(msg):
    return f"{msg.header.stamp.sec}.{msg.header.stamp.nanosec:09d}"


class Io:
    def __init__(self, probe):
        self.probe = probe
        subs = [probe.subscribe(DiagnosticArray, "/diagnostics", QoSProfile(depth=100), key="diag"),
                probe.subscribe(MarkerArray, f"/{PLANNERS['wo']}/markers", KEEP, key="wo/markers")]
        for k, node in PLANNERS.items():
            subs.append(probe.subscribe(DiagnosticArray, f"/{node}/plan_report", QoSProfile(depth=100), key=f"{k}/report"))
            subs.append(probe.subscribe(Path, f"/{node}/path_geodetic", KEEP, key=f"{k}/path"))
        self.req = probe.node.create_publisher(Path, "mission_request", REQ)
        self.zones = probe.node.create_publisher(String, "airspace", LATCHED)
        probe.wait_matched(self.req, 2, 120, "both planners on mission_request")
        probe.wait_matched(self.zones, 2, 120, "both planners on airspace")
        for s in subs:
            probe.wait_matched(s, 2 if s.topic_name == "/diagnostics" else 1, 120)
        self.wo_ok = 0   # OK wind-optimal topic plans so far: each published one MarkerArray
        for node in PLANNERS.values():
            probe.wait(lambda: any(s.name == f"{node}: planner" and s.message.startswith("active")
                                   for s in self.diags(node, "planner")), 240, f"{node} active")

    def diags(self, node, entry="airspace"):
        return [s for m in self.probe.msgs["diag"] for s in m.status if s.name == f"{node}: {entry}"]

    def wait_airspace(self, what, predicate):
        """Both planners' latest airspace entry satisfies ``predicate(status, values)``."""
        def ok(node):
            d = self.diags(node)
            return bool(d) and predicate(d[-1], {kv.key: kv.value for kv in d[-1].values})
        self.probe.wait(lambda: all(ok(n) for n in PLANNERS.values()), 60, what)

    def ask(self, sec, route):
        """One request on mission_request (both planners answer it): {planner: its report}."""
        rid = f"{sec}.000000000"
        self.req.publish(mission_to_path(Mission.from_degrees(route.origin_deg, route.destination_deg,
                                                              departure_time_s=DEPARTURE_S, request_id=rid), ALT))
        got = lambda k: [s for m in self.probe.msgs[f"{k}/report"] for s in m.status  # noqa: E731
                         if status_values(s)["request_id"] == rid]
        self.probe.wait(lambda: all(got(k) for k in PLANNERS), 240, f"both reports of {rid}")
        out = {k: got(k)[-1] for k in PLANNERS}
        for k, r in out.items():   # an OK topic plan is published (paths before the report: one writer each)
            if status_values(r)["status"] == "OK":
                self.wo_ok += k == "wo"
                self.probe.wait(lambda: any(_stamp(p) == rid for p in self.probe.msgs[f"{k}/path"]), 60,
                                f"the {k} path of {rid}")
        return out

    def path(self, k, sec):
        p = [m for m in self.probe.msgs[f"{k}/path"] if _stamp(m) == f"{sec}.000000000"][-1]
        return (np.array([q.pose.position.y for q in p.poses]), np.array([q.pose.position.x for q in p.poses]))

    def last_markers(self):
        """The MarkerArray of the latest OK wind-optimal plan."""
        n = self.wo_ok
        self.probe.wait(lambda: len(self.probe.msgs["wo/markers"]) >= n, 60, f"{n} marker arrays")
        return self.probe.msgs["wo/markers"][n - 1]


@pytest.fixture(scope="module")
def io(probe):
    return Io(probe)


def _ns(markers, ns):
    return [m for m in markers.markers if m.ns == ns]


@pytest.mark.timeout(900)
def test_a_zone_inserted_over_dds_between_requests(io):
    wo, gc = PLANNERS["wo"], PLANNERS["gc"]
    # start-up: the great-circle planner read its airspace_file (params override); the other has none
    io.wait_airspace("the start-up zones", lambda s, v: True)
    assert {kv.key: kv.value for kv in io.diags(gc)[-1].values}["zone names"] == "standing-head"
    assert {kv.key: kv.value for kv in io.diags(gc)[-1].values}["airspace_file"] == str(ZONE_FILE)
    assert {kv.key: kv.value for kv in io.diags(wo)[-1].values}["zones"] == "0"

    before = io.ask(801, CROSS)
    v = {k: status_values(r) for k, r in before.items()}
    assert v["wo"]["status"] == "OK" and v["wo"]["zones_considered"] == 0.0
    assert v["gc"]["status"] == "OK" and v["gc"]["zones_considered"] == 0.0    # the file's zone is far away
    assert _ns(io.last_markers(), "zones") == []
    head = io.ask(802, HEAD)["gc"]
    assert status_values(head)["status"] == "AIRSPACE_CONFLICT" and "'standing-head'" in head.message

    io.zones.publish(String(data=json.dumps({"type": "FeatureCollection", "features": [TFR]})))
    io.wait_airspace("tfr-cross in force", lambda s, v: v["topic zones"] == "1" and "tfr-cross" in v["zone names"])
    after = io.ask(803, CROSS)
    w = status_values(after["wo"])
    assert w["status"] == "OK" and after["wo"].level == DiagnosticStatus.OK, after["wo"].message
    assert w["zones_considered"] == 1.0 and w["closest_zone"] == "tfr-cross" and w["min_zone_clearance_m"] > 0
    lat, lon = io.path("wo", 803)
    (clat, clon), radius = _midpoint(CROSS), TFR["properties"]["radius_m"]
    clearance = _haversine_m(lat, lon, clat, clon) - radius
    assert clearance.min() > 0, f"a published point lies {-clearance.min():.1f} m inside the zone"
    # the report's clearance is the dense re-simulated track's (8 points per interval, CVODES), so at most the
    # samples' plus the re-simulation's offset from them (measured 0.7 m below ours, under load)
    assert clearance.min() - 5.0 <= w["min_zone_clearance_m"] <= clearance.min() + 1.0
    # the samples ride on the NLP's constraint: the circle grown by airspace.margin_m (measured 99.995 m;
    # 0.5 m leaves room for IPOPT's constraint tolerance), so the path goes round the zone, close
    assert clearance.min() == pytest.approx(MARGIN_M, abs=0.5)
    markers = io.last_markers()
    assert [m.text for m in _ns(markers, "zone_names")] == ["tfr-cross"] and len(_ns(markers, "path")) == 1
    conflict = after["gc"]
    assert status_values(conflict)["status"] == "AIRSPACE_CONFLICT" and conflict.level == DiagnosticStatus.ERROR
    assert "enters active zone 'tfr-cross' by" in conflict.message

    io.zones.publish(String(data='{"type": "FeatureCollection", "features": ['))
    io.wait_airspace("the rejection", lambda s, v: s.level == DiagnosticStatus.ERROR)
    for node in PLANNERS.values():
        d = io.diags(node)[-1]
        assert d.message.startswith("last airspace message rejected: airspace topic: not valid JSON"), d.message
    kept = io.ask(804, CROSS)
    k = status_values(kept["wo"])
    assert k["status"] == "OK" and kept["wo"].level == DiagnosticStatus.WARN     # served, with the caveat
    assert k["zones_considered"] == 1.0 and k["airspace_rejected"].startswith("airspace topic: not valid JSON")
    assert "; WARN last airspace message rejected (airspace topic: not valid JSON" in kept["wo"].message
    assert status_values(kept["gc"])["status"] == "AIRSPACE_CONFLICT"            # the zones in force stay

    io.zones.publish(String(data=json.dumps({"type": "FeatureCollection", "features": []})))
    io.wait_airspace("cleared", lambda s, v: s.level == DiagnosticStatus.OK and v["topic zones"] == "0")
    clear = io.ask(805, CROSS)
    assert [status_values(clear[k])["status"] for k in ("wo", "gc")] == ["OK", "OK"]
    assert status_values(clear["wo"])["zones_considered"] == 0.0
    assert status_values(io.ask(806, HEAD)["gc"])["status"] == "AIRSPACE_CONFLICT"   # the file's zone stays
    # no conflict was ever published: the great-circle paths are exactly its OK plans
    assert sorted({_stamp(p) for p in io.probe.msgs["gc/path"]}) == ["801.000000000", "805.000000000"]
