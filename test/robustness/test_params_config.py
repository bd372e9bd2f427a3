"""Parameters and configuration files (issue 6): an out-of-range parameter is rejected by the on-set callback
with a reason and the old value stays; a malformed config file or params file stops the node at start with
one line naming the file, the key and the reason, a non-zero exit code and no traceback; YAML is loaded
safely (a python tag is refused, never executed)."""

from __future__ import annotations

import math
import shutil
import subprocess

import pytest
import rclpy
from rclpy.parameter import Parameter

from evtol_wind_planner.config import config_dir
from evtol_wind_planner.nodes.client import executable, node_env
from evtol_wind_planner.nodes.planner_node import PlannerNode

from robust_helpers import domain_for

BAD = {
    "queue_size": [0, -5, 1001],
    "max_request_age_s": [-1.0, math.nan, math.inf, 1e6],
    "solve_time_limit_s": [0.0, -1.0, math.nan, 1e5],
    "max_departure_lag_s": [-1.0, math.nan, 1e9],
    "max_wind_age_s": [-5.0, math.inf],
    "max_wind_grid_points": [3, 2_000_000],
    "mode": ["hover", ""],
    "speed": ["warp"],
    "default_wind": ["mars"],
    "planner_config": ["/nonexistent/planner.yaml"],
    "aircraft_config": ["/nonexistent/aircraft.yaml"],
}


@pytest.fixture(scope="module")
def idle():
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain_for("params"))
    n = PlannerNode("params_test_planner", "wind_optimal", context=ctx,
                    parameter_overrides=[Parameter("autostart", value=False)])
    yield n
    n.destroy_node()
    rclpy.try_shutdown(context=ctx)


@pytest.mark.parametrize("name,value", [(k, v) for k, vs in BAD.items() for v in vs])
def test_out_of_range_parameter_is_rejected_with_a_reason_and_the_old_value_kept(idle, name, value):
    old = idle.get_parameter(name).value
    res = idle.set_parameters([Parameter(name, value=value)])[0]
    assert not res.successful
    assert name in res.reason, res.reason
    assert repr(value) in res.reason or str(value) in res.reason, res.reason
    assert idle.get_parameter(name).value == old and idle.service.params[name] == old


def test_wrong_type_and_read_only_are_rejected(idle):
    old = idle.get_parameter("queue_size").value
    try:
        res = idle.set_parameters([Parameter("queue_size", value="ten")])[0]
        assert not res.successful and "Wrong parameter type" in res.reason and "INTEGER" in res.reason
    except rclpy.exceptions.InvalidParameterTypeException as e:   # rclpy refuses before the callback
        assert "queue_size" in str(e)
    assert idle.get_parameter("queue_size").value == old
    res = idle.set_parameters([Parameter("autostart", value=False)])[0]
    assert not res.successful and "read-only" in res.reason


def test_an_atomic_batch_with_one_bad_value_changes_nothing(idle):
    before = idle.service.params
    res = idle.set_parameters_atomically([Parameter("queue_size", value=20), Parameter("speed", value="warp")])
    assert not res.successful and "speed" in res.reason
    assert idle.service.params == before and idle.get_parameter("queue_size").value == before["queue_size"]


def test_a_broken_planner_config_file_is_rejected_as_a_parameter(idle, tmp_path):
    bad = tmp_path / "planner.yaml"
    bad.write_text((config_dir() / "planner.yaml").read_text().replace("segments: 16", "segments: 2"))
    res = idle.set_parameters([Parameter("planner_config", value=str(bad))])[0]
    assert not res.successful
    assert str(bad) in res.reason and "transcription.segments: value 2 not allowed" in res.reason, res.reason
    assert idle.get_parameter("planner_config").value == ""
    good = tmp_path / "good.yaml"
    shutil.copy(config_dir() / "planner.yaml", good)
    assert idle.set_parameters([Parameter("planner_config", value=str(good))])[0].successful
    assert idle.set_parameters([Parameter("planner_config", value="")])[0].successful


# -- start-up failures: the console scripts as processes -------------------------------------------------
def _run(args, env_extra=None, exe="planner_node", timeout=120):
    env = node_env(domain_for("config_start"))
    env.update(env_extra or {})
    p = subprocess.run([executable(exe), *args], env=env, capture_output=True, text=True, timeout=timeout)
    out = (p.stdout + p.stderr).strip()
    print(f"$ {exe} {' '.join(args)}\n  exit {p.returncode}: {out}")
    return p.returncode, out


def _one_line(out, prefix):
    """Exactly one line of ours (the node name first); rcl may add its own one log line for a params file."""
    assert "Traceback" not in out, out
    ours = [ln for ln in out.splitlines() if ln.startswith(prefix)]
    assert len(ours) == 1, out
    assert all(ln.startswith(prefix) or ln.startswith("[ERROR] [") for ln in out.splitlines()), out
    return ours[0]


def _config_copy(tmp_path, **replace):
    d = tmp_path / "config"
    d.mkdir()
    for f in ("aircraft.yaml", "planner.yaml"):
        shutil.copy(config_dir() / f, d / f)
    for f, (old, new) in replace.items():
        p = d / f
        text = p.read_text()
        assert old in text
        p.write_text(text.replace(old, new))
    return d


@pytest.mark.timeout(300)
def test_bad_planner_config_parameter_fails_at_start_naming_file_key_and_reason(tmp_path):
    d = _config_copy(tmp_path, **{"planner.yaml": ("max_iter: 200", "max_iter: -3")})
    code, out = _run(["--ros-args", "-p", f"planner_config:={d / 'planner.yaml'}"])
    line = _one_line(out, "wind_optimal_planner: ")
    assert code == 2      # refused as a parameter value, before configure
    assert f"{d / 'planner.yaml'}: ipopt.max_iter: value -3 not allowed; must be > 0" in line, line


@pytest.mark.timeout(300)
@pytest.mark.parametrize("broken,expect", [
    (("mass_kg: 2940.0", "mass_kg: [2940"), "not valid YAML"),
    (("mass_kg: 2940.0", "mass_kg: heavy"), "mass_kg: expected a number, got str 'heavy'"),
    (("mass_kg: 2940.0", "mass: 2940.0"), "unknown key(s) ['mass']"),
    (("mass_kg: 2940.0", "mass_kg: !!python/object/apply:os.system ['touch PWNED']"), "not valid YAML"),
])
def test_broken_aircraft_yaml_in_the_config_dir_fails_at_start(tmp_path, broken, expect):
    text = (config_dir() / "aircraft.yaml").read_text()
    if broken[0] not in text:
        pytest.fail(f"aircraft.yaml has no line {broken[0]!r}: {text}")
    d = _config_copy(tmp_path, **{"aircraft.yaml": broken})
    code, out = _run(["--ros-args"], {"EVTOL_WIND_PLANNER_CONFIG_DIR": str(d)}, exe="great_circle_node")
    line = _one_line(out, "great_circle_planner: ")
    assert code == 1
    assert str(d / "aircraft.yaml") in line and expect in line, line
    assert not (tmp_path / "PWNED").exists() and not (d / "PWNED").exists()   # safe_load: the tag never ran


@pytest.mark.timeout(300)
@pytest.mark.parametrize("body,expect", [
    ("wind_optimal_planner:\n  ros__parameters:\n    queue_size: [1, 2\n", "Couldn't parse params file"),
    ("wind_optimal_planner:\n  ros__parameters:\n    queue_size: 0\n", "queue_size out of range"),
    ("wind_optimal_planner:\n  ros__parameters:\n    queue_size: ten\n", "'queue_size' to 'ten'"),
    ("wind_optimal_planner:\n  ros__parameters:\n    speed: warp\n", "speed: 'warp' unknown"),
])
def test_malformed_params_file_fails_at_start_in_one_line(tmp_path, body, expect):
    f = tmp_path / "params.yaml"
    f.write_text(body)
    code, out = _run(["--ros-args", "--params-file", str(f)])
    line = _one_line(out, "wind_optimal_planner: ")
    assert code == 2 and expect in line, line


@pytest.mark.timeout(300)
def test_wind_field_node_with_a_bad_parameter_fails_at_start_in_one_line(tmp_path):
    code, out = _run(["--ros-args", "-p", "field:=jupiter"], exe="wind_field_node")
    line = _one_line(out, "wind_field_source: ")
    assert code == 2 and "field: 'jupiter' unknown" in line, line
