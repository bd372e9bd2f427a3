"""The planner node's parameters (nodes/parameters.py): the reasons a value is refused, through rclpy's
set_parameters on a node in this process (no worker, no DDS peers), and the name lists the core defines."""

import os

import pytest
import rclpy
from rclpy.parameter import Parameter

from evtol_wind_planner.nodes import parameters
from evtol_wind_planner.nodes.planner_node import PlannerNode


@pytest.fixture
def node():
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=1 + (os.getpid() + 57) % 100)
    n = PlannerNode("params_unit_planner", "wind_optimal", context=ctx,
                    parameter_overrides=[Parameter("autostart", value=False), Parameter("queue_size", value=2)])
    yield n
    n.destroy_node()
    rclpy.try_shutdown(context=ctx)


def test_declared_values_reach_the_service(node):
    assert node.service.params["queue_size"] == 2 and node.service.params["mode"] == "wind_optimal"
    assert node.service.status().state == "unconfigured"


def test_parameter_validation_reasons(node):
    res = node.set_parameters([Parameter("speed", value="warp")])[0]
    assert not res.successful and "speed: 'warp' unknown; one of ['fixed', 'free']" in res.reason
    res = node.set_parameters([Parameter("max_request_age_s", value=-1.0)])[0]
    assert not res.successful and "max_request_age_s out of range" in res.reason   # rclpy: the descriptor range
    res = node.set_parameters([Parameter("mode", value="baseline")])[0]   # the core's reference: not served
    assert not res.successful and "mode: 'baseline' unknown" in res.reason
    assert node.service.params["speed"] == "fixed"                        # a refused value changes nothing
    assert node.set_parameters([Parameter("default_wind", value="dfw")])[0].successful
    assert node.service.status().wind.name == "dfw"   # no wind_field yet: the embedded default follows the parameter


@pytest.mark.parametrize("name,value,reason", [
    ("queue_size", 0, "queue_size: 0 outside [1, 1000]"),
    ("queue_size", 1001, "queue_size: 1001 outside [1, 1000]"),
    ("max_request_age_s", 86400.5, "max_request_age_s: 86400.5 must be in [0, 86400] (0 = no limit)"),
    ("max_request_age_s", float("nan"), "max_request_age_s: nan must be >= 0 (0 = no limit)"),
    ("solve_time_limit_s", 0.0, "solve_time_limit_s: 0.0 must be in (0, 3600]"),
    ("max_wind_age_s", -1.0, "max_wind_age_s: -1.0 must be in [0, 31536000] (0 = no limit)"),
    ("max_departure_lag_s", 4e7, "max_departure_lag_s: 40000000.0 must be in [0, 31536000] (0 = no limit)"),
    ("max_wind_grid_points", 3, "max_wind_grid_points: 3 outside [4, 1000000]"),
    ("max_wind_cloud_points", 10_000_001, "max_wind_cloud_points: 10000001 outside [4, 10000000]"),
    ("default_wind", "mars", "default_wind: 'mars' unknown; one of ['calm', 'dfw', 'ny', 'dfw-simulated']"),
    ("ensemble_nominal", "median", "ensemble_nominal: 'median' not allowed; must be 'mean', 'control' or a member "
                                   "index (an integer >= 0, e.g. '3')"),
    ("ensemble_nominal", "-1", "ensemble_nominal: '-1' not allowed; must be 'mean', 'control' or a member index "
                               "(an integer >= 0, e.g. '3')"),
    ("ensemble_risk", "p99", "ensemble_risk: 'p99' unknown; one of ['mean', 'p95', 'worst']"),
    ("ensemble_plan", "best", "ensemble_plan: 'best' unknown; one of ['nominal', 'robust']"),
])
def test_check_names_the_parameter_and_the_value(name, value, reason):
    assert parameters.check(name, value) == reason


@pytest.mark.parametrize("name,value", [("queue_size", 1), ("queue_size", 1000), ("max_request_age_s", 0.0),
                                        ("max_request_age_s", 86400.0), ("solve_time_limit_s", 3600.0),
                                        ("max_wind_age_s", 31_536_000.0), ("mode", "great_circle"),
                                        ("planner_config", ""), ("ensemble_nominal", "control"),
                                        ("ensemble_nominal", "30"), ("ensemble_risk", "worst"),
                                        ("ensemble_plan", "robust"), ("not_ours", object())])
def test_check_accepts_the_bounds(name, value):
    assert parameters.check(name, value) is None


def test_a_config_file_is_checked_when_set(tmp_path):
    bad = tmp_path / "planner.yaml"
    bad.write_text("collocation: [1, 2\n")
    reason = parameters.check("planner_config", str(bad))
    assert reason.startswith("planner_config: ") and str(bad) in reason


def test_descriptor_ranges_are_the_checked_ones():
    spec = parameters.spec("great_circle")
    assert spec["mode"][0] == "great_circle"
    q = spec["queue_size"][1].integer_range[0]
    assert (q.from_value, q.to_value) == (1, 1000)
    a = spec["max_request_age_s"][1].floating_point_range[0]
    assert (a.from_value, a.to_value) == (0.0, 86400.0)
    assert spec["autostart"][1].read_only
