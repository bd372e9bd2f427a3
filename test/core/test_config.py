"""Configuration files become validated, frozen dataclasses; errors name file, key and value."""

import dataclasses

import pytest
import yaml

from evtol_wind_planner.config import ConfigError, config_dir, load_aircraft, load_planner


def test_installed_config_has_table_1(config):
    ac = config.aircraft
    assert (ac.cruise_airspeed_mps, ac.rotor_radius_m, ac.rotor_disk_area_m2, ac.mass_kg) == (50.41, 4.0, 50.26, 2940.0)
    assert (ac.solidity, ac.mean_blade_drag_coefficient, ac.profile_power_factor) == (0.055, 0.0089, 0.97)
    assert (ac.induced_power_factor, ac.rotor_speed_radps, ac.max_power_W, ac.rotor_count) == (1.75, 30.12, 494250.0, 4)
    assert ac.drag_area_m2 == 1.1984 and ac.cruise_altitude_m == pytest.approx(1600 * 0.3048)
    with pytest.raises(dataclasses.FrozenInstanceError):
        ac.mass_kg = 1.0


def _write(tmp_path, mutate):
    data = yaml.safe_load((config_dir() / "aircraft.yaml").read_text())
    mutate(data)
    p = tmp_path / "aircraft.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


@pytest.mark.parametrize("mutate, match", [
    (lambda d: d.update(mass_kg=-5.0), r"mass_kg: value -5.0 not allowed"),
    (lambda d: d.pop("rotor_radius_m"), r"rotor_radius_m: missing required key"),
    (lambda d: d.update(solidity="high"), r"solidity: expected a number, got str"),
    (lambda d: d.update(rotor_count=2.5), r"rotor_count: expected a whole number"),
    (lambda d: d.update(wingspan_m=3.0), r"unknown key\(s\) \['wingspan_m'\]"),
])
def test_bad_aircraft_files_name_the_key(tmp_path, mutate, match):
    p = _write(tmp_path, mutate)
    with pytest.raises(ConfigError, match=match) as e:
        load_aircraft(p)
    assert str(p) in str(e.value)


def test_bad_planner_files(tmp_path):
    p = tmp_path / "planner.yaml"
    p.write_text("transcription: {scheme: euler}\n")
    with pytest.raises(ConfigError, match=r"transcription.scheme: value 'euler' not allowed"):
        load_planner(p)
    p.write_text("limits: {min_airspeed_mps: 80, max_airspeed_mps: 60}\n")
    with pytest.raises(ConfigError, match="min_airspeed_mps"):
        load_planner(p)
    p.write_text("limits: [1, 2\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_planner(p)
    p.write_text("!!python/object/apply:os.system ['echo unsafe']\n")
    with pytest.raises(ConfigError, match="not valid YAML"):  # safe_load refuses python tags
        load_planner(p)
