"""The planner node's queue rules, in-process and deterministic (no worker thread running, no DDS peers):
superseding by request id, overflow, inactive rejection, deactivate draining the queue."""

import os

import pytest
import rclpy

from evtol_wind_planner.mission import Mission
from evtol_wind_planner.nodes.planner_node import PlannerNode
from rclpy.parameter import Parameter


@pytest.fixture
def node():
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=1 + (os.getpid() + 57) % 100)
    n = PlannerNode("queue_test_planner", "wind_optimal", context=ctx,
                    parameter_overrides=[Parameter("autostart", value=False), Parameter("queue_size", value=2)])
    n.reported = []
    n._report = n.reported.append            # collect the reports instead of publishing them
    yield n
    n.destroy_node()
    rclpy.try_shutdown(context=ctx)


def _job(rid, lon=-73.5):
    from evtol_wind_planner.nodes.planner_node import Job
    return Job(Mission.from_degrees((40.7, -74.2), (40.7, lon), request_id=rid), "topic")


def test_unconfigured_node_rejects_with_inactive(node):
    node._submit(_job("1.000000000"))
    assert [r.status for r in node.reported] == ["INACTIVE"]
    assert "unconfigured" in node.reported[0].message and node.reported[0].request_id == "1.000000000"
    assert not node._queue


def test_same_request_id_supersedes_the_queued_one_and_overflow_is_reported(node):
    node._active = True                       # active, but no worker: the queue only fills
    node._submit(_job("1.000000000", lon=-73.5))
    node._submit(_job("2.000000000"))
    node._submit(_job("1.000000000", lon=-73.6))    # replaces the first, keeps its place
    assert [r.status for r in node.reported] == ["SUPERSEDED"]
    assert node.reported[0].request_id == "1.000000000"
    assert [j.mission.request_id for j in node._queue] == ["1.000000000", "2.000000000"]
    assert node._queue[0].mission.destination_deg[1] == pytest.approx(-73.6)
    node._submit(_job("3.000000000"))               # queue_size 2: overflow
    assert node.reported[-1].status == "QUEUE_OVERFLOW" and node.reported[-1].request_id == "3.000000000"
    # zero stamps are not ids: two of them never supersede each other
    node._queue.clear()
    node._submit(_job("0.000000000"))
    node._submit(_job("0.000000000"))
    assert len(node._queue) == 2
    # deactivate: what is still queued is reported INACTIVE, nothing dropped silently
    n = len(node.reported)
    node.on_deactivate(None)
    assert [r.status for r in node.reported[n:]] == ["INACTIVE", "INACTIVE"] and not node._queue


def test_parameter_validation_reasons(node):
    res = node.set_parameters([Parameter("speed", value="warp")])[0]
    assert not res.successful and "speed: 'warp' unknown" in res.reason
    res = node.set_parameters([Parameter("max_request_age_s", value=-1.0)])[0]
    assert not res.successful
    assert node.set_parameters([Parameter("default_wind", value="dfw")])[0].successful
    assert node._wind.name == "dfw"   # no wind_field yet: the embedded default follows the parameter
