"""Seeded generators of malformed ``mission_request`` Paths and ``wind_field`` clouds (shared by the in-process
and the over-DDS fuzz tests). Each message starts from a valid one and gets 1-3 random mutations; a few stay
valid by chance, which is fine: every mission request must be answered either way."""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time

from evtol_wind_planner.mission import Mission
from evtol_wind_planner.nodes.wind_grid import DEFAULT_CENTER_DEG, sample_field
from msg_adapters.mission import mission_to_path
from msg_adapters.wind_cloud import grid_to_cloud

ALT = 1600 * 0.3048   # m: the paper's cruise altitude, 1600 ft (config/aircraft.yaml holds the nodes' value)

NY = DEFAULT_CENTER_DEG["ny"]
SPECIAL = [math.nan, math.inf, -math.inf, 1e308, -1e308, 91.0, -91.0, 181.0, -181.0, 0.0, -0.0, 90.0, 180.0,
           5e-324, 40.7, -74.2]
FRAMES = ["", "map", "wgs84", "WGS84", "odom", "wgs84 ", "\u00e9", "x" * 300]


def _coord(rng):
    k = rng.integers(4)
    if k == 0:
        return float(rng.choice(SPECIAL))
    if k == 1:
        return float(rng.uniform(-200, 200))
    if k == 2:
        return float(NY[0] + rng.normal(0, 0.5)) if rng.random() < 0.5 else float(NY[1] + rng.normal(0, 0.5))
    return float(rng.normal(0, 1e6))


def mission(rng, sec: int):
    """A mutated mission_request whose request id is ``<sec>.000000000`` (unique per message)."""
    m = Mission.from_degrees(NY, (NY[0] + rng.uniform(-0.4, 0.4), NY[1] + rng.uniform(-0.4, 0.4)),
                             request_id=f"{sec}.000000000")
    p = mission_to_path(m, ALT)
    for _ in range(rng.integers(1, 4)):
        k = rng.integers(9)
        if k == 0:
            p.header.frame_id = str(rng.choice(FRAMES))
        elif k == 1:
            n = int(rng.integers(0, 5))
            p.poses = (p.poses * 3)[:n]
        elif k == 2 and p.poses:
            pose = p.poses[int(rng.integers(len(p.poses)))].pose.position
            setattr(pose, str(rng.choice(["x", "y", "z"])), _coord(rng))
        elif k == 3 and p.poses:
            p.poses[int(rng.integers(len(p.poses)))].header.frame_id = str(rng.choice(FRAMES))
        elif k == 4 and p.poses:
            p.poses[0].header.stamp = Time(sec=int(rng.integers(0, 2**31 - 1)), nanosec=int(rng.integers(0, 10**9)))
        elif k == 5 and len(p.poses) >= 2:
            p.poses[-1].pose.position.x = p.poses[0].pose.position.x
            p.poses[-1].pose.position.y = p.poses[0].pose.position.y + float(rng.choice([0.0, 1e-9, 1e-4, 3.0]))
        elif k == 6 and p.poses:
            p.poses[-1].pose.position.x += float(rng.uniform(-5, 5))
        elif k == 7 and p.poses:
            p.poses[0].pose.orientation.w = _coord(rng)
        else:
            pass   # unmutated this round
    return p


_BASE = None


def _base():
    global _BASE
    if _BASE is None:
        _BASE = sample_field("uniform", NY, 10_000.0, 120_000.0, 3.0, -4.0, None)
    return _BASE


def cloud(rng):
    """A mutated wind_field cloud."""
    m = grid_to_cloud(_base(), str(rng.choice(["float64", "float32"])), altitude_m=ALT if rng.random() < 0.5 else None)
    for _ in range(rng.integers(1, 4)):
        k = rng.integers(12)
        if k == 0 and m.fields:
            m.fields = [f for i, f in enumerate(m.fields) if i != rng.integers(len(m.fields))]
        elif k == 1 and m.fields:
            m.fields[int(rng.integers(len(m.fields)))].datatype = int(rng.integers(0, 256))
        elif k == 2 and m.fields:
            m.fields[int(rng.integers(len(m.fields)))].count = int(rng.integers(0, 6))
        elif k == 3 and m.fields:
            m.fields[int(rng.integers(len(m.fields)))].offset = int(rng.integers(0, 200))
        elif k == 4:
            m.point_step = int(rng.integers(0, 100))
        elif k == 5:
            m.row_step = max(0, int(rng.choice([0, m.row_step - 1, m.row_step + 8, int(rng.integers(0, 10**6))])))
        elif k == 6:
            m.height, m.width = int(rng.integers(0, 30)), int(rng.integers(0, 30))
        elif k == 7:
            d = bytearray(m.data)
            cut = int(rng.integers(0, len(d) + 1))
            m.data = bytes(d[:cut]) if rng.random() < 0.5 else bytes(d) + rng.bytes(int(rng.integers(1, 64)))
        elif k == 8:
            d = bytearray(m.data)
            for _ in range(int(rng.integers(1, 20))):
                d[int(rng.integers(len(d)))] = int(rng.integers(256))
            m.data = bytes(d)
        elif k == 9:
            m.is_bigendian = not m.is_bigendian
        elif k == 10:
            m.header.frame_id = str(rng.choice(FRAMES))
        else:
            if m.fields:
                m.fields[int(rng.integers(len(m.fields)))].name = str(rng.choice(["lat", "latitude", "", "wind_north"]))
    return m


def good_cloud():
    return grid_to_cloud(_base())
