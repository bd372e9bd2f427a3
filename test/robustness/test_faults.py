"""Load and faults over DDS (issue 6): a burst of 200 requests, parameters over SetParameters, the wind
source killed and restarted, the planner killed and restarted, and Ctrl-C during a solve.

One ``wind_field_node`` and one ``planner_node`` as processes on a private domain; the tests run in file
order and replace processes as they kill them."""

from __future__ import annotations

import collections
import signal
import subprocess
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Path
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.parameter import Parameter
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from evtol_wind_planner.nodes.client import Probe, start_nodes, stop_nodes
from msg_adapters.report import status_values

from robust_helpers import domain_for, now_s, ny_path

pytestmark = [pytest.mark.slow, pytest.mark.ros]

PLANNER = "wind_optimal_planner"
REPORT_TOPIC = f"/{PLANNER}/plan_report"
BURST_QOS = QoSProfile(depth=1, history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)


def rss_kb(pid: int) -> int:
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise RuntimeError("no VmRSS")


class Rig:
    def __init__(self, domain, log_dir):
        self.domain, self.log_dir = domain, log_dir
        self.procs = start_nodes(domain, log_dir, names=("wind_field_node", "planner_node"))
        self.probe = Probe(domain, name="faults_probe")
        self.reports: dict[str, list] = collections.defaultdict(list)
        self.diag: list = []
        p = self.probe
        p.node.create_subscription(DiagnosticArray, REPORT_TOPIC, self._on_report,
                                   QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE))
        p.node.create_subscription(DiagnosticArray, "/diagnostics", self._on_diag, QoSProfile(depth=100))
        self.pub = p.node.create_publisher(Path, "mission_request", BURST_QOS)

    def _on_report(self, msg):
        with self.probe.cv:
            for s in msg.status:
                self.reports[status_values(s)["request_id"]].append(s)
            self.probe.cv.notify_all()

    def _on_diag(self, msg):
        with self.probe.cv:
            for s in msg.status:
                if s.name == f"{PLANNER}: wind field":
                    self.diag.append((time.monotonic(), s))
            self.probe.cv.notify_all()

    def restart(self, name, params=None):
        self.procs.update(start_nodes(self.domain, self.log_dir, {name: params or {}}, names=(name,)))

    def _gids(self, kind, topic):
        infos = (self.probe.node.get_subscriptions_info_by_topic if kind == "sub"
                 else self.probe.node.get_publishers_info_by_topic)(topic)
        return {bytes(i.endpoint_gid) for i in infos}

    def connected(self, old=frozenset(), timeout_s=120):
        """Our mission publisher and report subscription are matched with a planner whose endpoints are not in
        ``old`` (after a restart: the new process, not the ghost of the killed one)."""
        sub_old, pub_old = old or (set(), set())

        def ok():
            subs, pubs = self._gids("sub", "/mission_request"), self._gids("pub", REPORT_TOPIC)
            return (subs - sub_old and pubs - pub_old and self.pub.get_subscription_count() >= len(subs)
                    and self.probe.node.count_publishers(REPORT_TOPIC) >= len(pubs))
        self.probe.wait(ok, timeout_s, "the planner's mission_request and plan_report endpoints")
        return self._gids("sub", "/mission_request"), self._gids("pub", REPORT_TOPIC)

    def wind_source(self, since: float = 0.0):
        with self.probe.cv:
            got = [s for t, s in self.diag if t >= since]
        return {kv.key: kv.value for kv in got[-1].values} if got else None

    def wait_wind(self, fragment, since=0.0, timeout_s=120):
        def seen():
            w = self.wind_source(since)
            return w is not None and fragment in w["wind source"]
        self.probe.wait(seen, timeout_s, f"the planner using wind {fragment!r}")
        return self.wind_source(since)

    def ask(self, rid, timeout_s=120, **kw):
        self.pub.publish(ny_path(rid, **kw))
        self.probe.wait(lambda: rid in self.reports, timeout_s, f"the report of {rid}")
        return self.reports[rid][0]

    def close(self):
        self.probe.close()
        return stop_nodes(self.procs)


@pytest.fixture(scope="module")
def rig(tmp_path_factory, request):
    log_dir = tmp_path_factory.mktemp("fault_logs")
    r = Rig(domain_for("faults"), log_dir)
    r.connected()
    r.wait_wind("wind_field")
    yield r
    r.close()
    if request.session.testsfailed:
        for f in sorted(log_dir.glob("*.log")):
            print(f"==== {f.name}\n{f.read_text()[-3000:]}")


@pytest.mark.timeout(600)
def test_burst_of_200_requests_each_answered_once_memory_bounded(rig):
    first = rig.ask("1.000000000")                 # the gridded NLP is built: RSS from here on
    assert status_values(first)["status"] == "OK", first.message
    pid = rig.procs["planner_node"].pid
    before = rss_kb(pid)
    ids = [f"{10_000 + k}.000000000" for k in range(200)]
    t0 = time.monotonic()
    for k, rid in enumerate(ids):
        rig.pub.publish(ny_path(rid, k % 3))
    sent_s = time.monotonic() - t0
    rig.probe.wait(lambda: all(r in rig.reports for r in ids), 600, "a report for each of the 200 requests")
    answered_s = time.monotonic() - t0
    counts = collections.Counter(len(rig.reports[r]) for r in ids)
    statuses = collections.Counter(status_values(rig.reports[r][0])["status"] for r in ids)
    after = rss_kb(pid)
    print(f"\nburst: 200 sent in {sent_s * 1e3:.0f} ms, all answered after {answered_s:.1f} s: {dict(statuses)}; "
          f"planner RSS {before / 1024:.1f} MB -> {after / 1024:.1f} MB (delta {(after - before) / 1024:+.1f} MB)")
    assert counts == {1: 200}                        # exactly one report per request id
    assert set(statuses) <= {"OK", "QUEUE_OVERFLOW", "SUPERSEDED"} and statuses["OK"] >= 1
    assert statuses["QUEUE_OVERFLOW"] >= 1           # the queue (10) did overflow, explicitly
    for r in ids:
        s = rig.reports[r][0]
        if status_values(s)["status"] == "QUEUE_OVERFLOW":
            assert "queue full" in s.message and s.level == b"\x02"
    assert after - before < 50 * 1024
    fresh = rig.ask("2.000000000")
    assert status_values(fresh)["status"] == "OK" and fresh.level == b"\x00", fresh.message


def _set(probe, **values):
    req = SetParameters.Request(parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in values.items()])
    return probe.call(SetParameters, f"/{PLANNER}/set_parameters", req).results


def _get(probe, *names):
    resp = probe.call(GetParameters, f"/{PLANNER}/get_parameters", GetParameters.Request(names=list(names)))
    return [Parameter.from_parameter_msg(type("P", (), {"name": n, "value": v})()).value
            for n, v in zip(names, resp.values)]


@pytest.mark.timeout(300)
def test_out_of_range_parameters_over_dds_are_rejected_and_the_old_values_kept(rig):
    before = _get(rig.probe, "max_departure_lag_s", "max_wind_age_s", "queue_size", "solve_time_limit_s")
    for name, bad in (("max_departure_lag_s", -1.0), ("max_wind_age_s", float("nan")), ("queue_size", 0),
                      ("solve_time_limit_s", 0.0), ("planner_config", "/nonexistent/planner.yaml")):
        res = _set(rig.probe, **{name: bad})[0]
        assert not res.successful and name in res.reason, (name, res.reason)
    assert _get(rig.probe, "max_departure_lag_s", "max_wind_age_s", "queue_size", "solve_time_limit_s") == before
    # a departure in the past over DDS, with the default tolerance
    rep = rig.ask("3.000000000", departure_s=now_s() - 3600.0)
    assert status_values(rep)["status"] == "DEPARTURE_IN_PAST" and "poses[0].header.stamp" in rep.message


@pytest.mark.timeout(600)
def test_wind_source_killed_the_planner_keeps_the_last_field_and_says_how_old_then_takes_the_new(rig):
    wf = rig.procs["wind_field_node"]
    wf.kill()                                       # SIGKILL: no goodbye on DDS
    assert wf.wait(timeout=30) == -signal.SIGKILL
    a = status_values(rig.ask("4.000000000"))
    b = status_values(rig.ask("5.000000000"))
    print(f"\nwind source killed: reports say the last field is {a['wind_age_s']:.1f} s, then "
          f"{b['wind_age_s']:.1f} s old ({a['wind_source']})")
    assert a["status"] == b["status"] == "OK"
    assert a["wind_source"].startswith("wind_field (grid 13x13") and b["wind_source"] == a["wind_source"]
    assert 0 < a["wind_age_s"] < b["wind_age_s"]     # still the old field, getting older
    t = time.monotonic()
    w = rig.wait_wind("wind_field", since=t)
    assert float(w["wind age (s)"]) > 0 and float(w["received (s ago)"]) > 0
    # restarted, with a different (stamped) field: the planner picks it up
    valid = float(int(now_s()))
    rig.restart("wind_field_node", {"field": "uniform", "uniform_wind_east_mps": -12.0, "valid_time_s": valid})
    stamp = f"wind_field@{int(valid)}.000000000"
    rig.wait_wind(stamp, since=time.monotonic())
    c = status_values(rig.ask("6.000000000"))
    print(f"wind source restarted: now {c['wind_source']}, {c['wind_age_s']:.1f} s old")
    assert c["status"] == "OK" and c["wind_source"].startswith(stamp)
    assert c["energy_MJ"] != pytest.approx(b["energy_MJ"], rel=1e-6)
    assert 0 <= c["wind_age_s"] < 600


@pytest.mark.timeout(600)
def test_planner_killed_and_restarted_gets_the_latched_wind_back_and_serves(rig):
    old = rig.connected()
    pl = rig.procs["planner_node"]
    pl.kill()
    assert pl.wait(timeout=30) == -signal.SIGKILL
    t = time.monotonic()
    rig.restart("planner_node")
    rig.connected(old)
    w = rig.wait_wind("wind_field@", since=t)       # the latched field of the running wind source
    assert w["from topic"] == "True"
    rep = rig.ask("7.000000000")
    v = status_values(rep)
    assert v["status"] == "OK" and v["wind_source"].startswith("wind_field@"), rep.message


@pytest.mark.timeout(300)
def test_ctrl_c_during_a_solve_exits_cleanly(rig):
    ids = [f"{20_000 + k}.000000000" for k in range(10)]
    for k, rid in enumerate(ids):
        rig.pub.publish(ny_path(rid, k % 3))
    rig.probe.wait(lambda: ids[0] in rig.reports, 120, "the first report")   # the worker is on the next one
    pl = rig.procs.pop("planner_node")
    t0 = time.monotonic()
    pl.send_signal(signal.SIGINT)
    try:
        code = pl.wait(timeout=30)
    except subprocess.TimeoutExpired:
        pl.kill()
        pytest.fail("the planner did not exit within 30 s of SIGINT")
    exit_s = time.monotonic() - t0
    answered = sum(1 for r in ids if r in rig.reports)
    print(f"\nSIGINT with {10 - answered} of 10 requests not yet answered: exit code {code} after {exit_s * 1e3:.0f} ms")
    assert code == 0
    wf = rig.procs.pop("wind_field_node")
    t0 = time.monotonic()
    wf.send_signal(signal.SIGINT)
    assert wf.wait(timeout=30) == 0
    print(f"wind_field_node: exit code 0 after {(time.monotonic() - t0) * 1e3:.0f} ms")
