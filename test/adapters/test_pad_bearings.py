"""The mission_request's pad bearings (profile full; msg_adapters/mission.py): a pose's orientation in the
wgs84 frame's ENU axes (x east, y north, z up) is the heading flown out of / into the pad, its yaw psi
(counter-clockwise from east) the true bearing 90 deg - psi; the default (0, 0, 0, 1) publishes none. And the
node's pads_file (evtol_wind_planner/vertiports.py), and the plan command's --origin-bearing flags."""

import dataclasses
import math

import pytest
from geometry_msgs.msg import Quaternion

from evtol_wind_planner.cli import build_parser, mission_inputs
from evtol_wind_planner.config import load_config
from evtol_wind_planner.mission import Mission, MissionError, PadSettings
from evtol_wind_planner.vertiports import load_pads
from msg_adapters import AdapterError
from msg_adapters.mission import bearing_from_orientation, mission_to_path, path_to_request

KEWR, SOUTH = (40.703869, -74.176071), (40.203523, -74.176071)
S45 = math.sqrt(0.5)


@pytest.mark.parametrize("q, bearing_deg", [
    ((0.0, 0.0, S45, S45), 0.0),        # yaw +90 deg (x turned onto y): facing north
    ((0.0, 0.0, 0.0, -1.0), 90.0),      # yaw 0, not the default: facing east
    ((0.0, 0.0, 1.0, 0.0), 270.0),      # yaw 180: west
    ((0.0, 0.0, -S45, S45), 180.0),     # yaw -90: south
    ((0.0, 0.0, math.sin(math.radians(-30.0)), math.cos(math.radians(-30.0))), 150.0),   # yaw -60
])
def test_the_orientation_is_the_bearing(q, bearing_deg):
    got = math.degrees(bearing_from_orientation(Quaternion(x=q[0], y=q[1], z=q[2], w=q[3]), "poses[0]"))
    assert 0.0 <= got < 360.0
    assert (got - bearing_deg + 180.0) % 360.0 - 180.0 == pytest.approx(0.0, abs=1e-9)   # 359.999... is north


def test_the_default_or_a_zero_orientation_publishes_no_bearing():
    assert bearing_from_orientation(Quaternion(), "poses[0]") is None          # (0, 0, 0, 1)
    assert bearing_from_orientation(Quaternion(w=0.0), "poses[0]") is None


@pytest.mark.parametrize("q, match", [
    ((0.0, 0.0, 0.5, 0.5), r"poses\[-1\].pose.orientation .*norm 0.707"),
    ((0.1, 0.0, 0.0, math.sqrt(0.99)), r"poses\[-1\].pose.orientation .*tilted 11.48 deg"),
    ((0.0, 0.0, float("nan"), 1.0), r"poses\[-1\].pose.orientation .*not finite"),
])
def test_a_malformed_orientation_is_named(q, match):
    m = Mission.from_degrees(KEWR, SOUTH)
    msg = mission_to_path(m, 0.0, "full")
    o = msg.poses[-1].pose.orientation
    o.x, o.y, o.z, o.w = q
    with pytest.raises(AdapterError, match=match):
        path_to_request(msg, 1.0, "full")


def test_bearings_round_trip_through_a_mission_request_and_cruise_ignores_them():
    m = dataclasses.replace(Mission.from_degrees(KEWR, SOUTH, departure_time_s=5.0),
                            origin_pad=PadSettings(bearing_rad=math.radians(90.0)),
                            destination_pad=PadSettings(bearing_rad=math.radians(270.0)))
    msg = mission_to_path(m, 0.0, "full")
    assert tuple(getattr(msg.poses[0].pose.orientation, a) for a in "xyzw") == (0.0, 0.0, 0.0, -1.0)
    back = path_to_request(msg, 1.0, "full").mission
    assert math.degrees(back.origin_pad.bearing_rad) == pytest.approx(90.0, abs=1e-12)
    assert math.degrees(back.destination_pad.bearing_rad) == pytest.approx(270.0, abs=1e-12)
    assert path_to_request(msg, 1.0, "cruise").mission.destination_pad is None
    plain = path_to_request(mission_to_path(Mission.from_degrees(KEWR, SOUTH), 0.0, "full"), 1.0, "full").mission
    assert plain.origin_pad is None and plain.destination_pad is None


def test_a_pads_file_fills_in_what_the_request_does_not_give(tmp_path):
    f = tmp_path / "pads.yaml"
    f.write_text(f"match_radius_m: 30.0\npads:\n"
                 f"  - {{name: kewr, lat_deg: {KEWR[0]}, lon_deg: {KEWR[1]}, fato_radius_m: 20.0, bearing_deg: 45.0}}\n"
                 f"  - {{name: south, lat_deg: {SOUTH[0]}, lon_deg: {SOUTH[1]}, surface_slope: 10.0, "
                 f"bearing_deg: 200.0, sector_half_width_deg: 20.0}}\n")
    table = load_pads(str(f))
    req = dataclasses.replace(Mission.from_degrees(KEWR, SOUTH),
                              destination_pad=PadSettings(bearing_rad=math.radians(270.0)))   # the pose's
    got = table.apply(req)
    assert got.origin_pad.fato_radius_m == 20.0 and math.degrees(got.origin_pad.bearing_rad) == pytest.approx(45.0)
    assert got.destination_pad.surface_slope == 10.0
    assert math.degrees(got.destination_pad.bearing_rad) == pytest.approx(270.0)      # the request wins
    assert math.degrees(got.destination_pad.sector_half_width_rad) == pytest.approx(20.0)
    # 40 m from the listed pad (0.00036 deg of latitude) is no longer at it
    far = Mission.from_degrees((KEWR[0] + 0.00036, KEWR[1]), SOUTH)
    assert table.apply(far).origin_pad is None


@pytest.mark.parametrize("text, match", [
    ("pads:\n  - {name: a, lat_deg: 40.0, lon_deg: -74.0, bearing_deg: .nan}\n", r"pad a: .*bearing_rad: nan"),
    ("pads:\n  - {name: a, lat_deg: 95.0, lon_deg: -74.0}\n", r"pad a: lat_deg: 95.0"),
    ("pads:\n  - {name: a, lat_deg: 40.0, lon_deg: -74.0, heading: 3}\n", r"pad a: unknown key\(s\) \['heading'\]"),
    ("pad: []\n", r"a list 'pads'"),
])
def test_a_malformed_pads_file_is_named(tmp_path, text, match):
    f = tmp_path / "pads.yaml"
    f.write_text(text)
    with pytest.raises(MissionError, match=match):
        load_pads(str(f))


def _cli_mission(*flags):
    args = build_parser().parse_args(["plan", "--origin", f"{KEWR[0]},{KEWR[1]}", "--destination",
                                      f"{SOUTH[0]},{SOUTH[1]}", "--profile", "full", *flags])
    return mission_inputs(args, load_config())[0]


def test_the_plan_command_takes_bearings_in_degrees():
    m = _cli_mission("--destination-bearing", "270", "--sector-half-width", "20", "--fato-radius", "25")
    assert m.origin_pad == PadSettings(fato_radius_m=25.0)
    assert math.degrees(m.destination_pad.bearing_rad) == pytest.approx(270.0)
    assert math.degrees(m.destination_pad.sector_half_width_rad) == pytest.approx(20.0)
    assert m.destination_pad.fato_radius_m == 25.0
    with pytest.raises(MissionError, match=r"--origin-bearing: nan deg is not a finite number"):
        _cli_mission("--origin-bearing", "nan")
    with pytest.raises(MissionError, match=r"--sector-half-width: pad sector_half_width_rad: 1.57"):
        _cli_mission("--origin-bearing", "10", "--sector-half-width", "90")
