"""Warnings about bad input, at most one line per kind per period, each saying how many it held back.

rclpy's `throttle_duration_sec` decides in rcutils whether to print, after building the
call: a suppressed warning still costs about 0.2-0.45 ms, against some 17 µs for the check
that found the bad message. Under a flood of bad input the node would spend its time not
logging. Here a suppressed line costs one clock read and a dict update, and the line that
does go out carries the count, so nothing is hidden. Lines are cut to `MAX_LINE` characters.
"""

from __future__ import annotations

import time
from typing import Any

MAX_LINE = 1_000  # characters of one log line; the rest is replaced by a note of its length


def clipped(text: str, limit: int = MAX_LINE) -> str:
    """text, or its first `limit` characters and how many were left out."""
    if len(text) <= limit:
        return text
    return f'{text[:limit]}... ({len(text) - limit:,} more characters)'


class ThrottledWarnings:
    """At most one warning per kind every `period` s of wall time, through an rclpy logger."""

    def __init__(self, logger: Any, period: float = 1.0) -> None:
        self._logger = logger
        self._period = period
        self._last: dict[str, float] = {}  # kind -> wall time of its last line
        self._held: dict[str, int] = {}  # kind -> warnings not printed since that line

    def warning(self, kind: str, text: str) -> bool:
        """Print text now unless a line of this kind went out less than a period ago; whether it did."""
        now = time.monotonic()
        last = self._last.get(kind)
        if last is not None and now - last < self._period:
            self._held[kind] = self._held.get(kind, 0) + 1
            return False
        held = self._held.pop(kind, 0)
        self._last[kind] = now
        note = f' (and {held} more since the last such line)' if held else ''
        self._logger.warning(clipped(text) + note)
        return True
