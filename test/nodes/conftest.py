"""Launch fixtures: the three nodes as real processes (installed console scripts), one set per test module,
and a probe node in this process on the same private domain (LOCALHOST discovery). A module may set
``NODE_PARAMS`` (per executable: ``-p`` overrides) and ``NODE_EXECUTABLES`` (a subset of the three)."""

import os
import zlib

import pytest

from evtol_wind_planner.nodes.client import EXECUTABLES, Probe, start_nodes, stop_nodes


def _domain_id(module_name: str) -> int:
    # distinct per module and per run: 1..100 (both hash and pid vary)
    return 1 + (zlib.crc32(module_name.encode()) + os.getpid()) % 100


@pytest.fixture(scope="module")
def domain_id(request):
    return _domain_id(request.module.__name__)


@pytest.fixture(scope="module")
def procs(domain_id, tmp_path_factory, request):
    params = getattr(request.module, "NODE_PARAMS", None)
    log_dir = tmp_path_factory.mktemp("node_logs")
    ps = start_nodes(domain_id, log_dir, params, names=getattr(request.module, "NODE_EXECUTABLES", EXECUTABLES))
    ps["_log_dir"] = log_dir
    yield ps
    stop_nodes({k: v for k, v in ps.items() if not k.startswith("_")})
    if request.session.testsfailed:
        for f in sorted(log_dir.glob("*.log")):
            print(f"==== {f.name}\n{f.read_text()[-4000:]}")


@pytest.fixture(scope="module")
def probe(domain_id, procs):
    p = Probe(domain_id, name="launch_test_probe")
    yield p
    p.close()


@pytest.fixture(scope="module")
def core_planner():
    """The core planner in this process: the reference the nodes' reports are compared with."""
    from evtol_wind_planner.config import load_config
    from evtol_wind_planner.planner import Planner

    return Planner(load_config())
