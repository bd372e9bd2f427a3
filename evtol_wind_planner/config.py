"""Configuration: YAML files in ``config/`` become frozen, validated dataclasses.

This is the one module that reads configuration files. Every key carries its unit in its name (SI
throughout). A missing key, an unknown key, a wrong type or an out-of-range value raises
:class:`ConfigError` (a ``ValueError``) naming the file, the key, the value and what is allowed.
YAML is always loaded with ``yaml.safe_load``.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import yaml

__all__ = [
    "ConfigError",
    "AircraftConfig",
    "TranscriptionConfig",
    "LimitsConfig",
    "IpoptConfig",
    "ChecksConfig",
    "ModelConfig",
    "FullMissionConfig",
    "BatteryConfig",
    "AirspaceConfig",
    "WindWindowConfig",
    "EnsembleConfig",
    "PlannerConfig",
    "Config",
    "config_dir",
    "load_aircraft",
    "load_planner",
    "load_config",
]


class ConfigError(ValueError):
    """A configuration file or mapping is malformed; the message names file, key and reason."""


def _positive(v: float) -> bool:
    return v > 0


def _nonnegative(v: float) -> bool:
    return v >= 0


def _spec(check=_positive, allowed: str = "> 0", **kw):
    return field(metadata={"check": check, "allowed": allowed}, **kw)


def _from_mapping(cls, data: Any, where: str):
    """Build dataclass ``cls`` from ``data``, validating every field (type, range, presence)."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where or 'top level'}: expected a mapping, got {type(data).__name__} {data!r}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ConfigError(f"{where + ': ' if where else ''}unknown key(s) {unknown}; allowed keys are {sorted(fields)}")
    values = {}
    for name, f in fields.items():
        key = f"{where}.{name}" if where else name
        if name not in data:
            if f.default is not dataclasses.MISSING:
                values[name] = f.default
                continue
            if f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
                values[name] = f.default_factory()  # type: ignore[misc]
                continue
            raise ConfigError(f"{key}: missing required key")
        raw = data[name]
        kind = f.type if isinstance(f.type, str) else f.type.__name__
        if kind in ("float", "int"):
            if kind == "float" and isinstance(raw, str):
                # YAML 1.1 (PyYAML) reads 1e-9 - an exponent without a dot - as a string
                try:
                    raw = float(raw)
                except ValueError:
                    pass
            if isinstance(raw, bool) or not isinstance(raw, (int, float)):
                raise ConfigError(f"{key}: expected a number, got {type(raw).__name__} {raw!r}")
            if kind == "int" and not float(raw).is_integer():
                raise ConfigError(f"{key}: expected a whole number, got {raw!r}")
            value = int(raw) if kind == "int" else float(raw)
            if not math.isfinite(value):
                raise ConfigError(f"{key}: expected a finite number, got {raw!r}")
            check = f.metadata.get("check")
            if check is not None and not check(value):
                raise ConfigError(f"{key}: value {raw!r} not allowed; must be {f.metadata['allowed']}")
        elif kind == "bool":
            if not isinstance(raw, bool):
                raise ConfigError(f"{key}: expected true or false, got {raw!r}")
            value = raw
        elif kind == "str":
            if not isinstance(raw, str):
                raise ConfigError(f"{key}: expected a string, got {type(raw).__name__} {raw!r}")
            choices = f.metadata.get("choices")
            if choices and raw not in choices:
                raise ConfigError(f"{key}: value {raw!r} not allowed; choose one of {list(choices)}")
            value = raw
        elif dataclasses.is_dataclass(kind_cls := _NESTED.get(kind)):
            value = _from_mapping(kind_cls, raw, key)
        elif kind.startswith("dict"):
            if not isinstance(raw, Mapping):
                raise ConfigError(f"{key}: expected a mapping, got {raw!r}")
            value = dict(raw)
        else:  # pragma: no cover - a programming error in this module
            raise TypeError(f"unsupported config field type {kind} for {key}")
        values[name] = value
    obj = cls(**values)
    post = getattr(obj, "validate", None)
    if post is not None:
        post(where)
    return obj


@dataclass(frozen=True)
class AircraftConfig:
    """The eVTOL of Table 1 (SI units; the unit is in each name)."""

    cruise_airspeed_mps: float = _spec()
    rotor_radius_m: float = _spec()
    rotor_disk_area_m2: float = _spec()
    mass_kg: float = _spec()
    rotor_count: int = _spec()
    solidity: float = _spec()
    mean_blade_drag_coefficient: float = _spec()
    profile_power_factor: float = _spec()
    induced_power_factor: float = _spec()
    rotor_speed_radps: float = _spec()
    max_power_W: float = _spec()
    drag_area_m2: float = _spec()
    cruise_altitude_m: float = _spec(_nonnegative, ">= 0 (above MSL)")

    @property
    def tip_speed_mps(self) -> float:
        """Omega R (m/s)."""
        return self.rotor_speed_radps * self.rotor_radius_m


@dataclass(frozen=True)
class TranscriptionConfig:
    scheme: str = field(default="hermite_simpson",
                        metadata={"choices": ("hermite_simpson", "radau")})
    segments: int = _spec(lambda v: 4 <= v <= 2000, "an integer in [4, 2000]", default=16)
    radau_degree: int = _spec(lambda v: 1 <= v <= 9, "an integer in [1, 9]", default=3)
    end_clustering: float = _spec(lambda v: 0 <= v <= 1, "in [0, 1]", default=0.5)
    start_intervals: int = _spec(lambda v: 0 <= v <= 200, "an integer in [0, 200]", default=8)
    start_fraction: float = _spec(lambda v: 0 < v < 0.5, "in (0, 0.5)", default=0.05)


@dataclass(frozen=True)
class LimitsConfig:
    min_airspeed_mps: float = _spec(default=15.0)
    max_airspeed_mps: float = _spec(default=95.0)
    max_bank_rad: float = _spec(lambda v: 0 < v < math.pi / 2, "in (0, pi/2)", default=0.5236)
    max_turn_rate_radps: float = _spec(default=0.2)
    max_acceleration_mps2: float = _spec(default=1.0)
    min_along_track_speed_mps: float = _spec(default=1.0)
    max_route_length_m: float = _spec(default=185200.0)
    min_route_length_m: float = _spec(default=100.0)

    def validate(self, where: str) -> None:
        if self.min_airspeed_mps >= self.max_airspeed_mps:
            raise ConfigError(f"{where}.min_airspeed_mps: {self.min_airspeed_mps} must be below "
                              f"max_airspeed_mps {self.max_airspeed_mps}")
        if self.min_route_length_m >= self.max_route_length_m:
            raise ConfigError(f"{where}.min_route_length_m: {self.min_route_length_m} must be below "
                              f"max_route_length_m {self.max_route_length_m}")


@dataclass(frozen=True)
class IpoptConfig:
    tol: float = _spec(default=1e-9)
    acceptable_tol: float = _spec(default=1e-6)
    acceptable_constr_viol_tol: float = _spec(default=1e-8)
    max_iter: int = _spec(default=200)
    mu_strategy: str = field(default="adaptive", metadata={"choices": ("adaptive", "monotone")})
    print_level: int = _spec(lambda v: 0 <= v <= 12, "an integer in [0, 12]", default=0)
    linear_solver: str = field(default="mumps", metadata={"choices": ("mumps", "ma27", "ma57", "ma86", "ma97")})


@dataclass(frozen=True)
class ChecksConfig:
    resim_rtol: float = _spec(default=1e-7)
    resim_atol: float = _spec(default=1e-8)
    max_resim_miss_fraction: float = _spec(default=1e-3)
    max_resim_energy_rel: float = _spec(default=1e-3)
    local_optimum_tolerance: float = _spec(_nonnegative, ">= 0", default=1e-6)
    baseline_samples: int = _spec(lambda v: v >= 11, "an integer >= 11", default=401)
    # a flight that departs or arrives outside a multi-epoch forecast's time span: "warn" (the wind is held
    # at the first/last epoch, the plan is reported with a warning) or "error" (status WIND_COVERAGE)
    outside_forecast: str = field(default="warn", metadata={"choices": ("warn", "error")})


@dataclass(frozen=True)
class WindWindowConfig:
    """The route-aligned window through which the NLP sees a gridded wind (:mod:`..wind_window`)."""

    along_points: int = _spec(lambda v: 4 <= v <= 64, "an integer in [4, 64]", default=12)
    cross_points: int = _spec(lambda v: 4 <= v <= 64, "an integer in [4, 64]", default=7)
    min_epochs: int = _spec(lambda v: 1 <= v <= 16, "an integer in [1, 16]", default=2)
    along_margin: float = _spec(default=0.1)
    half_width: float = _spec(default=0.25)
    oversample: int = _spec(lambda v: 1 <= v <= 8, "an integer in [1, 8]", default=3)
    edge_fraction: float = _spec(lambda v: 0 < v < 1, "in (0, 1)", default=0.8)
    widen_factor: float = _spec(lambda v: v > 1, "> 1", default=2.0)
    max_widenings: int = _spec(_nonnegative, ">= 0", default=3)
    span_factor: float = _spec(lambda v: v >= 1, ">= 1", default=1.5)


@dataclass(frozen=True)
class ModelConfig:
    include_wind_rate_terms: bool = False


#: the steepest approach/departure surface (horizontal per vertical) the full profile's rounded surface rows
#: allow: steeper, the rounding would lift the surface over the pad above the top of the vertical climb
#: (surfaces.SURFACE_CENTRE_M; ICAO Annex 14 Vol II's steepest slope category is 12.5 %, 8:1)
MIN_SURFACE_SLOPE = 2.0
#: a pad's approach/departure sector's half-width (rad): at least 1 deg (a narrower sector is a line the NLP's
#: samples cannot follow), at most 80 deg (its sides' slope, tan(half-width), stays finite)
MIN_SECTOR_HALF_WIDTH_RAD, MAX_SECTOR_HALF_WIDTH_RAD = math.radians(1.0), math.radians(80.0)


@dataclass(frozen=True)
class FullMissionConfig:
    """``profile: full`` - the vertiport-to-vertiport mission (mission_ocp.py, profiles/full.py). Values are assumptions unless a
    comment in planner.yaml cites a source; the paper plans the cruise only."""

    hover_min_s: float = _spec(_nonnegative, ">= 0", default=15.0)
    hover_max_s: float = _spec(default=120.0)
    vertical_climb_height_m: float = _spec(default=15.24)
    max_climb_rate_mps: float = _spec(default=5.08)
    max_descent_rate_mps: float = _spec(default=5.08)
    max_vertical_acceleration_mps2: float = _spec(default=1.0)
    vrs_max_descent_rate_vh: float = _spec(lambda v: 0 < v < 2, "in (0, 2)", default=0.25)
    vrs_clear_forward_speed_vh: float = _spec(default=1.0)
    vrs_descent_rate_slope: float = _spec(default=1.0)
    vrs_smoothing_mps: float = _spec(default=0.5)
    airspeed_floor_mps: float = _spec(default=0.01)
    phase_min_s: float = _spec(default=2.0)
    phase_max_s: float = _spec(default=1800.0)
    transition_max_s: float = _spec(default=240.0)
    descent_max_s: float = _spec(default=300.0)
    hover_segments: int = _spec(lambda v: 1 <= v <= 100, "an integer in [1, 100]", default=2)
    vertical_segments: int = _spec(lambda v: 1 <= v <= 200, "an integer in [1, 200]", default=6)
    transition_segments: int = _spec(lambda v: 2 <= v <= 400, "an integer in [2, 400]", default=24)
    induced_velocity: str = field(default="implicit", metadata={"choices": ("implicit", "explicit")})
    warm_from_last: bool = False
    warm_from_last_max_shift_m: float = _spec(_nonnegative, ">= 0", default=5000.0)
    warm_from_last_max_wind_change_mps: float = _spec(_nonnegative, ">= 0", default=2.0)
    monotone_altitude: bool = True
    mu_strategy: str = field(default="monotone", metadata={"choices": ("monotone", "adaptive")})
    mu_init: float = _spec(lambda v: v > 0, "> 0", default=1.0e-4)
    altitude: str = field(default="fixed", metadata={"choices": ("fixed", "optimal")})
    min_cruise_altitude_m: float = _spec(default=304.8)
    max_cruise_altitude_m: float = _spec(default=914.4)
    altitude_tolerance_m: float = _spec(default=3.0)
    surfaces: bool = True
    surface_slope: float = _spec(lambda v: v >= MIN_SURFACE_SLOPE, f">= {MIN_SURFACE_SLOPE:g} (horizontal per vertical)",
                                  default=8.0)
    surface_extent_m: float = _spec(default=1219.2)
    fato_radius_m: float = _spec(_nonnegative, ">= 0", default=15.0)
    sector_half_width_rad: float = _spec(lambda v: MIN_SECTOR_HALF_WIDTH_RAD <= v <= MAX_SECTOR_HALF_WIDTH_RAD,
                                         "in [0.01745, 1.396] (1-80 deg)", default=0.5236)

    def validate(self, where: str) -> None:
        if self.hover_min_s > self.hover_max_s:
            raise ConfigError(f"{where}.hover_min_s: {self.hover_min_s} above hover_max_s {self.hover_max_s}")
        if self.min_cruise_altitude_m >= self.max_cruise_altitude_m:
            raise ConfigError(f"{where}.min_cruise_altitude_m: {self.min_cruise_altitude_m} must be below "
                              f"max_cruise_altitude_m {self.max_cruise_altitude_m}")


@dataclass(frozen=True)
class BatteryConfig:
    """Battery and reserve (battery.py). The paper gives no battery: every default is an assumption."""

    usable_capacity_kWh: float = _spec(default=150.0)
    initial_soc: float = _spec(lambda v: 0 < v <= 1, "in (0, 1]", default=1.0)
    reserve_policy: str = field(default="best_endurance_minutes",
                                metadata={"choices": ("best_endurance_minutes", "hover_minutes", "energy_fraction")})
    reserve_minutes: float = _spec(_nonnegative, ">= 0", default=20.0)
    reserve_fraction: float = _spec(lambda v: 0 <= v < 1, "in [0, 1)", default=0.2)


@dataclass(frozen=True)
class AirspaceConfig:
    """Keep-out zones (evtol_wind_planner.airspace): NLP margin and smoothing, which zones count, candidates."""

    margin_m: float = _spec(_nonnegative, ">= 0", default=100.0)
    smoothing_m: float = _spec(default=20.0)
    guess_clearance_m: float = _spec(default=250.0)
    max_detour_factor: float = _spec(lambda v: v > 1, "> 1", default=1.5)
    plausible_duration_factor: float = _spec(lambda v: v >= 1, ">= 1", default=1.5)
    max_candidates: int = _spec(lambda v: 1 <= v <= 16, "an integer in [1, 16]", default=4)
    candidate_window: float = _spec(_nonnegative, ">= 0", default=0.03)
    max_sided_zones: int = _spec(lambda v: 0 <= v <= 4, "an integer in [0, 4]", default=3)
    max_slots: int = _spec(lambda v: 1 <= v <= 256, "an integer in [1, 256]", default=64)
    resim_points_per_interval: int = _spec(lambda v: 1 <= v <= 64, "an integer in [1, 64]", default=8)
    max_tightenings: int = _spec(lambda v: 0 <= v <= 5, "an integer in [0, 5]", default=2)
    check_step_m: float = _spec(default=10.0)

    def validate(self, where: str) -> None:
        need = self.margin_m + self.smoothing_m * math.log(3.0)
        if self.guess_clearance_m <= need:
            raise ConfigError(f"{where}.guess_clearance_m: {self.guess_clearance_m} must exceed margin_m + "
                              f"smoothing_m ln 3 = {need:.1f} m (the initial guess must satisfy the zone rows)")


@dataclass(frozen=True)
class ArrivalConfig:
    """Required times of arrival (planner.py: the feasible window) and the arrival curve (arrival.py)."""

    time_weight: float = _spec(default=100.0)          # of t_f / t_ref in the objective of the fastest plan
    min_ground_speed_mps: float = _spec(default=2.0)   # the slowest airspeed still makes this into the strongest wind
    exact_within_s: float = _spec(default=1.0)         # an exact arrival time: within this either side
    curve_points: int = _spec(lambda v: 3 <= v <= 101, "an integer in [3, 101]", default=9)
    battery_bisections: int = _spec(lambda v: 1 <= v <= 20, "an integer in [1, 20]", default=6)


@dataclass(frozen=True)
class EnsembleConfig:
    """An ensemble forecast (odds.py, reflight.py): the field a plan is made in, the risk its battery verdict is
    taken on, and how its path is flown in every member. ``nominal``: mean | control | a member index (as a
    string, e.g. "3")."""

    nominal: str = "mean"
    risk: str = field(default="p95", metadata={"choices": ("mean", "p95", "worst")})
    plan: str = field(default="nominal", metadata={"choices": ("nominal", "robust")})
    track_subdivisions: int = _spec(lambda v: 1 <= v <= 64, "an integer in [1, 64]", default=4)
    time_tolerance_s: float = _spec(default=1e-3)
    max_power_excess: float = _spec(_nonnegative, ">= 0", default=0.01)

    def validate(self, where: str) -> None:
        self.nominal_choice(f"{where}.nominal" if where else "nominal")

    def nominal_choice(self, key: str = "ensemble.nominal") -> "str | int":
        """``"mean"``, ``"control"`` or a member index (int >= 0); raises ConfigError naming ``key``."""
        text = str(self.nominal).strip()
        if text in ("mean", "control"):
            return text
        if text.isdigit():
            return int(text)
        raise ConfigError(f"{key}: value {self.nominal!r} not allowed; must be 'mean', 'control' or a member "
                          f"index (an integer >= 0, e.g. '3')")

    def with_choices(self, **choices) -> "EnsembleConfig":
        """This section with ``nominal``, ``risk`` and ``plan`` replaced (None: kept), each validated (a
        ConfigError names the key and the value)."""
        given = {k: v for k, v in choices.items() if v is not None}
        unknown = sorted(set(given) - {"nominal", "risk", "plan"})
        if unknown:
            raise ConfigError(f"ensemble: unknown choice(s) {unknown}; allowed: nominal, risk, plan")
        if "nominal" in given:
            given["nominal"] = str(given["nominal"])
        fields = {f.name: f for f in dataclasses.fields(self)}
        for k in ("risk", "plan"):
            if k in given and given[k] not in fields[k].metadata["choices"]:
                raise ConfigError(f"ensemble.{k}: value {given[k]!r} not allowed; choose one of "
                                  f"{list(fields[k].metadata['choices'])}")
        out = dataclasses.replace(self, **given)
        out.validate("ensemble")
        return out


@dataclass(frozen=True)
class PlannerConfig:
    transcription: TranscriptionConfig = field(default_factory=TranscriptionConfig)
    limits: LimitsConfig = field(default_factory=LimitsConfig)
    ipopt: IpoptConfig = field(default_factory=IpoptConfig)
    checks: ChecksConfig = field(default_factory=ChecksConfig)
    model: ModelConfig = field(default_factory=ModelConfig)
    airspace: AirspaceConfig = field(default_factory=AirspaceConfig)
    wind_window: WindWindowConfig = field(default_factory=WindWindowConfig)
    full_mission: FullMissionConfig = field(default_factory=FullMissionConfig)
    battery: BatteryConfig = field(default_factory=BatteryConfig)
    arrival: ArrivalConfig = field(default_factory=ArrivalConfig)
    ensemble: EnsembleConfig = field(default_factory=EnsembleConfig)


_NESTED = {c.__name__: c for c in (TranscriptionConfig, LimitsConfig, IpoptConfig, ChecksConfig, ModelConfig,
                                   AirspaceConfig, WindWindowConfig, FullMissionConfig, BatteryConfig, ArrivalConfig,
                                   EnsembleConfig)}


@dataclass(frozen=True)
class Config:
    """Everything the core needs: the aircraft and the planner settings."""

    aircraft: AircraftConfig
    planner: PlannerConfig

    def with_planner(self, **sections) -> "Config":
        """A copy with planner sub-sections replaced, e.g. ``with_planner(transcription=...)``."""
        return dataclasses.replace(self, planner=dataclasses.replace(self.planner, **sections))


def config_dir() -> Path:
    """The installed ``config/`` folder.

    Order: ``$EVTOL_WIND_PLANNER_CONFIG_DIR``; the package data copy next to this module
    (``evtol_wind_planner/_config``, installed by setup.py); the source tree's ``config/``;
    ``share/evtol_wind_planner/config`` of a colcon install (via ament_index).
    """
    env = os.environ.get("EVTOL_WIND_PLANNER_CONFIG_DIR")
    candidates = [Path(env)] if env else []
    here = Path(__file__).resolve().parent
    candidates += [here / "_config", here.parent / "config"]
    try:  # a colcon install
        from ament_index_python.packages import get_package_share_directory

        candidates.append(Path(get_package_share_directory("evtol_wind_planner")) / "config")
    except Exception:  # noqa: BLE001 - not a colcon install, or ament_index absent
        pass
    for c in candidates:
        if (c / "aircraft.yaml").is_file():
            return c
    raise ConfigError(f"no config folder with aircraft.yaml found; looked in {[str(c) for c in candidates]}")


def _read_yaml(path: Path) -> Any:
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror})") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML ({str(exc).splitlines()[0]})") from None


def _load(cls, path: Path, empty_ok: bool):
    data = _read_yaml(path)
    if data is None and empty_ok:
        data = {}
    try:
        return _from_mapping(cls, data, "")
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None


def load_aircraft(path: str | os.PathLike | None = None) -> AircraftConfig:
    return _load(AircraftConfig, Path(path) if path else config_dir() / "aircraft.yaml", empty_ok=False)


def load_planner(path: str | os.PathLike | None = None) -> PlannerConfig:
    return _load(PlannerConfig, Path(path) if path else config_dir() / "planner.yaml", empty_ok=True)


def load_config(aircraft_path: str | os.PathLike | None = None,
                planner_path: str | os.PathLike | None = None) -> Config:
    """Load both files (defaults: the installed ``config/``)."""
    return Config(aircraft=load_aircraft(aircraft_path), planner=load_planner(planner_path))
