"""The planner node's pad contract (profile full), in this process with no DDS peer: a mission_request's pose
orientation is the pad's bearing and ``pads_file`` fills in the known pads' settings - the mission the worker
plans carries both; a malformed orientation is an INVALID_MISSION report naming the pose, and the node goes on
serving."""

import math
import os

import pytest
import rclpy
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.parameter import Parameter

from evtol_wind_planner.mission import Mission
from evtol_wind_planner.nodes.planner_node import PlannerNode, core_planner
from evtol_wind_planner.result import PlanResult
from msg_adapters.mission import mission_to_path
from msg_adapters.report import status_values
from recorders import recording_outputs

KEWR, SOUTH = (40.703869, -74.176071), (40.203523, -74.176071)


@pytest.mark.timeout(300)
def test_orientation_and_pads_file_reach_the_planned_mission(tmp_path):
    pads = tmp_path / "pads.yaml"
    pads.write_text(f"pads:\n  - {{name: south, lat_deg: {SOUTH[0]}, lon_deg: {SOUTH[1]}, fato_radius_m: 22.0, "
                    f"bearing_deg: 200.0}}\n")
    cv, kept, record = recording_outputs()
    asked = []

    def planner(config):
        real = core_planner(config)

        def plan(mission, *a, **kw):       # the warm-up is planned; a request only recorded
            if mission.request_id == "warmup":
                return real(mission, *a, **kw)
            asked.append(mission)
            return PlanResult.failure("SOLVER_ERROR", "seam test: recorded, not planned", "wind_optimal", "fixed",
                                      "calm", mission.request_id)
        return plan

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=1 + (os.getpid() + 41) % 100)
    node = PlannerNode("pads_planner", "wind_optimal", context=ctx, outputs=record, planner=planner,
                       parameter_overrides=[Parameter("autostart", value=False), Parameter("profile", value="full"),
                                            Parameter("pads_file", value=str(pads)),
                                            Parameter("max_departure_lag_s", value=0.0)])
    try:
        assert node.trigger_configure() == TransitionCallbackReturn.SUCCESS, node.config_error
        assert node.trigger_activate() == TransitionCallbackReturn.SUCCESS
        msg = mission_to_path(Mission.from_degrees(KEWR, SOUTH, request_id="21.000000000"), 0.0, "full")
        o = msg.poses[-1].pose.orientation
        o.z, o.w = 1.0, 0.0                     # yaw 180 deg: flying west into the destination - bearing 270
        node.on_mission_request(msg)
        bad = mission_to_path(Mission.from_degrees(KEWR, SOUTH, request_id="22.000000000"), 0.0, "full")
        bad.poses[0].pose.orientation.z = 0.5   # |q| = 1.118
        node.on_mission_request(bad)

        def reported():
            return {status_values(s)["request_id"]: s for m in kept["~/plan_report"].msgs for s in m.status}
        with cv:
            assert cv.wait_for(lambda: {"21.000000000", "22.000000000"} <= set(reported()), timeout=120)
        rep = reported()["22.000000000"]
        assert status_values(rep)["status"] == "INVALID_MISSION"
        assert "poses[0].pose.orientation" in rep.message and "norm 1.118" in rep.message
        m, = asked
        assert m.origin_pad is None                                       # KEWR is not listed, no orientation
        assert m.destination_pad.fato_radius_m == 22.0                    # from the file
        assert math.degrees(m.destination_pad.bearing_rad) == pytest.approx(270.0)   # the request's, not 200
    finally:
        node.service.stop(join=False)
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
