"""The probe client of the ROS interface (not a node of the system): start the three nodes as processes and
talk to them from an rclpy node in this process. Used by ``make demo`` (``nodes/demo.py``), the benchmark
(``nodes/bench.py``, ``benchmarks/bench_plan.py``) and the node and robustness tests.

Processes get their own ``ROS_DOMAIN_ID`` and ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``. The
:class:`Probe` is an rclpy node spinning on a background thread; it collects messages per topic and waits on
conditions (message counts, matched endpoints, futures), never on fixed sleeps. :func:`state_on_path` is
the aircraft that flies a published plan exactly (a replay for ``aircraft_state``).
"""

from __future__ import annotations

import math
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor

from evtol_wind_planner import geodesy
from evtol_wind_planner.config import config_dir
from evtol_wind_planner.mission import StartState

EXECUTABLES = ("wind_field_node", "planner_node", "great_circle_node")
NODE_NAMES = {"wind_field_node": "wind_field_source", "planner_node": "wind_optimal_planner",
              "great_circle_node": "great_circle_planner"}


def params_file() -> Path:
    return config_dir() / "planner_node.yaml"


def executable(name: str) -> str:
    """The console script next to this interpreter (the venv's bin/), else on PATH."""
    here = Path(sys.executable).parent / name
    if here.exists():
        return str(here)
    found = shutil.which(name)
    if found is None:
        raise FileNotFoundError(f"console script {name!r} not found next to {sys.executable} or on PATH; "
                                f"install the package (make install)")
    return found


def node_env(domain_id: int) -> dict:
    env = dict(os.environ)
    env.update(ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    env.pop("ROS_LOCALHOST_ONLY", None)
    return env


def start_nodes(domain_id: int, log_dir: Path, params: dict | None = None,
                names=EXECUTABLES) -> dict[str, subprocess.Popen]:
    """Start the console scripts with the params file (plus ``params[name]`` as ``-p k:=v`` overrides)."""
    log_dir = Path(log_dir)
    log_dir.mkdir(parents=True, exist_ok=True)
    procs = {}
    for name in names:
        cmd = [executable(name), "--ros-args", "--params-file", str(params_file())]
        for k, v in (params or {}).get(name, {}).items():
            cmd += ["-p", f"{k}:={v}"]
        log = open(log_dir / f"{name}.log", "wb")
        procs[name] = subprocess.Popen(cmd, env=node_env(domain_id), stdout=log, stderr=subprocess.STDOUT)
        log.close()
    return procs


def stop_nodes(procs: dict, sig=signal.SIGINT, timeout_s: float = 10.0) -> dict[str, int | None]:
    """Signal every running process, wait, kill stragglers; returns the exit codes (None: had to be killed)."""
    for p in procs.values():
        if p.poll() is None:
            p.send_signal(sig)
    codes = {}
    deadline = time.monotonic() + timeout_s
    for name, p in procs.items():
        try:
            codes[name] = p.wait(timeout=max(0.1, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
            codes[name] = None
    return codes


class Probe:
    """An rclpy node on its own context and domain, spinning in a background thread."""

    def __init__(self, domain_id: int, name: str = "probe"):
        os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node(name, context=self.context)
        # single-threaded: rclpy's MultiThreadedExecutor adds milliseconds to seconds of latency per message
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.cv = threading.Condition()
        self.msgs: dict[str, list] = defaultdict(list)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        try:
            self.executor.spin()
        except Exception:  # noqa: BLE001 - shutdown
            pass

    def subscribe(self, msg_type, topic: str, qos, key: str | None = None):
        key = key or topic

        def cb(msg):
            with self.cv:
                self.msgs[key].append(msg)
                self.cv.notify_all()
        return self.node.create_subscription(msg_type, topic, cb, qos)

    def wait(self, predicate, timeout_s: float = 60.0, what: str = "condition") -> None:
        """Wait until ``predicate()`` (evaluated under the lock, re-checked on every message) holds."""
        deadline = time.monotonic() + timeout_s
        with self.cv:
            while not predicate():
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"timed out after {timeout_s:g} s waiting for {what}")
                self.cv.wait(timeout=min(left, 0.5))  # also re-check endpoint counts that send no message

    def wait_matched(self, endpoint, n: int = 1, timeout_s: float = 60.0, what: str = ""):
        count = endpoint.get_subscription_count if hasattr(endpoint, "get_subscription_count") \
            else endpoint.get_publisher_count
        self.wait(lambda: count() >= n, timeout_s, what or f"{n} matched endpoint(s) on {endpoint.topic_name}")

    def call(self, srv_type, name: str, request, timeout_s: float = 120.0):
        """Call a service and wait for the answer (the future completes on the probe's executor)."""
        client = self.node.create_client(srv_type, name)
        try:
            if not client.wait_for_service(timeout_sec=min(timeout_s, 60.0)):
                raise TimeoutError(f"service {name} not available")
            return self.result(client.call_async(request), timeout_s, f"the answer of {name}")
        finally:
            self.node.destroy_client(client)

    def result(self, future, timeout_s: float, what: str):
        done = threading.Event()
        future.add_done_callback(lambda f: done.set())
        if not done.wait(timeout_s):
            raise TimeoutError(f"timed out after {timeout_s:g} s waiting for {what}")
        return future.result()

    def close(self):
        rclpy.try_shutdown(context=self.context)   # wakes the spinning thread, which then returns
        self._thread.join(timeout=5.0)
        self.executor.shutdown(timeout_sec=2.0)
        self.node.destroy_node()


def state_on_path(path: dict, t_s: float) -> StartState:
    """Where an aircraft flying a published plan exactly is at ``t_s`` (UNIX s, clamped to the plan): ``path``
    as :func:`msg_adapters.path.geodetic_path_arrays` gives it; position and heading interpolated linearly in
    time, the ground velocity the segment's (its displacement over its duration), the altitude the path's."""
    t, lat, lon = path["t_s"], np.radians(path["lat_deg"]), np.radians(path["lon_deg"])
    t_s = float(np.clip(t_s, t[0], t[-1]))
    k = int(np.clip(np.searchsorted(t, t_s, side="right") - 1, 0, t.size - 2))
    at = lambda x: float(np.interp(t_s, t, x))  # noqa: E731
    r = geodesy.EARTH_RADIUS_M + at(path["alt_m"])
    dt = t[k + 1] - t[k]
    north = (lat[k + 1] - lat[k]) * r / dt
    east = float(geodesy.wrap_pi(lon[k + 1] - lon[k])) * math.cos(0.5 * (lat[k] + lat[k + 1])) * r / dt
    return StartState(at(lat), at(lon), at(path["alt_m"]), t_s, heading_rad=at(np.unwrap(path["heading_rad"])),
                      ground_velocity_mps=(float(north), float(east)))
