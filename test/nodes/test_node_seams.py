"""The planner node's public seams (nodes/planner_node.py, "Seams"), on a node in this process with no DDS
peer: ``outputs`` stands between the node and every one of its publishers, ``planner`` is what the worker
plans with, and the public callbacks are what the subscriptions, the service and the timer call."""

import os
import time

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.parameter import Parameter

from evtol_wind_planner.config import load_aircraft
from evtol_wind_planner.mission import Mission
from evtol_wind_planner.nodes.planner_node import OUTPUTS, PlannerNode, core_planner
from evtol_wind_planner.paper import routes
from msg_adapters.mission import mission_to_path
from msg_adapters.report import status_values
from recorders import recording_outputs

ALT = load_aircraft().cruise_altitude_m


@pytest.mark.timeout(300)
def test_outputs_see_every_topic_and_the_planner_is_what_the_worker_calls():
    cv, kept, record = recording_outputs()
    asked = []

    def planner(config):
        real = core_planner(config)

        def plan(mission, *a, **kw):
            asked.append(mission.request_id)
            return real(mission, *a, **kw)
        return plan

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=1 + (os.getpid() + 37) % 100)
    node = PlannerNode("seams_planner", "great_circle", context=ctx, outputs=record, planner=planner,
                       parameter_overrides=[Parameter("autostart", value=False),
                                            Parameter("max_departure_lag_s", value=0.0)])
    try:
        assert list(kept) == list(OUTPUTS)                       # called once per topic, in OUTPUTS' order
        assert node.trigger_configure() == TransitionCallbackReturn.SUCCESS, node.config_error
        assert asked == ["warmup"]                                # the warm-up went through it
        assert node.trigger_activate() == TransitionCallbackReturn.SUCCESS
        r = routes("ny")[0]
        node.on_mission_request(mission_to_path(Mission.from_degrees(r.origin_deg, r.destination_deg,
                                                                     request_id="11.000000000"), ALT))

        def reported():
            return [s for m in kept["~/plan_report"].msgs for s in m.status]
        with cv:
            assert cv.wait_for(lambda: reported(), timeout=120)
        v = status_values(reported()[0])
        assert v["request_id"] == "11.000000000" and v["status"] == "OK" and asked[-1] == "11.000000000"
        with cv:   # an OK topic plan: once on each plan topic, through the outputs
            assert cv.wait_for(lambda: all(kept[t].msgs for t in OUTPUTS[:4]), timeout=30)
        assert [len(kept[t].msgs) for t in OUTPUTS[:4]] == [1, 1, 1, 1]
        n = len(kept["/diagnostics"].msgs)
        t0 = time.monotonic()
        node.publish_diagnostics()                               # now, not at the next 1 s tick
        new = kept["/diagnostics"].msgs[n:]
        assert time.monotonic() - t0 < 1.0 and len(new) == 1 and isinstance(new[0], DiagnosticArray)
        assert [s.name for s in new[0].status] == ["seams_planner: planner", "seams_planner: wind field",
                                                   "seams_planner: airspace", "seams_planner: aircraft state"]
    finally:
        node.service.stop(join=False)
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
