"""Every way a solve can fail ends in its own status, and none of them is a valid plan."""

import dataclasses


from evtol_wind_planner.mission import Mission
from evtol_wind_planner.paper import routes
from evtol_wind_planner.planner import Planner
from evtol_wind_planner.result import STATUS_CODES
from evtol_wind_planner.wind import paper_wind

NY_HEAD = {r.scenario: r for r in routes("ny")}["headwind"]
M = Mission.from_degrees(NY_HEAD.origin_deg, NY_HEAD.destination_deg)


def test_max_iterations(config):
    p = Planner(config.with_planner(ipopt=dataclasses.replace(config.planner.ipopt, max_iter=1)))
    r = p.plan(M, paper_wind("ny"))
    assert r.status == "MAX_ITERATIONS" and not r.ok
    assert "Maximum_Iterations_Exceeded" in r.message


def test_wall_time_limit_is_a_timeout(config):
    r = Planner(config).plan(M, paper_wind("ny"), max_wall_time_s=1e-6)
    assert r.status == "TIMEOUT" and not r.ok


def test_power_limit_below_cruise_power_is_infeasible(config):
    weak = dataclasses.replace(config.aircraft, max_power_W=100e3)  # cruise needs 157 kW
    cfg = dataclasses.replace(config, aircraft=weak)
    r = Planner(cfg).plan(M, paper_wind("ny"))
    assert r.status == "INFEASIBLE" and not r.ok


def test_resimulation_miss_rejects_the_plan(config):
    checks = dataclasses.replace(config.planner.checks, max_resim_miss_fraction=1e-12)
    r = Planner(config.with_planner(checks=checks)).plan(M, paper_wind("ny"))
    assert r.status == "RESIM_MISS" and not r.ok
    assert "re-simulation misses the destination" in r.message


def test_every_status_is_documented():
    assert set(STATUS_CODES) >= {"OK", "OK_RETRIED", "INFEASIBLE", "MAX_ITERATIONS", "TIMEOUT", "SOLVER_ERROR",
                                 "RESIM_MISS", "INVALID_MISSION", "WIND_INFEASIBLE", "WIND_COVERAGE"}
    assert all(isinstance(v, str) and len(v) > 10 for v in STATUS_CODES.values())


def test_resimulated_energy_mismatch_rejects_the_plan(config):
    checks = dataclasses.replace(config.planner.checks, max_resim_energy_rel=1e-15)
    r = Planner(config.with_planner(checks=checks)).plan(M, paper_wind("ny"))
    assert r.status == "RESIM_MISS" and not r.ok
    assert "re-simulation energy differs" in r.message
