"""SIGINT and SIGTERM end every node with exit code 0 at any moment of its life (``nodes/process.py``,
"Signals"): as soon as its console script caught them, in the middle of its imports, while the node is
built, during the planner's warm-up solve, and idle in its spin - also when the process inherited SIGINT
ignored, as a background job of a non-interactive shell does.

Each moment is a condition seen from outside, not a delay: the signal dispositions in /proc/<pid>/status,
a shared library the step loads appearing in /proc/<pid>/maps (rclpy, CasADi, a message type support, IPOPT,
CVODES), a log line. Before the fix, signals during the imports ended the process with -2/-15 or left it
running deaf, during the construction with 2, and 2 of 40 signals to an idle wind_field_node hung it.
"""

from __future__ import annotations

import signal
import subprocess
import time

import pytest

from evtol_wind_planner.nodes.client import executable, node_env, params_file

pytestmark = [pytest.mark.ros]

EXIT_BOUND_S = 20.0        # measured: 0.3-1.9 s on a loaded 2-core machine; a hang is for ever
MOMENT_TIMEOUT_S = 120.0


# a moment: (pid, log path) -> bool
def _caught(pid: int, log) -> bool:
    """Both stop signals have a handler (the console script's first line ran)."""
    with open(f"/proc/{pid}/status") as f:
        mask = next(int(line.split()[1], 16) for line in f if line.startswith("SigCgt:"))
    return all(mask >> (s - 1) & 1 for s in (signal.SIGINT, signal.SIGTERM))


def _mapped(fragment: str):
    def seen(pid: int, log) -> bool:
        with open(f"/proc/{pid}/maps") as f:
            return fragment in f.read()
    return seen


def _logged(text: str):
    def seen(pid: int, log) -> bool:
        return text in log.read_text(errors="replace")
    return seen


WIND_MOMENTS = {
    "handlers caught": _caught,
    "importing rclpy": _mapped("_rclpy_pybind11"),
    "importing casadi": _mapped("libcasadi"),
    "building the node": _mapped("sensor_msgs__rosidl_typesupport"),
    "spinning after its publish": _logged("publishing "),
}
PLANNER_MOMENTS = {
    "handlers caught": _caught,
    "importing rclpy": _mapped("_rclpy_pybind11"),
    "importing casadi": _mapped("libcasadi"),
    "building the node": _mapped("nav_msgs__rosidl_typesupport"),
    "warm-up solve": _mapped("libcasadi_nlpsol_ipopt"),
    "warm-up re-simulation": _mapped("libcasadi_integrator_cvodes"),
    "spinning, active": _logged("active: serving"),
}


def _start(exe: str, domain_id: int, log, ignore_sigint: bool) -> subprocess.Popen:
    cmd = [executable(exe), "--ros-args", "--params-file", str(params_file())]
    old = signal.signal(signal.SIGINT, signal.SIG_IGN) if ignore_sigint else None   # inherited through exec
    try:
        with open(log, "wb") as out:
            return subprocess.Popen(cmd, env=node_env(domain_id), stdout=out, stderr=subprocess.STDOUT)
    finally:
        if old is not None:
            signal.signal(signal.SIGINT, old)


def _signal_at(exe: str, moment, sig: int, domain_id: int, log, ignore_sigint: bool = False) -> tuple:
    """Start ``exe``, wait for ``moment``, send ``sig``: (exit code or None if still running, seconds to exit)."""
    p = _start(exe, domain_id, log, ignore_sigint)
    try:
        deadline = time.monotonic() + MOMENT_TIMEOUT_S
        while True:
            assert p.poll() is None, f"{exe} ended ({p.returncode}) before the moment: {log.read_text()[-2000:]}"
            try:
                if moment(p.pid, log):
                    break
            except FileNotFoundError:   # the process is gone: the poll above says how
                continue
            assert time.monotonic() < deadline, f"{exe}: the moment never came: {log.read_text()[-2000:]}"
            time.sleep(0.002)   # polling a condition with a bound, not a synchronisation sleep
        t = time.monotonic()
        p.send_signal(sig)
        try:
            code = p.wait(timeout=EXIT_BOUND_S)
        except subprocess.TimeoutExpired:
            code = None
        return code, time.monotonic() - t
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()


def _check(exe, name, moment, sig, domain_id, tmp_path, ignore_sigint=False):
    log = tmp_path / f"{exe}.log"
    code, exit_s = _signal_at(exe, moment, sig, domain_id, log, ignore_sigint)
    what = f"{exe}: {signal.Signals(sig).name} at '{name}'"
    assert code == 0, f"{what}: exit code {code} after {exit_s:.1f} s (None: still running); log:\n" \
                      f"{log.read_text(errors='replace')[-3000:]}"
    print(f"\n{what}: exit 0 after {exit_s * 1e3:.0f} ms")


@pytest.mark.timeout(300)
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("name", list(WIND_MOMENTS))
def test_wind_field_node_exits_0_on_a_signal_at_any_moment(name, sig, domain_id, tmp_path):
    _check("wind_field_node", name, WIND_MOMENTS[name], sig, domain_id, tmp_path)


@pytest.mark.timeout(300)
@pytest.mark.parametrize("name", list(PLANNER_MOMENTS))
def test_planner_node_exits_0_on_a_signal_at_any_moment(name, domain_id, tmp_path):
    # the signals alternate over the moments (a planner start costs a warm-up); both reach every step
    sig = (signal.SIGTERM, signal.SIGINT)[list(PLANNER_MOMENTS).index(name) % 2]
    _check("planner_node", name, PLANNER_MOMENTS[name], sig, domain_id, tmp_path)


@pytest.mark.timeout(300)
def test_great_circle_node_exits_0_on_sigterm_during_its_warm_up(domain_id, tmp_path):
    _check("great_circle_node", "warm-up solve", PLANNER_MOMENTS["warm-up solve"], signal.SIGTERM, domain_id,
           tmp_path)


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_an_idle_node_never_misses_a_signal(domain_id, tmp_path):
    """The lost wake-up of rclpy's own handling hung 2 in 40 of these (SIGTERM, and SIGINT inherited
    ignored); 16 runs would have caught it with probability 1 - 0.95^16 = 56 %, the whole module more."""
    moment = WIND_MOMENTS["spinning after its publish"]
    for k in range(16):
        sig, ignored = ((signal.SIGTERM, False), (signal.SIGINT, True))[k % 2]
        _check("wind_field_node", f"spinning (run {k}{', SIGINT inherited ignored' if ignored else ''})", moment,
               sig, domain_id, tmp_path, ignore_sigint=ignored)
