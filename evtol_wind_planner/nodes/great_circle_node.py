"""``great_circle_node``: the planner server in ``great_circle`` mode, node name ``great_circle_planner``."""

import sys

from .planner_node import main as _main


def main(args=None) -> int:
    return _main(args, node_name="great_circle_planner", mode="great_circle")


if __name__ == "__main__":
    sys.exit(main())
