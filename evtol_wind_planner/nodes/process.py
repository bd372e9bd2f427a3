"""The process around a node, shared by the console scripts: init, build, spin, clean exit.

Every failure to start is one line on stderr (no traceback) and a non-zero exit code; SIGINT/SIGTERM
(rclpy's handlers shut the context down; ``spin()`` then returns or raises ExternalShutdownException)
end in a clean exit 0.
"""

from __future__ import annotations

import sys
from typing import Callable

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor


class StartupError(Exception):
    """A node could not start; ``code`` is the exit code, the message the one line to print."""

    def __init__(self, message: str, code: int):
        super().__init__(message)
        self.code = code


def _first_line(e: BaseException) -> str:
    text = str(e).strip()
    return text.splitlines()[0] if text else ""


def run_node(name: str, build: Callable[[], object], on_exit: Callable[[object], None] | None = None,
             args=None) -> int:
    """Run ``build()``'s node until shutdown; ``build`` may raise StartupError (or anything: exit 2)."""
    try:
        rclpy.init(args=args)
    except Exception as e:  # noqa: BLE001 - e.g. an unreadable or malformed --params-file
        print(f"{name}: cannot start: {type(e).__name__}: {_first_line(e)}", file=sys.stderr)
        return 2
    node = None
    try:
        try:
            node = build()
        except StartupError as e:
            print(f"{name}: {e}", file=sys.stderr)
            return e.code
        except Exception as e:  # noqa: BLE001 - a bad parameter value or type, a malformed field
            print(f"{name}: {e}", file=sys.stderr)
            return 2
        # single-threaded: rclpy's MultiThreadedExecutor added 2-250 ms per message here (README, nodes)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:  # noqa: BLE001
        if rclpy.ok():
            raise
        # a signal shut the context down while the executor was building its wait set: a clean exit too
    finally:
        if node is not None:
            if on_exit is not None:
                on_exit(node)
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
