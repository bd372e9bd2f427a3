"""The launch file (full ROS installs only, not importable here) stays in step with the console scripts."""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _launch_nodes():
    tree = ast.parse((ROOT / "launch" / "evtol_wind_planner.launch.py").read_text())
    nodes = {}
    for call in ast.walk(tree):
        if isinstance(call, ast.Call) and getattr(call.func, "id", "") == "Node":
            kw = {k.arg: k.value.value for k in call.keywords if isinstance(k.value, ast.Constant)}
            nodes[kw["executable"]] = kw["name"]
    return nodes


def test_launch_file_starts_every_console_script_with_its_node_name():
    from evtol_wind_planner.nodes.client import NODE_NAMES

    scripts = set(re.findall(r'"(\w+_node) = evtol_wind_planner\.nodes\.', (ROOT / "setup.py").read_text()))
    nodes = _launch_nodes()
    assert set(nodes) == scripts == set(NODE_NAMES)
    assert nodes == NODE_NAMES
    text = (ROOT / "launch" / "evtol_wind_planner.launch.py").read_text()
    assert text.count('package="evtol_wind_planner"') == len(scripts)
