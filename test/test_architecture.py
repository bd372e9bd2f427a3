"""The package's layers, as the README's Architecture section draws them: every import points down (or
sideways within a layer, without a circle), and the core never imports ROS. Read from the source with ast
(function-local imports included), so a new module that breaks the layering fails here, not in review."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# bottom first; a module may import its own layer's and every lower layer's modules. Packages stand for
# their modules (weather, studies, nodes); msg_adapters is the edge between the core's plain data and ROS.
LAYERS = [
    ("conventions", {"times", "geodesy", "splines", "atmosphere", "config", "paper"}),
    ("plain data", {"mission", "result"}),
    ("models", {"wind", "power", "airspace"}),
    ("fields and flights", {"height_blend", "wind_window", "baseline", "battery", "ensemble", "reflight", "odds", "track"}),
    ("problems", {"ocp", "transcription", "detours", "checks", "surfaces"}),
    ("solvers", {"solver", "mission_ocp", "mission_guess", "resume", "simulate"}),
    ("profile interface", {"profiles", "profiles.windowing"}),
    ("profiles", {"profiles.routing", "profiles.cruise", "profiles.full"}),
    ("planner", {"planner", "arrival"}),
    ("inputs and data", {"weather", "inputs", "replan", "service", "vertiports"}),
    ("studies and CLI", {"studies", "cli"}),
    ("adapters", {"msg_adapters"}),
    ("ROS shell", {"nodes"}),
]
LEVEL = {name: k for k, (_, names) in enumerate(LAYERS) for name in names}
CORE_TOP = LEVEL["cli"]      # everything up to the CLI is the functional core: no rclpy, no *_msgs


def _modules():
    """(module name relative to the package or 'msg_adapters...', path) of every product module."""
    for p in sorted((ROOT / "evtol_wind_planner").rglob("*.py")):
        rel = p.relative_to(ROOT / "evtol_wind_planner").with_suffix("")
        parts = [x for x in rel.parts if x != "__init__"]
        yield ".".join(parts) or "__init__", p
    for p in sorted((ROOT / "msg_adapters").rglob("*.py")):
        yield "msg_adapters", p


def _layer(module: str) -> int | None:
    """The layer of a module: its own entry, else its package's (``weather.readers`` -> weather)."""
    while module:
        if module in LEVEL:
            return LEVEL[module]
        module = module.rpartition(".")[0]
    return None


def _imports(module: str, path: Path):
    """The package modules ``path`` imports (absolute names relative to evtol_wind_planner)."""
    pkg = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg[: len(pkg) - (node.level - 1)] if node.level > 1 else pkg
                target = ".".join(base + ([node.module] if node.module else []))
                names = [f"{target}.{a.name}" if target else a.name for a in node.names]
                yield from ([target] if target else []) + names
            elif node.module and node.module.startswith("evtol_wind_planner"):
                yield node.module.removeprefix("evtol_wind_planner").lstrip(".")
            elif node.module and node.module.startswith("msg_adapters"):
                yield "msg_adapters"
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("evtol_wind_planner."):
                    yield a.name.removeprefix("evtol_wind_planner.")


def _ros_imports(path: Path):
    for node in ast.walk(ast.parse(path.read_text())):
        names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
            [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level else []
        yield from (n for n in names if n.split(".")[0] == "rclpy" or n.split(".")[0].endswith("_msgs"))


def test_every_module_has_a_layer():
    missing = [m for m, _ in _modules() if m != "__init__" and _layer(m) is None]
    assert not missing, f"modules without a layer in LAYERS (and the README's Architecture): {missing}"


def test_imports_point_down():
    up = []
    for module, path in _modules():
        mine = _layer(module)
        for target in _imports(module, path):
            theirs = _layer(target)
            if theirs is not None and mine is not None and theirs > mine:
                up.append(f"{module} ({LAYERS[mine][0]}) imports {target} ({LAYERS[theirs][0]})")
    assert not up, "\n".join(sorted(set(up)))


def test_no_import_circles():
    graph: dict[str, set] = {}
    known = {m for m, _ in _modules()}
    for module, path in _modules():
        for target in _imports(module, path):
            while target and target not in known:
                target = target.rpartition(".")[0]
            if target and target != module and not module.startswith(target + "."):
                graph.setdefault(module, set()).add(target)
    # depth-first search for a back edge
    state, cycle = {}, []

    def visit(v, stack):
        state[v] = 1
        for w in graph.get(v, ()):
            if state.get(w) == 1:
                cycle.append(stack[stack.index(w):] + [w])
            elif w not in state:
                visit(w, stack + [w])
        state[v] = 2

    for v in sorted(graph):
        if v not in state:
            visit(v, [v])
    assert not cycle, f"import circles: {cycle}"


@pytest.mark.parametrize("module,path", [(m, p) for m, p in _modules() if (_layer(m) or 0) <= CORE_TOP],
                         ids=lambda v: str(v) if isinstance(v, str) else "")
def test_the_core_never_imports_ros(module, path):
    assert not list(_ros_imports(path)), f"{module} imports {list(_ros_imports(path))}"
