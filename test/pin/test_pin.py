"""The refactoring pin (pin_cases.py): a guard that moving code moved no number - NOT a correctness test.

Status and IPOPT iterations must be equal; energy and duration within 1e-9 relative (a reordering of a
floating-point sum is allowed to move the last digits, nothing else). A difference is either a bug of the
move or a behaviour change that belongs in its own commit, with pin.json regenerated and the reason stated.
The cases marked ``ulp_sensitive`` (pin_cases.py: measured 85-132 iterations for one-bit changes of the
input) keep their iterations within a band.

The plans run in a subprocess with one BLAS thread (record_pin.py: the threaded OpenBLAS is not
reproducible bit for bit), the same script that records the pin.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))

from pin_cases import cases, load_pin  # noqa: E402

REL = 1e-9
SENSITIVE_BAND = 0.6     # ulp_sensitive cases: iterations within +-60 % of the pinned count


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    out = tmp_path_factory.mktemp("pin") / "planned.json"
    proc = subprocess.run([sys.executable, str(HERE / "record_pin.py"), "--check", "--json", str(out)],
                          capture_output=True, text=True, env={**os.environ, "PYTHONUNBUFFERED": "1"}, timeout=3600)
    assert out.exists(), proc.stdout[-3000:] + proc.stderr[-3000:]
    return json.loads(out.read_text())


@pytest.mark.slow
def test_the_pin_lists_every_case():
    assert set(load_pin()) == {c["id"] for c in cases()}


@pytest.mark.slow
@pytest.mark.parametrize("case", cases(), ids=lambda c: c["id"])
def test_plans_match_the_pin(planned, case):
    want, got = load_pin()[case["id"]], planned[case["id"]]
    assert got["status"] == want["status"], (got, want)
    if case.get("ulp_sensitive") and want["iterations"] is not None:
        assert abs(got["iterations"] - want["iterations"]) <= SENSITIVE_BAND * want["iterations"], (got, want)
    else:
        assert got["iterations"] == want["iterations"], (got, want)
    for k in ("energy_MJ", "duration_s"):
        if want[k] is None:
            assert got[k] is None
        else:
            assert got[k] == pytest.approx(want[k], rel=REL, abs=0.0), (k, got, want)
