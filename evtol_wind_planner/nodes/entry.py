"""The console scripts (setup.py ``console_scripts``): each catches SIGINT and SIGTERM first
(:func:`.process.catch_signals`), then imports its node - about 1 s of rclpy, CasADi and numpy, during which
a signal must end the process cleanly too - and runs it. Only the standard library is imported before."""

from __future__ import annotations

from .process import catch_signals


def planner_node() -> int:
    catch_signals()
    from .planner_node import main
    return main()


def great_circle_node() -> int:
    catch_signals()
    from .great_circle_node import main
    return main()


def wind_field_node() -> int:
    catch_signals()
    from .wind_field_node import main
    return main()
