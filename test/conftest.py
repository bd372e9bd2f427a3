"""Shared fixtures. Tests import the *installed* package (make test installs it first)."""

import os

import pytest

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


@pytest.fixture(scope="session")
def config():
    from evtol_wind_planner.config import load_config

    return load_config()


@pytest.fixture(scope="session")
def planner(config):
    from evtol_wind_planner.planner import Planner

    return Planner(config)
