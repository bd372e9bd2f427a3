"""builtin_interfaces/Time <-> seconds and request ids (``"<sec>.<nanosec, 9 digits>"``)."""

from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Time

from .errors import AdapterError


def time_to_s(stamp: Time) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def s_to_time(t_s: float) -> Time:
    """Seconds (epoch) to a Time message; raises AdapterError for values a Time cannot hold."""
    if not math.isfinite(t_s) or t_s < 0 or t_s >= 2 ** 31:
        raise AdapterError(f"stamp: {t_s!r} s cannot be a builtin_interfaces/Time (0 <= t < 2^31 s)")
    sec = math.floor(t_s)
    nanosec = int(round((t_s - sec) * 1e9))
    if nanosec >= 1_000_000_000:
        sec, nanosec = sec + 1, nanosec - 1_000_000_000
    return Time(sec=int(sec), nanosec=nanosec)


def seconds_to_stamps(t_s) -> tuple[np.ndarray, np.ndarray]:
    """(sec, nanosec) arrays of epoch seconds: :func:`s_to_time` for many at once, rounding as it rounds
    and refusing (with its AdapterError, naming the first bad value) what it refuses."""
    t = np.asarray(t_s, float)
    bad = ~np.isfinite(t) | (t < 0) | (t >= 2 ** 31)
    if bad.any():
        s_to_time(float(t[bad][0]))
    sec = np.floor(t)
    nsec = np.round((t - sec) * 1e9).astype(np.int64)
    carry = nsec >= 1_000_000_000
    return (sec + carry).astype(np.int64), np.where(carry, nsec - 1_000_000_000, nsec)


def request_id(stamp: Time) -> str:
    """The request id a report carries for a header stamp: ``"<sec>.<nanosec zero-padded to 9 digits>"``."""
    return f"{stamp.sec}.{stamp.nanosec:09d}"


def stamp_from_request_id(rid: str) -> Time:
    try:
        sec, nsec = rid.split(".")
        return Time(sec=int(sec), nanosec=int(nsec))
    except (ValueError, AttributeError):
        raise AdapterError(f"request_id: {rid!r} is not '<sec>.<nanosec>'") from None
