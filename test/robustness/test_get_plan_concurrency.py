"""A pending ~/get_plan must not hold back the node's other callbacks (subscriptions, lifecycle and
parameter services): its coroutine keeps its callback group busy until it returns, so it has a group of
its own. In-process: the planner node and a client node on one SingleThreadedExecutor, the worker held
inside the service's solve (a stand-in in front of the core planner, through the node's ``planner=``) until
the test lets it go; its reports recorded through ``outputs=``."""

import threading

import pytest
import rclpy
from lifecycle_msgs.srv import GetState
from nav_msgs.msg import Path
from nav_msgs.srv import GetPlan
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy

from evtol_wind_planner.mission import Mission
from msg_adapters.mission import mission_to_path
from msg_adapters.stamps import stamp_from_request_id
from robust_helpers import ALT, Recorder, domain_for

HELD = "777.000000000"


@pytest.mark.timeout(180)
def test_other_callbacks_run_while_get_plan_waits_for_the_worker():
    entered, release = threading.Event(), threading.Event()
    from evtol_wind_planner.nodes.planner_node import PlannerNode, core_planner

    def held_planner(config):
        real = core_planner(config)

        def plan(mission, *a, **kw):
            if mission.request_id == HELD:
                entered.set()
                release.wait(timeout=120)
            return real(mission, *a, **kw)
        return plan

    cv = threading.Condition()
    recorders = {}

    def record(topic, pub):
        recorders[topic] = Recorder(pub, cv)
        return recorders[topic]

    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain_for("get_plan_concurrency"))
    node = PlannerNode("gp_planner", "wind_optimal", context=ctx,
                       parameter_overrides=[Parameter("autostart", value=False),
                                            Parameter("max_departure_lag_s", value=0.0)],
                       outputs=record, planner=held_planner)
    reports = recorders["~/plan_report"]
    client = rclpy.create_node("gp_client", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    ex.add_node(client)
    def _spin():
        try:
            ex.spin()
        except Exception:  # noqa: BLE001 - ExternalShutdownException when the test shuts the context down
            pass

    spin = threading.Thread(target=_spin, daemon=True)
    try:
        from rclpy.lifecycle import TransitionCallbackReturn
        assert node.trigger_configure() == TransitionCallbackReturn.SUCCESS
        assert node.trigger_activate() == TransitionCallbackReturn.SUCCESS
        spin.start()
        plan_cli = client.create_client(GetPlan, "/gp_planner/get_plan")
        state_cli = client.create_client(GetState, "/gp_planner/get_state")
        pub = client.create_publisher(Path, "mission_request", QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        assert plan_cli.wait_for_service(timeout_sec=60) and state_cli.wait_for_service(timeout_sec=60)

        m = Mission.from_degrees((40.703869, -74.176071), (40.203523, -74.176071))
        req = GetPlan.Request()
        p = mission_to_path(m, ALT)
        req.start, req.goal = p.poses[0], p.poses[-1]
        req.start.header.frame_id = req.goal.header.frame_id = "wgs84"
        req.goal.header.stamp = stamp_from_request_id(HELD)
        pending = plan_cli.call_async(req)
        assert entered.wait(timeout=60), "the worker never started the service's solve"

        # while the service's solve is held: a lifecycle service answers ...
        state = state_cli.call_async(GetState.Request())
        done = threading.Event()
        state.add_done_callback(lambda f: done.set())
        assert done.wait(timeout=30), "~/get_state did not answer while ~/get_plan was pending"
        assert state.result().current_state.label == "active"
        # ... and a mission_request is taken (a malformed one is answered by the executor at once)
        bad = mission_to_path(m, ALT)
        bad.header.frame_id = "map"
        bad.header.stamp = stamp_from_request_id("778.000000000")
        while pub.get_subscription_count() < 1:
            with cv:
                cv.wait(timeout=0.1)
        pub.publish(bad)
        with cv:
            assert cv.wait_for(lambda: "778.000000000" in reports.by_id, timeout=30), \
                "mission_request was not processed while ~/get_plan was pending"
        assert not pending.done()

        release.set()
        answered = threading.Event()
        pending.add_done_callback(lambda f: answered.set())
        assert answered.wait(timeout=60)
        assert len(pending.result().plan.poses) > 10
        with cv:
            assert cv.wait_for(lambda: HELD in reports.by_id, timeout=30)
        assert len(reports.by_id[HELD]) == 1  # exactly one report for the service request
    finally:
        release.set()
        node.service.stop(join=False)
        rclpy.try_shutdown(context=ctx)
        spin.join(timeout=10)
        ex.shutdown(timeout_sec=2)
        node.destroy_node()
        client.destroy_node()
