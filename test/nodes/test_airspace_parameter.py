"""The planner node's ``airspace_file`` parameter through rclpy's set_parameters, on a node in this process
(no worker, no DDS peers): a file that loads replaces the file's zones at once, one that does not is refused
with the AirspaceError reason and the zones in force stay; and the start-up check (parameters.check)."""

import json
import os

import pytest
import rclpy
from rclpy.parameter import Parameter

from evtol_wind_planner.nodes import parameters
from evtol_wind_planner.nodes.planner_node import PlannerNode

ZONE = {"type": "Feature", "geometry": {"type": "Point", "coordinates": [-74.0, 40.7]},
        "properties": {"name": "airport", "radius_m": 1500.0}}


@pytest.fixture
def node():
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=1 + (os.getpid() + 61) % 100)
    n = PlannerNode("airspace_param_planner", "wind_optimal", context=ctx,
                    parameter_overrides=[Parameter("autostart", value=False)])
    yield n
    n.destroy_node()
    rclpy.try_shutdown(context=ctx)


def test_a_good_file_is_loaded_on_set_and_a_malformed_one_refused_with_the_reason(node, tmp_path):
    good = tmp_path / "good.geojson"
    good.write_text(json.dumps({"type": "FeatureCollection", "features": [ZONE]}))
    assert node.get_parameter("airspace_file").value == ""
    assert node.set_parameters([Parameter("airspace_file", value=str(good))])[0].successful
    assert [z.name for z in node.service.inputs.airspace.zones.zones] == ["airport"]
    bad = tmp_path / "bad.geojson"
    bad.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {**ZONE, "properties": {"name": "stadium", "radius_m": -3}}]}))
    res = node.set_parameters([Parameter("airspace_file", value=str(bad))])[0]
    assert not res.successful
    assert res.reason == f"airspace_file: {bad}: features[0] ('stadium'): radius_m -3 must be > 0"
    assert node.get_parameter("airspace_file").value == str(good)
    assert [z.name for z in node.service.inputs.airspace.zones.zones] == ["airport"]   # the zones in force stay
    assert node.set_parameters([Parameter("airspace_file", value="")])[0].successful
    assert len(node.service.inputs.airspace.zones) == 0


def test_the_start_up_check_names_the_file(tmp_path):
    assert parameters.check("airspace_file", "") is None
    missing = tmp_path / "missing.geojson"
    assert parameters.check("airspace_file", str(missing)).startswith(f"airspace_file: {missing}: cannot be read")
