"""Every command of the README's "Using it" section runs as written.

The commands are read from the README itself - the shell code block(s) of "## Using it" - so editing the README
is what this test checks; there is no copy of them here. Each runs verbatim in bash, in a fresh temporary
directory holding a copy of the repository's ``examples/`` and a ``.venv`` link to the environment running the
tests (so the README's ``. .venv/bin/activate`` works there too), with that environment's ``bin/`` first on
PATH; commands that write output (``reproduce --out reproduce``, a study's ``study_<name>/``) write there, not
into the repository. What counts as "worked" is read off the command: exit code 0, and for ``--json`` a JSON
object with the keys that subcommand promises; for a study every row OK; for ``reproduce`` its comparison
table. The Python snippet of the same section runs too, and every plan it makes must be OK.

The Makefile runs pytest from ``test/`` over the whole repository; the repository is found from this file.
"""

from __future__ import annotations

import json
import math
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
README = REPO / "README.md"
VENV = Path(sys.prefix)          # the environment running the tests: the one `make install` made
SETUP = re.compile(r"^(\.|source)\s")   # lines that set the shell up (". .venv/bin/activate"), not commands
OK = ("OK", "OK_RETRIED")


def using_it_section(text: str) -> str:
    m = re.search(r"^## Using it\s*$(.*?)(?=^## )", text, flags=re.MULTILINE | re.DOTALL)
    assert m, 'README.md has no "## Using it" section'
    return m.group(1)


def code_blocks(section: str, languages: tuple[str, ...]) -> list[str]:
    return [m.group(2) for m in re.finditer(r"^```(\w*)\n(.*?)^```", section, flags=re.MULTILINE | re.DOTALL)
            if m.group(1) in languages]


def logical_lines(block: str) -> list[str]:
    """The block's commands: backslash continuations joined, blank and comment-only lines dropped."""
    out, cur = [], ""
    for line in block.splitlines():
        if line.rstrip().endswith("\\"):
            cur += line.rstrip()[:-1] + " "
            continue
        cur += line
        if cur.strip() and not cur.lstrip().startswith("#"):
            out.append(cur.strip())
        cur = ""
    assert not cur.strip(), f"a continuation line ends the block: {cur!r}"
    return out


def readme_commands() -> tuple[list[str], list[str]]:
    """(set-up lines, commands) of the shell blocks of "Using it", in README order."""
    setup, commands = [], []
    for block in code_blocks(using_it_section(README.read_text()), ("sh", "bash", "shell", "console")):
        for line in logical_lines(block):
            (setup if SETUP.match(line) else commands).append(line)
    return setup, commands


def readme_python() -> list[str]:
    return code_blocks(using_it_section(README.read_text()), ("python", "py"))


def argv_of(command: str) -> list[str]:
    return shlex.split(command, comments=True)


def subcommand(argv: list[str]) -> str:
    """The word after the program and its global options (--config FILE, --aircraft FILE)."""
    i = 1
    while i < len(argv) and argv[i].startswith("-"):
        i += 2
    return argv[i] if i < len(argv) else ""


def option(argv: list[str], name: str, default=None):
    return argv[argv.index(name) + 1] if name in argv else default


def _is_slow(command: str) -> bool:
    argv = argv_of(command)
    return subcommand(argv) in ("study", "reproduce") or option(argv, "--profile") == "full"


def _id(i: int, command: str) -> str:
    argv = argv_of(command)
    flags = [a.lstrip("-") for a in argv if a.startswith("--") and a not in ("--origin", "--destination")]
    return "-".join([f"{i:02d}", subcommand(argv) or argv[0], *flags[:4]])


SETUP_LINES, COMMANDS = readme_commands()
PARAMS = [pytest.param(c, id=_id(i, c), marks=[pytest.mark.slow] if _is_slow(c) else [])
          for i, c in enumerate(COMMANDS, 1)]


@pytest.fixture
def workdir(tmp_path):
    """A fresh directory as a fresh clone's root would look to the commands: examples/ and .venv."""
    shutil.copytree(REPO / "examples", tmp_path / "examples")
    (tmp_path / ".venv").symlink_to(VENV, target_is_directory=True)
    return tmp_path


def run_shell(script: str, cwd: Path, timeout_s: float) -> subprocess.CompletedProcess:
    env = {**os.environ, "PATH": f"{VENV / 'bin'}{os.pathsep}{os.environ.get('PATH', '')}"}
    return subprocess.run(["bash", "-c", script], cwd=cwd, env=env, capture_output=True, text=True, check=False,
                          timeout=timeout_s)


def last_json(stdout: str) -> dict:
    lines = [ln for ln in stdout.splitlines() if ln.strip()]
    assert lines, "no output"
    return json.loads(lines[-1])


def check_plan(argv: list[str], out: subprocess.CompletedProcess) -> None:
    if "--json" in argv:
        d = last_json(out.stdout)
        assert d["solver_status"] in OK, d
        assert math.isfinite(d["energy_MJ"]) and d["energy_MJ"] > 0, d
        assert d["mode"] == option(argv, "--mode", "wind_optimal") and d["speed"] == option(argv, "--speed", "fixed")
        if "--airspace" in argv:
            assert d["zones_considered"] >= 1 and d["min_zone_clearance_m"] > 0, d
            assert any(c["status"] in OK for c in d["airspace_candidates"]), d
        if option(argv, "--profile") == "full":
            assert d["mission_energy_MJ"] == pytest.approx(sum(p["energy_MJ"] for p in d["phases"]), rel=1e-9)
            assert 0 <= d["soc_at_landing"] <= 1, d
        return
    first = out.stdout.splitlines()[0] if out.stdout else ""
    assert first.split(":")[0] in OK, out.stdout
    assert "energy_MJ:" in out.stdout, out.stdout
    wind = option(argv, "--wind")
    if wind is not None and "/" in wind:          # a forecast file: the plan names the epochs it used
        assert "wind_epochs_used_s:" in out.stdout, out.stdout


def check_wind_analyze(argv: list[str], out: subprocess.CompletedProcess) -> None:
    if "--json" in argv:
        d = last_json(out.stdout)
        assert {"epoch", "mean_speed_mps", "level", "wind_north", "wind_east", "model"} <= set(d), d
        assert d["model"] in ("uniform", "linear"), d
        assert {"mean", "std", "a", "b", "c", "r2"} <= set(d["wind_north"]), d
    else:
        assert "strongest mean wind" in out.stdout, out.stdout


def check_study(argv: list[str], out: subprocess.CompletedProcess, cwd: Path) -> None:
    m = re.search(r"^(\S+): (\d+) rows \(0 not OK\) -> (\S+)/results\.csv", out.stdout, flags=re.MULTILINE)
    assert m, out.stdout
    rows = int(m.group(2))
    csv = cwd / m.group(3) / "results.csv"
    assert rows > 0 and csv.is_file()
    assert len(csv.read_text().strip().splitlines()) == rows + 1     # a header and a row per plan


def check_reproduce(argv: list[str], out: subprocess.CompletedProcess, cwd: Path) -> None:
    table = cwd / option(argv, "--out", "reproduce") / "comparison.md"
    assert table.is_file(), out.stdout
    text = table.read_text()
    assert "| case | route |" in text and "dfw-simulated" in text, text[:400]


def test_the_using_it_section_has_commands_and_a_snippet():
    assert COMMANDS, 'no shell commands in the README\'s "Using it"'
    assert readme_python(), 'no Python snippet in the README\'s "Using it"'
    for c in COMMANDS:
        assert argv_of(c)[0] == "evtol-wind-planner", c


def test_every_file_the_commands_name_is_shipped():
    # cheap, so a renamed example fails fast, before the slow commands run
    for c in COMMANDS:
        for a in argv_of(c):
            if a.startswith("examples/"):
                assert (REPO / a).is_file(), f"{a} (named in the README: {c!r}) is not in the repository"


@pytest.mark.parametrize("command", PARAMS)
def test_readme_command_runs_verbatim(command, workdir):
    script = "\n".join(["set -e", *SETUP_LINES, command])
    out = run_shell(script, workdir, timeout_s=900 if _is_slow(command) else 300)
    assert out.returncode == 0, f"{command}\nexit {out.returncode}\nstdout:\n{out.stdout}\nstderr:\n{out.stderr}"
    argv = argv_of(command)
    sub = subcommand(argv)
    if sub == "plan":
        check_plan(argv, out)
    elif sub == "wind-analyze":
        check_wind_analyze(argv, out)
    elif sub == "study":
        check_study(argv, out, workdir)
    elif sub == "reproduce":
        check_reproduce(argv, out, workdir)
    else:
        assert out.stdout.strip(), f"{command}: no output"


# runs the snippet as a script and reports the status of every plan result it leaves behind
SNIPPET_RUNNER = r"""
import json, sys
ns = {"__name__": "__main__"}
exec(compile(sys.stdin.read(), "README.md (Using it)", "exec"), ns)
from evtol_wind_planner.result import PlanResult
print(json.dumps({k: v.status for k, v in ns.items() if isinstance(v, PlanResult)}))
"""


@pytest.mark.parametrize("snippet", readme_python(), ids=lambda s: f"snippet-{len(s.splitlines())}-lines")
def test_readme_python_snippet_runs(snippet, tmp_path):
    out = subprocess.run([sys.executable, "-c", SNIPPET_RUNNER], input=snippet, cwd=tmp_path, capture_output=True,
                         text=True, timeout=300, check=False)
    assert out.returncode == 0, out.stderr
    statuses = last_json(out.stdout)
    assert statuses and all(s in OK for s in statuses.values()), statuses
