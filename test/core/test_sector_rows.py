"""surfaces.sector_rows, the NLP's approach/departure sector rows, against the sector written by hand: a point at
distance a along the sector's axis and c across it is inside when R_fato + tan(half-width) a - |c| >= 0 (the two
sides through the FATO's edge). Within the extent the rows are that margin, relaxed by at most 0.2 m at the
extent's edge; beyond it they free the point within a few hundred metres; a pad without a bearing gets rows
that always hold. surface_parameters places the axis: along the bearing out of the origin, against it (back
along the approach) at the destination."""

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest

from evtol_wind_planner.config import load_config
from evtol_wind_planner.mission import Mission, PadSettings
from evtol_wind_planner.surfaces import SECTOR_PARAMS, SURFACE_PARAMS, sector_rows, surface_parameters

FATO, EXTENT, HALF = 15.0, 1219.2, math.radians(30.0)


def rows(bearing_deg, d_m, phi_deg, block=None):
    """Both rows at ground distance d from the pad on bearing phi, in a route frame of 1 m per unit, for a
    sector about ``bearing_deg``: the block written by hand (axis unit vector, tan, offset)."""
    n, e = ca.SX.sym("n"), ca.SX.sym("e")
    b = math.radians(bearing_deg)
    q = ca.DM(block if block is not None else
              [0.0, 0.0, 0.0, FATO, 8.0, EXTENT, math.cos(b), math.sin(b), math.tan(HALF), FATO])
    f = ca.Function("s", [n, e], [ca.vertcat(*sector_rows(n, e, 1.0, q))])
    phi = np.radians(phi_deg)
    return np.array([np.ravel(f(d * math.cos(p), d * math.sin(p))) for d, p in zip(np.ravel(d_m), np.ravel(phi))])


def hand_margin(bearing_deg, d_m, phi_deg):
    rel = np.radians(np.asarray(phi_deg, float) - bearing_deg)
    along, across = d_m * np.cos(rel), d_m * np.sin(rel)
    return FATO + math.tan(HALF) * along - np.abs(across)


def test_within_the_extent_the_rows_are_the_sector_margin_written_by_hand():
    d, phi = np.meshgrid(np.linspace(20.0, EXTENT, 40), np.linspace(0.0, 355.0, 72))
    got = rows(70.0, d, phi).min(axis=1)
    want = hand_margin(70.0, d.ravel(), phi.ravel())
    assert np.all(got >= want - 1e-9)                  # relaxed, never tightened
    assert np.max(got - want) <= 0.2                   # by at most 0.2 m, at the extent's edge
    inner = d.ravel() <= EXTENT - 300.0
    assert np.max((got - want)[inner]) <= 0.02          # (0.5 (sqrt(390^2 + 30^2) - 390))^2 / 30 = 0.011 m
    # on the sides exactly: 30 deg off the axis at 1 km the margin is R_fato (the sides through the FATO's edge)
    assert rows(70.0, [1000.0], [100.0]).min() == pytest.approx(FATO, abs=0.02)   # relaxed by 0.018 m


def test_beyond_the_extent_the_rows_free_the_point():
    # 400 m past the extent any direction is allowed, behind the pad too; right at the extent it is not
    phi = np.linspace(0.0, 355.0, 72)
    assert rows(70.0, np.full(72, EXTENT + 400.0), phi).min() > 0.0
    assert rows(70.0, [EXTENT], [250.0]).min() == pytest.approx(15.0 - math.tan(HALF) * EXTENT, abs=0.2)   # -689 m


def test_a_pad_without_a_bearing_and_the_axis_of_each_pad(config):
    m = Mission.from_degrees((40.7, -74.2), (40.2, -74.2))
    m = dataclasses.replace(m, destination_pad=PadSettings(bearing_rad=math.radians(270.0)))
    p = surface_parameters(m, config, sectors=True).reshape(2, SURFACE_PARAMS + SECTOR_PARAMS)
    assert p[0, SURFACE_PARAMS:SURFACE_PARAMS + 3] == pytest.approx([0.0, 0.0, 0.0])   # the origin: no bearing
    # arriving on 270 (flying west) the approach lies east of the pad: the axis out of it points east
    # (planner.yaml's half-width 0.5236 rad: 30 deg to 2e-6 rad)
    assert p[1, SURFACE_PARAMS:] == pytest.approx([0.0, 1.0, math.tan(0.5236), 15.0], abs=1e-12)
    free = rows(0.0, np.full(72, 300.0), np.linspace(0.0, 355.0, 72),
                block=[0.0, 0.0, 0.0, FATO, 8.0, EXTENT, *p[0, SURFACE_PARAMS:]])
    assert free.min() > 1000.0                         # every direction, far inside the row's bound
    # in flight the origin's pad is left behind: no bearing there even if one is published
    m2 = dataclasses.replace(m, origin_pad=PadSettings(bearing_rad=1.0))
    q = surface_parameters(m2, config, departure=False, sectors=True).reshape(2, -1)
    assert q[0, SURFACE_PARAMS:SURFACE_PARAMS + 3] == pytest.approx([0.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def config():
    return load_config()
