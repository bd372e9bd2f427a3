import pytest

from evtol_wind_planner.config import load_config


@pytest.fixture(scope="session")
def config():
    return load_config()
