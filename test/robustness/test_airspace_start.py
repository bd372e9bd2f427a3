"""A planner started with an ``airspace_file`` that does not load exits 2 with one line naming the file,
the feature and the reason (refused as a parameter value, before configure; README "Start-up failures")."""

import json

import pytest

from test_params_config import _one_line, _run

pytestmark = [pytest.mark.ros]


@pytest.mark.timeout(300)
def test_a_malformed_airspace_file_fails_at_start_naming_the_file_and_the_reason(tmp_path):
    f = tmp_path / "zones.geojson"
    f.write_text(json.dumps({"type": "FeatureCollection", "features": [
        {"type": "Feature", "geometry": {"type": "Polygon", "coordinates": [[[-74.0, 40.0], [-73.9, 40.1],
                                                                            [-73.9, 40.0], [-74.0, 40.1],
                                                                            [-74.0, 40.0]]]},
         "properties": {"name": "bow"}}]}))
    code, out = _run(["--ros-args", "-p", f"airspace_file:={f}"], exe="great_circle_node")
    line = _one_line(out, "great_circle_planner: ")
    assert code == 2
    assert f"parameter airspace_file: {f}: features[0] ('bow'): polygon is not simple (Self-intersection" in line, line
