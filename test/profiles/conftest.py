import sys
from pathlib import Path

# the level-flight helpers of the core tests (test/core/independent_flight.py, package-free) are shared here
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "core"))
