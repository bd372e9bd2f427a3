"""The process around a node, shared by the console scripts: signals, init, build, spin, clean exit.

Every failure to start is one line on stderr (no traceback) and a non-zero exit code. SIGINT and SIGTERM end
the process with exit code 0 at any moment of its life from the first line of its console script
(:mod:`.entry`): during the imports (at once: there is nothing to clean up yet), ``rclpy.init``, the node's
construction and warm-up, the spin and the clean-up. A second signal while the first is being served ends
the process at once with 128 + its number (the clean-up was cut short).

Signals are ours, not rclpy's (``rclpy.init(signal_handler_options=NO)``), for two measured reasons:

* rclpy installs its handlers in ``rclpy.init``, after about 1 s of imports (rclpy, CasADi, numpy). Before
  that, SIGTERM kills the process (exit -15) and SIGINT raises KeyboardInterrupt inside whatever import
  runs: a traceback and exit -2, or - when importlib's own clean-up swallows it ("Exception ignored in
  _get_module_lock") - a node that starts anyway and never hears the signal again;
* rclpy 7.1's signal thread wakes the executors BEFORE it shuts the contexts down
  (``signal_handler.cpp``: ``trigger_guard_conditions(); shutdown_contexts();``). An executor that wakes in
  between finds its context still valid and waits again, for ever: 2 of 40 SIGTERMs to an idle
  ``wind_field_node`` here. SIGINT hides the race behind the KeyboardInterrupt that Python raises as well -
  unless the process inherited SIGINT ignored (a background job of a non-interactive shell), where
  SIGINT hangs it just the same (2 of 40): the flake of ``test_signals_shut_every_node_down_cleanly``.

:func:`catch_signals` (the first call of every console script) installs Python handlers for both signals
and a wakeup fd; a daemon thread blocked on that fd wakes at once, whatever the main thread is doing (an
import, ``rcl_init``, ``rcl_wait``, a warm-up solve), and runs the stop actions registered with
:func:`on_stop`. The one that ends the spin is ``rclpy.try_shutdown()``: it invalidates the context FIRST
and then wakes the executors (``Context.on_shutdown`` -> ``Executor.wake``), the order in which no wake-up
is lost. :func:`run_node` checks :func:`stop_requested` after every start-up step.

This module imports only the standard library at module level: the console scripts import it before
anything heavy.
"""

from __future__ import annotations

import os
import signal
import sys
import threading

TYPE_CHECKING = False   # not typing's: importing typing costs ~15 ms before the handlers are in
if TYPE_CHECKING:
    from collections.abc import Callable

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StartupError(Exception):
    """A node could not start; ``code`` is the exit code, the message the one line to print."""

    def __init__(self, message: str, code: int):
        super().__init__(message)
        self.code = code


class _StopRequest:
    """The process's one stop request: set by the first SIGINT/SIGTERM; its actions run once, on the watcher
    thread (or at registration, when the request came first)."""

    def __init__(self):
        self._lock = threading.Lock()
        self._event = threading.Event()
        self._actions: list[Callable[[], None]] = []
        self.signum = 0
        self._installed = False
        self._nothing_to_clean = True   # until run_node starts ROS: a stop request exits at once, with 0

    def install(self) -> None:
        if self._installed:
            return
        read_fd, write_fd = os.pipe()
        os.set_blocking(write_fd, False)            # the C-level handler must never block
        # the fd and its reader first: a signal that finds the handler installed always reaches the watcher
        signal.set_wakeup_fd(write_fd, warn_on_full_buffer=False)
        threading.Thread(target=self._watch, args=(read_fd,), name="stop-signals", daemon=True).start()
        for s in STOP_SIGNALS:
            signal.signal(s, self._on_signal)       # also when inherited ignored: the nodes obey stop signals
        self._installed = True

    @staticmethod
    def _on_signal(signum, frame) -> None:
        """The Python-level handler (main thread, between bytecodes): nothing to do, the watcher acts. It
        must not raise: a KeyboardInterrupt in the middle of an import or a clean-up is what we avoid."""

    def _watch(self, read_fd: int) -> None:
        while True:
            try:
                data = os.read(read_fd, 64)
            except InterruptedError:
                continue
            for signum in data:
                self.request(signum)

    def request(self, signum: int) -> None:
        with self._lock:
            if self._event.is_set():
                if signum in STOP_SIGNALS:
                    _exit_now(128 + signum)         # asked twice: the clean-up is cut short
                return
            self.signum = signum
            self._event.set()
            if self._nothing_to_clean:   # still importing: no need to wait ~1 s for the imports to finish
                _exit_now(0)
            actions, self._actions = self._actions, []
        for action in actions:
            _run_action(action)

    def add(self, action: Callable[[], None]) -> None:
        with self._lock:
            if not self._event.is_set():
                self._actions.append(action)
                return
        _run_action(action)

    def is_set(self) -> bool:
        return self._event.is_set()

    def starting_ros(self) -> bool:
        """From now on a stop request runs the actions and lets run_node clean up; False if one came first."""
        with self._lock:
            self._nothing_to_clean = False
            return not self._event.is_set()


def _exit_now(code: int) -> None:
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except Exception:  # noqa: BLE001 - closed, or no stream at all
            pass
    os._exit(code)


def _run_action(action: Callable[[], None]) -> None:
    try:
        action()
    except Exception:  # noqa: BLE001 - e.g. a node already destroyed: the other actions must still run
        pass


_STOP = _StopRequest()


def catch_signals() -> None:
    """SIGINT and SIGTERM request a stop from now on (module docstring). Main thread only; idempotent."""
    _STOP.install()


def on_stop(action: Callable[[], None]) -> None:
    """Run ``action()`` once when a stop is requested (at once if it already was): on the watcher thread,
    concurrently with the main thread, so it must be thread-safe (``rclpy.try_shutdown``,
    ``PlanService.stop``). Exceptions are ignored."""
    _STOP.add(action)


def stop_requested() -> bool:
    """A SIGINT or SIGTERM has arrived."""
    return _STOP.is_set()


def _first_line(e: BaseException) -> str:
    text = str(e).strip()
    return text.splitlines()[0] if text else ""


def run_node(name: str, build: Callable[[], object], on_exit: Callable[[object], None] | None = None,
             args=None) -> int:
    """Run ``build()``'s node until shutdown; ``build`` may raise StartupError (or anything: exit 2). A stop
    request ends it with 0 at any point (module docstring); whatever failed because of it is not reported."""
    catch_signals()   # for callers other than the console scripts (python -m ...); a no-op otherwise
    import rclpy
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    if not _STOP.starting_ros():
        return 0
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as e:  # noqa: BLE001 - e.g. an unreadable or malformed --params-file
        if stop_requested():
            return 0
        print(f"{name}: cannot start: {type(e).__name__}: {_first_line(e)}", file=sys.stderr)
        return 2
    on_stop(lambda: rclpy.try_shutdown())   # invalidates the context, then wakes its executors
    node = None
    try:
        try:
            node = build()
        except StartupError as e:
            if stop_requested():
                return 0
            print(f"{name}: {e}", file=sys.stderr)
            return e.code
        except Exception as e:  # noqa: BLE001 - a bad parameter value or type, a malformed field
            if stop_requested():
                return 0   # e.g. a transition that could not publish on the context the signal shut down
            print(f"{name}: {e}", file=sys.stderr)
            return 2
        if stop_requested():
            return 0
        # single-threaded: rclpy's MultiThreadedExecutor added 2-250 ms per message here (README, nodes)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:  # noqa: BLE001
        if rclpy.ok() and not stop_requested():
            raise
        # the context was shut down while the executor was building its wait set: a clean exit too
    finally:
        if node is not None:
            if on_exit is not None:
                on_exit(node)
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
