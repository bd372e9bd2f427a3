"""In flight (issue 19) on a PlannerNode in this process, through its public seams (no DDS peer): the
``aircraft_state`` and ``battery_state`` callbacks, a ``mission_request`` from frame ``aircraft`` with a
required time of arrival, planned by the real core; every bad state or battery message named in the
reports and on ``/diagnostics``, the node serving on."""

import math
import os
import threading
import time

import pytest
import rclpy
from nav_msgs.msg import Path
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import BatteryState
from std_msgs.msg import Header

from evtol_wind_planner.config import load_aircraft
from evtol_wind_planner.mission import Mission, StartState
from evtol_wind_planner.nodes.planner_node import PlannerNode
from msg_adapters.aircraft_state import soc_to_battery, state_to_odometry
from msg_adapters.mission import mission_to_path
from msg_adapters.path import geodetic_path_arrays
from msg_adapters.report import status_values
from msg_adapters.stamps import s_to_time
from recorders import Kept

AC = load_aircraft()
KEWR, SOUTH = (40.703869, -74.176071), (40.203523, -74.176071)


class Live:
    def __init__(self):
        self.cv, self.kept = threading.Condition(), {}
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=1 + (os.getpid() + 53) % 100)

        def record(topic, pub):
            self.kept[topic] = Kept(pub, self.cv)
            return self.kept[topic]
        self.node = PlannerNode("in_flight_planner", "wind_optimal", context=self.ctx, outputs=record,
                                parameter_overrides=[Parameter("autostart", value=False)])
        assert self.node.trigger_configure() == TransitionCallbackReturn.SUCCESS, self.node.config_error
        assert self.node.trigger_activate() == TransitionCallbackReturn.SUCCESS

    def report(self, rid, timeout_s=300):
        def find():
            return [s for m in self.kept["~/plan_report"].msgs for s in m.status if status_values(s)["request_id"] == rid]
        with self.cv:
            assert self.cv.wait_for(find, timeout=timeout_s), f"no report for {rid}"
        return find()[-1]

    def aircraft_diagnostic(self):
        n = len(self.kept["/diagnostics"].msgs)
        self.node.publish_diagnostics()
        got = {s.name: s for s in self.kept["/diagnostics"].msgs[n].status}
        s = got["in_flight_planner: aircraft state"]
        return s, {kv.key: kv.value for kv in s.values}

    def close(self):
        self.node.service.stop(join=False)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


@pytest.fixture(scope="module")
def live():
    n = Live()
    yield n
    n.close()


def _state(t_s, lat_deg=KEWR[0], lon_deg=KEWR[1], heading_deg=180.0, speed=AC.cruise_airspeed_mps):
    h = math.radians(heading_deg)
    return StartState(math.radians(lat_deg), math.radians(lon_deg), AC.cruise_altitude_m, t_s, heading_rad=h,
                      ground_velocity_mps=(speed * math.cos(h), speed * math.sin(h)))


def _request(rid, rta_s=0.0):
    m = Mission.from_degrees(KEWR, SOUTH, request_id=rid)
    if rta_s:
        m = m.with_arrival(rta_s)
    return mission_to_path(m, AC.cruise_altitude_m, from_state=True)


@pytest.mark.timeout(600)
def test_no_state_yet_is_state_unavailable_and_a_request_from_the_state_flies_from_it_to_the_rta(live):
    live.node.on_mission_request(_request("1.000000000"))
    r = live.report("1.000000000")
    assert status_values(r)["status"] == "STATE_UNAVAILABLE"
    assert r.message == ("STATE_UNAVAILABLE: mission_request from frame 'aircraft': no aircraft_state received")
    # now a state heading east off the southbound route, 0.8 charge, and an arrival 1000 s after the state
    # (the straight flight at V_cruise takes 1103 s: faster, so the airspeed is freed)
    t0 = time.time()
    live.node.on_battery_state(soc_to_battery(0.8, t0))
    live.node.on_aircraft_state(state_to_odometry(_state(t0, heading_deg=90.0)))
    live.node.on_mission_request(_request("2.000000000", rta_s=t0 + 1000.0))
    r = live.report("2.000000000")
    v = status_values(r)
    assert v["status"] == "OK", r.message
    assert abs(v["arrival_time_s"] - (t0 + 1000.0)) <= 1.0 + 1e-6               # the RTA, within 1 s
    assert 0.0 <= v["state_age_s"] < 60.0 and v["replan_reason"] == "" and v["state_rejected"] == ""
    assert "speed: fixed became free" in r.message                               # the core's word on it
    with live.cv:
        raw = live.kept["~/path_geodetic"].msgs[-1]
    geo = geodetic_path_arrays(deserialize_message(raw, Path))
    assert geo["t_s"][0] == pytest.approx(t0, abs=1e-6)                         # departs at the state's time
    assert (geo["lat_deg"][0], geo["lon_deg"][0]) == pytest.approx(KEWR, abs=1e-9)   # from where it is
    assert math.degrees(geo["heading_rad"][0]) == pytest.approx(90.0, abs=1e-6)      # with its heading
    assert geo["lat_deg"][-1] == pytest.approx(SOUTH[0], abs=1e-6)


@pytest.mark.timeout(600)
def test_every_bad_state_or_battery_message_is_named_and_the_node_serves_on(live):
    t = time.time()
    live.node.on_aircraft_state(state_to_odometry(_state(t)))                   # a good one to keep
    bad = state_to_odometry(_state(t))
    bad.header.frame_id = "map"
    live.node.on_aircraft_state(bad)
    s, v = live.aircraft_diagnostic()
    assert s.level == b"\x02" and s.message.startswith("last aircraft_state rejected: header.frame_id: 'map'")
    assert v["last state rejection"] == "header.frame_id: 'map'; aircraft_state must be in 'wgs84'"
    live.node.on_mission_request(_request("3.000000000"))
    r = live.report("3.000000000")
    assert status_values(r)["status"] == "OK", r.message                         # from the good one kept
    assert status_values(r)["state_rejected"] == "header.frame_id: 'map'; aircraft_state must be in 'wgs84'"
    assert "WARN last aircraft_state rejected (header.frame_id: 'map'" in r.message and r.level == b"\x01"
    for make, words in ((lambda m: setattr(m.pose.pose.position, "y", float("nan")),
                         "pose.pose.position.y (latitude deg): nan is not finite"),
                        (lambda m: setattr(m.header, "stamp", s_to_time(time.time() - 30.0)),
                         "stale: header.stamp"),
                        (lambda m: setattr(m.twist.twist.linear, "x", float("inf")),
                         "twist.twist.linear.x (east m/s): inf is not finite")):
        msg = state_to_odometry(_state(time.time()))
        make(msg)
        live.node.on_aircraft_state(msg)
        assert words in live.aircraft_diagnostic()[1]["last state rejection"]
    received = live.aircraft_diagnostic()[1]
    assert (received["states received"], received["states rejected"]) == ("6", "4")
    # the battery: outside [0, 1], stale, and NaN (unknown: the configured initial charge, with a warning)
    live.node.on_aircraft_state(state_to_odometry(_state(time.time())))
    live.node.on_battery_state(BatteryState(percentage=1.5, header=Header(stamp=s_to_time(time.time()))))
    s, v = live.aircraft_diagnostic()
    assert s.level == b"\x02" and v["last battery rejection"] == (
        "percentage: 1.5 outside [0, 1] (the state of charge; NaN = unknown)")
    live.node.on_battery_state(BatteryState(percentage=0.5, header=Header(stamp=s_to_time(time.time() - 30.0))))
    assert live.aircraft_diagnostic()[1]["last battery rejection"].startswith("stale: header.stamp")
    live.node.on_mission_request(_request("4.000000000"))
    r = live.report("4.000000000")
    assert status_values(r)["battery_rejected"].startswith("stale: header.stamp")
    assert status_values(r)["state_rejected"] == ""                              # the good state after them
    live.node.on_battery_state(soc_to_battery(None, time.time()))
    s, v = live.aircraft_diagnostic()
    assert s.level == b"\x01" and v["state of charge"] == "1" and "the configured initial state of charge 1" in s.message
    live.node.on_mission_request(_request("5.000000000"))
    r = live.report("5.000000000")
    assert "WARN battery_state percentage unknown (NaN): planned with the configured initial state of charge 1" \
        in r.message
    assert status_values(r)["status"] == "OK" and status_values(r)["battery_rejected"] == ""
