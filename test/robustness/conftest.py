"""Fixtures of the robustness tests (the helpers live in robust_helpers.py)."""

import pytest

from robust_helpers import LiveNode


@pytest.fixture(scope="module")
def live(request):
    """A configured, active PlannerNode in this process, one per test module."""
    n = LiveNode(f"robust_{request.module.__name__.rsplit('.', 1)[-1]}")
    yield n
    n.close()
