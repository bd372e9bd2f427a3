"""EnsembleWind (issue 21): member fields on one grid, their mean, the nominal choice, named rejections.

Truth: the member arrays built here and their mean computed here by hand (a sum over members divided by
their count), not by the class."""

import numpy as np
import pytest

from evtol_wind_planner.ensemble import EnsembleWind
from evtol_wind_planner.wind import GridWind, WindError

LAT = 40.0 + 0.1 * np.arange(4)
LON = -74.0 + 0.125 * np.arange(5)
T0 = 1_737_000_000.0
TIMES = T0 + 3600.0 * np.arange(3)
LEVELS = np.array([150.0, 500.0, 1200.0])


def member(k, times=TIMES, levels=LEVELS, lat=LAT, lon=LON, name=None):
    """Member k: a field varying in every axis, different per member."""
    t, z, la, lo = np.meshgrid(np.arange(np.size(times)), np.arange(np.size(levels)), lat, lon, indexing="ij")
    wn = 2.0 * k - 3.0 + 0.5 * t + 0.01 * z + (la - 40) * 7 - (lo + 74) * 3
    we = -1.5 * k + 0.2 * t * z + (la - 40) * (lo + 74)
    return GridWind(lat, lon, wn, we, times_s=times, levels_m=levels, name=name or f"m{k}")


def test_mean_is_the_member_mean_of_both_components():
    numbers = (0, 1, 2, 5)
    members = [member(k) for k in numbers]
    ens = EnsembleWind(tuple(members), numbers, name="gefs")
    hand_n = (members[0].wind_north_mps + members[1].wind_north_mps + members[2].wind_north_mps
              + members[3].wind_north_mps) / 4
    hand_e = sum(m.wind_east_mps for m in members) / 4
    m = ens.mean()
    np.testing.assert_allclose(m.wind_north_mps, hand_n, rtol=0, atol=1e-13)
    np.testing.assert_allclose(m.wind_east_mps, hand_e, rtol=0, atol=1e-13)
    np.testing.assert_array_equal(m.levels_m, LEVELS)
    np.testing.assert_array_equal(m.times_s, TIMES)
    # at one height: the mean of the members at that height (linear in height, so the same as above there)
    h = ens.at_altitude(300.0)
    assert isinstance(h, EnsembleWind) and h.numbers == numbers and h.levels_m is None
    for k, mem in enumerate(members):
        np.testing.assert_array_equal(h.member(k).wind_north_mps, mem.at_altitude(300.0).wind_north_mps)
    np.testing.assert_allclose(h.mean().wind_east_mps, sum(x.at_altitude(300.0).wind_east_mps for x in members) / 4,
                               rtol=0, atol=1e-13)
    assert h.mean().levels_used_m() == (150.0, 500.0)


def test_nominal_member_control_and_the_shared_axes():
    ens = EnsembleWind(tuple(member(k) for k in (3, 0, 7)), (3, 0, 7))
    assert len(ens) == 3 and ens.control_index == 1
    assert ens.control() is ens.members[1] and ens.nominal("control") is ens.members[1]
    assert ens.nominal(2) is ens.members[2] and ens.member(0) is ens.members[0]
    assert ens.nominal("mean") is ens.mean()
    np.testing.assert_array_equal(ens.lat_deg, LAT)
    np.testing.assert_array_equal(ens.epochs_s, TIMES)
    np.testing.assert_array_equal(ens.levels_m, LEVELS)
    text = ens.describe()
    assert "ensemble of 3 members" in text and "numbers 3, 0, 7" in text and "control 0" in text
    assert "grid 4x5" in text


@pytest.mark.parametrize("which, pattern", [
    ("median", r"ensemble\.nominal: 'median'; expected 'mean', 'control' or a member index 0\.\.1"),
    (2, r"member index 2 out of range: 2 members, indices 0\.\.1"),
    (-1, r"member index -1 out of range"),
    (True, r"ensemble\.nominal: True"),
    (1.0, r"ensemble\.nominal: 1\.0"),
])
def test_nominal_names_a_bad_choice(which, pattern):
    ens = EnsembleWind((member(0), member(1)), (0, 1), name="ens")
    with pytest.raises(WindError, match=pattern):
        ens.nominal(which)


def test_no_control():
    ens = EnsembleWind((member(1), member(2)), (1, 2), name="pf")
    assert ens.control_index is None and "no control" in ens.describe()
    with pytest.raises(WindError, match=r"pf: no control forecast \(member number 0\) among member numbers 1, 2"):
        ens.control()


@pytest.mark.parametrize("other, pattern", [
    (member(2, lat=LAT + 0.05), r"ens: member 2 \(index 1\): latitudes 4 values 40\.05\.\.40\.35 deg differ from "
                                r"member 0's 4 values 40\.\.40\.3 deg"),
    (member(2, lon=-74.0 + 0.125 * np.arange(6)), r"member 2 \(index 1\): longitudes 6 values"),
    (member(2, times=TIMES[:2]), r"member 2 \(index 1\): epochs 2 values .* differ from member 0's 3 values"),
    (member(2, times=TIMES + 1800.0), r"member 2 \(index 1\): epochs"),
    (member(2, levels=np.array([150.0, 500.0, 1300.0])), r"member 2 \(index 1\): levels 3 values 150\.\.1300 m MSL "
                                                         r"differ from member 0's 3 values 150\.\.1200 m MSL"),
])
def test_members_that_do_not_share_grid_epochs_or_levels_are_named(other, pattern):
    with pytest.raises(WindError, match=pattern):
        EnsembleWind((member(0), other), (0, 2), name="ens")


def test_single_level_members_against_multi_level_ones_are_named():
    flat = member(1).at_altitude(500.0)
    with pytest.raises(WindError, match=r"member 1 \(index 1\): levels none differ from member 0's 3 values"):
        EnsembleWind((member(0), flat), (0, 1), name="ens")


@pytest.mark.parametrize("members, numbers, pattern", [
    ((), (), "at least one member"),
    ((member(0), member(1)), (0,), "1 member numbers for 2 members"),
    ((member(0), member(1)), (0, 0), "member number 0 given twice"),
    ((member(0), member(1)), (0, -1), r"member number -1 \(index 1\) is not an integer >= 0"),
    ((member(0), member(1)), (0, 1.5), r"member number 1\.5 \(index 1\) is not an integer >= 0"),
    ((member(0), "wind"), (0, 1), r"member 1 \(index 1\) is a str, expected a GridWind"),
])
def test_malformed_containers_are_named(members, numbers, pattern):
    with pytest.raises(WindError, match=pattern):
        EnsembleWind(members, numbers, name="ens")


def test_numpy_integer_numbers_and_indices_are_accepted():
    ens = EnsembleWind((member(0), member(1)), (np.int64(0), np.int32(4)))
    assert ens.numbers == (0, 4) and all(type(n) is int for n in ens.numbers)
    assert ens.nominal(np.int64(1)) is ens.members[1]
