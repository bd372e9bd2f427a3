"""In flight over DDS (issue 19, item 7 d and e): a planner_node process with ``replan: on_change``, fed by
a test client that flies its plans - ``aircraft_state`` replayed from the published ``~/path_geodetic``
(:func:`evtol_wind_planner.nodes.client.state_on_path`) - and publishes the wind fields itself.

(d) replayed at 10x speed with a new ``wind_field`` halfway: the node re-plans from the latest state, with
    its heading, keeping the request id; the replay of the new plan then triggers nothing more.
(e) a 50 Hz state stream for 60 s while requests from the aircraft's state are planned one after another:
    each answered exactly once, none waiting for a state message (and none after the stream stops), the
    node's RSS bounded.
"""

import collections
import math
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry, Path
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2

from evtol_wind_planner import geodesy
from evtol_wind_planner.config import load_aircraft
from evtol_wind_planner.mission import Mission, StartState
from evtol_wind_planner.nodes.client import state_on_path
from evtol_wind_planner.wind import GridWind, paper_wind
from msg_adapters.aircraft_state import state_to_odometry
from msg_adapters.mission import mission_to_path
from msg_adapters.path import geodetic_path_arrays
from msg_adapters.report import status_values
from msg_adapters.stamps import request_id, s_to_time
from msg_adapters.wind_cloud import grid_to_cloud

pytestmark = [pytest.mark.ros, pytest.mark.slow]

NODE_EXECUTABLES = ("planner_node",)
NODE_PARAMS = {"planner_node": {"replan": "on_change", "replan_min_interval_s": 1.0}}
PLANNER = "wind_optimal_planner"
AC = load_aircraft()
ORIGIN, DEST = (40.703869, -74.176071), (40.62, -74.05)     # 13.8 km south-east of KEWR
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
REL = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
LAT, LON = np.linspace(40.45, 40.95, 13), np.linspace(-74.5, -73.8, 13)
NY = GridWind.sample(paper_wind("ny"), LAT, LON, name="ny-13x13")
NY_EAST = GridWind(LAT, LON, NY.wind_north_mps, NY.wind_east_mps + 3.0, name="ny-13x13+3E")   # same grid


class Flight:
    """The test client: what the node publishes, kept in order with the wall time it arrived."""

    def __init__(self, probe):
        self.probe, self.cv = probe, probe.cv
        self.paths, self.reports, self.winds, self.aircraft = [], [], [], []
        node = probe.node
        node.create_subscription(Path, f"/{PLANNER}/path_geodetic", self._path, LATCHED)
        node.create_subscription(DiagnosticArray, f"/{PLANNER}/plan_report", self._report, QoSProfile(depth=1000))
        node.create_subscription(DiagnosticArray, "/diagnostics", self._diag, QoSProfile(depth=100))
        self.wind_pub = node.create_publisher(PointCloud2, "wind_field", LATCHED)
        self.state_pub = node.create_publisher(Odometry, "aircraft_state", REL)
        self.request_pub = node.create_publisher(Path, "mission_request", REL)
        for pub in (self.wind_pub, self.state_pub, self.request_pub):
            probe.wait_matched(pub, 1, 120, f"the planner on {pub.topic_name}")
        probe.wait(lambda: node.count_publishers(f"/{PLANNER}/path_geodetic") >= 1, 120, "the planner's paths")

    def _path(self, msg):
        t = time.monotonic()
        arrays = geodetic_path_arrays(msg)
        with self.cv:
            self.paths.append((t, arrays))
            self.cv.notify_all()

    def _report(self, msg):
        t = time.monotonic()
        with self.cv:
            self.reports.extend((t, status_values(s), s) for s in msg.status)
            self.cv.notify_all()

    def _diag(self, msg):
        with self.cv:
            for s in msg.status:
                kv = {k.key: k.value for k in s.values}
                if s.name == f"{PLANNER}: wind field":
                    self.winds.append(kv["wind source"])
                elif s.name == f"{PLANNER}: aircraft state":
                    self.aircraft.append((s, kv))
            self.cv.notify_all()

    def publish_wind(self, field) -> str:
        cloud = grid_to_cloud(field, "float32")
        cloud.header.stamp = s_to_time(time.time())
        self.wind_pub.publish(cloud)
        return f"wind_field@{request_id(cloud.header.stamp)}"

    def wait_wind(self, tag):
        self.probe.wait(lambda: any(w.startswith(tag) for w in self.winds), 60, f"the planner taking {tag}")

    def start(self, rid, t_s, heading_deg=135.0):
        """A first state at the origin (stamp t_s), seen by the node, then a request from it; its report and path."""
        h = math.radians(heading_deg)
        v = AC.cruise_airspeed_mps
        seen = len(self.aircraft)
        self.state_pub.publish(state_to_odometry(StartState(
            math.radians(ORIGIN[0]), math.radians(ORIGIN[1]), AC.cruise_altitude_m, t_s, heading_rad=h,
            ground_velocity_mps=(v * math.cos(h), v * math.sin(h)))))
        self.probe.wait(lambda: any(a[1]["state time (s)"] == f"{t_s:.3f}" for a in self.aircraft[seen:]), 60,
                        "the node holding the first state")
        return self.request(rid)

    def request(self, rid, timeout_s=300):
        n_rep, n_path = len(self.reports), len(self.paths)
        m = Mission.from_degrees(ORIGIN, DEST, request_id=rid)       # the origin is the state's (frame aircraft)
        self.request_pub.publish(mission_to_path(m, AC.cruise_altitude_m, from_state=True))
        self.probe.wait(lambda: any(r[1]["request_id"] == rid for r in self.reports[n_rep:]), timeout_s,
                        f"the report of {rid}")
        rep = next(r for r in self.reports[n_rep:] if r[1]["request_id"] == rid)
        if rep[1]["status"] in ("OK", "OK_RETRIED"):
            self.probe.wait(lambda: len(self.paths) > n_path, 60, f"the path of {rid}")
        return rep

    def wait_for(self, predicate, timeout_s) -> bool:
        """Block until ``predicate()`` or ``timeout_s`` (the pace of a replay: it returns early on news)."""
        with self.cv:
            return self.cv.wait_for(predicate, timeout=max(0.0, timeout_s))


@pytest.fixture(scope="module")
def flight(probe):
    return Flight(probe)


def _distance_m(state, lat_deg, lon_deg):
    return float(geodesy.distance_m(state.lat_rad, state.lon_rad, math.radians(lat_deg), math.radians(lon_deg),
                                    AC.cruise_altitude_m))


def _heading_diff_deg(a_rad, b_rad):
    return abs(math.degrees(float(geodesy.wrap_pi(a_rad - b_rad))))


@pytest.mark.timeout(900)
def test_d_a_replay_at_10x_with_a_new_wind_halfway_replans_from_the_latest_state_with_its_heading(flight):
    tag_a = flight.publish_wind(NY)
    flight.wait_wind(tag_a)
    _, first, raw = flight.start("1.000000000", time.time())
    assert first["status"] == "OK", raw.message
    plan = flight.paths[-1][1]
    t0, duration = plan["t_s"][0], plan["t_s"][-1] - plan["t_s"][0]
    sent = []                                     # (wall time sent, state)
    n_path, n_rep = len(flight.paths), len(flight.reports)
    wall0 = time.monotonic()
    wind_at = tag_b = None
    tick = 0
    while len(flight.paths) == n_path:            # 20 states a second of wall time, 10x: one per 0.5 s flown
        wall = time.monotonic()
        assert wall - wall0 < 60, "no re-plan within 60 s of replay"
        sim = t0 + 10.0 * (wall - wall0)
        assert sim < t0 + duration - 12.0, "the replay reached the end of the plan without a re-plan"
        s = state_on_path(plan, sim)
        flight.state_pub.publish(state_to_odometry(s))
        sent.append((time.monotonic(), s))
        if tag_b is None and sim >= t0 + 0.5 * duration:
            tag_b, wind_at = flight.publish_wind(NY_EAST), sim       # halfway: a new wind field
        tick += 1
        flight.wait_for(lambda: len(flight.paths) > n_path, wall0 + 0.05 * tick - time.monotonic())
    arrived, new = flight.paths[n_path]
    flight.probe.wait(lambda: len(flight.reports) > n_rep, 60, "the re-plan's report")
    _, rep, raw = flight.reports[n_rep]
    assert rep["status"] == "OK" and rep["request_id"] == "1.000000000", raw.message     # the mission's id
    assert tag_b is not None, f"re-planned before the new wind: {rep['replan_reason']} ({raw.message})"
    assert rep["replan_reason"] == "wind_field" and rep["wind_source"].startswith(tag_b)
    # the state it was planned from is one the client sent after the new wind: its stamp is the path's start
    used = min(sent, key=lambda x: abs(x[1].time_s - new["t_s"][0]))
    assert abs(used[1].time_s - new["t_s"][0]) < 1e-5 and used[1].time_s >= wind_at
    assert _distance_m(used[1], new["lat_deg"][0], new["lon_deg"][0]) < 1.0
    assert _heading_diff_deg(new["heading_rad"][0], used[1].heading_rad) < 1e-3
    # the latest state sent before the worker took the re-plan (its report: the plan and the publishing after)
    taken = arrived - (rep["plan_time_ms"] + rep["publish_ms"]) / 1e3
    latest = [s for w, s in sent if w <= taken][-1]
    d_latest = _distance_m(latest, new["lat_deg"][0], new["lon_deg"][0])
    dh_latest = _heading_diff_deg(new["heading_rad"][0], latest.heading_rad)
    latency_ms = (arrived - used[0]) * 1e3
    print(f"\n(d) re-plan from the state stamped {used[1].time_s - t0:.1f} s into the flight (wind at "
          f"{wind_at - t0:.1f} s): path start {d_latest:.1f} m / {dh_latest:.2f} deg from the latest state sent "
          f"before the worker took it; state -> path {latency_ms:.0f} ms (plan {rep['plan_time_ms']:.0f} ms, "
          f"queue {rep['queue_wait_ms']:.1f} ms, publish {rep['publish_ms']:.1f} ms)")
    assert d_latest <= 50.0 and dh_latest <= 3.0
    # flying the new plan (replayed from its start, still 10x) asks for nothing more
    n_path, n_rep = len(flight.paths), len(flight.reports)
    wall0, tick = time.monotonic(), 0
    while time.monotonic() - wall0 < 3.0:
        sim = new["t_s"][0] + 10.0 * (time.monotonic() - wall0)
        flight.state_pub.publish(state_to_odometry(state_on_path(new, sim)))
        tick += 1
        flight.wait_for(lambda: len(flight.reports) > n_rep, wall0 + 0.05 * tick - time.monotonic())
    assert len(flight.reports) == n_rep and len(flight.paths) == n_path, [r[1]["replan_reason"] for r in
                                                                          flight.reports[n_rep:]]


def _rss_kb(pid):
    with open(f"/proc/{pid}/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith("VmRSS:"))


@pytest.mark.timeout(900)
def test_e_a_50hz_state_stream_for_60_s_while_requests_are_planned(flight, procs):
    pid = procs["planner_node"].pid
    tag = flight.publish_wind(NY_EAST)
    flight.wait_wind(tag)
    _, first, raw = flight.start("100.000000000", time.time())
    assert first["status"] == "OK", raw.message
    plan = flight.paths[-1][1]
    rss = [(0.0, _rss_kb(pid))]
    flight.probe.wait(lambda: flight.aircraft, 30, "the aircraft diagnostics")
    received0 = int(flight.aircraft[-1][1]["states received"])
    n_rep0 = len(flight.reports)
    asked: dict[str, float] = {}
    wall0, tick, k = time.monotonic(), 0, 0
    pending = None
    while (now := time.monotonic()) - wall0 < 60.0:
        last_stamp = time.time()
        flight.state_pub.publish(state_to_odometry(state_on_path(plan, last_stamp)))   # flown as planned, 1x
        tick += 1
        answered = pending is None or any(r[1]["request_id"] == pending for r in flight.reports[n_rep0:])
        if answered and now - asked.get(pending, -1.0) >= 0.5:     # the next request, one at a time
            k += 1
            pending = f"{100 + k}.000000000"
            flight.request_pub.publish(mission_to_path(Mission.from_degrees(ORIGIN, DEST, request_id=pending),
                                                       AC.cruise_altitude_m, from_state=True))
            asked[pending] = now
        if tick % 250 == 0:
            rss.append((now - wall0, _rss_kb(pid)))
        flight.wait_for(lambda: False, wall0 + 0.02 * tick - time.monotonic())
    streamed = tick
    rss.append((time.monotonic() - wall0, _rss_kb(pid)))
    flight.probe.wait(lambda: all(any(r[1]["request_id"] == rid for r in flight.reports[n_rep0:]) for rid in asked),
                      300, "a report for every request")
    got = collections.defaultdict(list)
    for _, v, s in flight.reports[n_rep0:]:
        got[v["request_id"]].append((v, s))
    assert {rid: len(got[rid]) for rid in asked} == {rid: 1 for rid in asked}        # exactly once each
    assert all(v["replan_reason"] == "" for reps in got.values() for v, _ in reps)   # nothing re-planned
    statuses = collections.Counter(got[rid][0][0]["status"] for rid in asked)
    ages = np.array([got[rid][0][0]["state_age_s"] for rid in asked])
    plans = np.array([got[rid][0][0]["plan_time_ms"] for rid in asked if got[rid][0][0]["plan_time_ms"] != ""])
    n_diag = len(flight.aircraft)
    flight.probe.wait(lambda: len(flight.aircraft) > n_diag, 30, "the aircraft diagnostics after the stream")
    received = int(flight.aircraft[-1][1]["states received"]) - received0
    grown = (rss[-1][1] - rss[0][1]) / 1024
    print(f"\n(e) {streamed} states in 60 s ({streamed / 60:.1f} Hz), {received} received by the node (best effort, depth 1); "
          f"{len(asked)} requests: {dict(statuses)}; plan {np.median(plans):.0f} ms median; the state each took "
          f"was {ages.min() * 1e3:.0f}..{ages.max() * 1e3:.0f} ms old; planner RSS "
          + " ".join(f"{t:.0f}s:{kb / 1024:.1f}" for t, kb in rss) + f" MB (grown {grown:+.1f} MB)")
    assert streamed >= 0.9 * 50 * 60 and received >= 0.5 * streamed
    assert statuses == {"OK": len(asked)} and len(asked) >= 20
    assert ages.min() >= -0.05 and ages.max() < 1.0      # the latest stored state, taken as it was
    assert grown < 30.0, rss
    # the stream stops: a request is answered from the last state at once - the worker does not wait for one
    asked_s = time.time()
    _, v, raw = flight.request("200.000000000")
    assert v["status"] == "OK", raw.message
    assert v["state_age_s"] >= asked_s - last_stamp - 1e-3      # planned from the last state there was
    # ... and once that state is older than max_state_age_s (2 s; seen on /diagnostics), refused by name
    flight.probe.wait(lambda: flight.aircraft and "(stale)" in flight.aircraft[-1][0].message, 30,
                      "the node calling its latest state stale")
    _, v, raw = flight.request("201.000000000")
    assert v["status"] == "STATE_UNAVAILABLE" and "s old; at most max_state_age_s 2 s" in raw.message
