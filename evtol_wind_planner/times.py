"""Time at the edges: UNIX seconds inside, ISO 8601 UTC in messages and on the command line.

Imports nothing of the package.
"""

from __future__ import annotations

import datetime as _dt

__all__ = ["iso_utc", "parse_iso_s"]


def iso_utc(epoch_s: float) -> str:
    """ISO 8601 UTC ('2019-01-24T15:00:00Z') of a UNIX time."""
    t = _dt.datetime.fromtimestamp(float(epoch_s), tz=_dt.timezone.utc)
    return t.strftime("%Y-%m-%dT%H:%M:%SZ") if t.microsecond == 0 else t.isoformat().replace("+00:00", "Z")


def parse_iso_s(text: str, what: str = "time") -> float:
    """UNIX seconds of an ISO 8601 time (naive times are UTC); a ValueError naming ``what`` and the text."""
    try:
        t = _dt.datetime.fromisoformat(text.strip().replace("Z", "+00:00"))
    except ValueError:
        raise ValueError(f"{what}: {text!r} is not an ISO 8601 time (e.g. 2019-01-24T15:00Z)") from None
    if t.tzinfo is None:
        t = t.replace(tzinfo=_dt.timezone.utc)
    return t.timestamp()
