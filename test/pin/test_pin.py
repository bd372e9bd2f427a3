"""The refactoring pin (pin_cases.py): a guard that moving code moved no number - NOT a correctness test.

Status and IPOPT iterations must be equal; energy and duration within 1e-9 relative (a reordering of a
floating-point sum is allowed to move the last digits, nothing else). A difference is either a bug of the
move or a behaviour change that belongs in its own commit, with pin.json regenerated and the reason stated.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from pin_cases import Inputs, cases, load_pin, run_case  # noqa: E402

REL = 1e-9


@pytest.fixture(scope="module")
def inputs():
    return Inputs()


@pytest.mark.slow
def test_the_pin_lists_every_case():
    assert set(load_pin()) == {c["id"] for c in cases()}


@pytest.mark.slow
@pytest.mark.parametrize("case", cases(), ids=lambda c: c["id"])
def test_plans_match_the_pin(inputs, case):
    # the cases depend on the order they run in (one planner, its caches); pytest keeps the listed order
    want = load_pin()[case["id"]]
    got = run_case(inputs, case)
    assert got["status"] == want["status"], (got, want)
    assert got["iterations"] == want["iterations"], (got, want)
    for k in ("energy_MJ", "duration_s"):
        if want[k] is None:
            assert got[k] is None
        else:
            assert got[k] == pytest.approx(want[k], rel=REL, abs=0.0), (k, got, want)
