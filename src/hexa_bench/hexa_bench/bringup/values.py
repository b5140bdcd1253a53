"""The typed values of the suite's YAML files (scenarios and their `wind:`), checked with one message shape.

`fail(message)` builds the error the caller raises (it adds the file and line).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any


def number(value: Any, name: str, fail: Callable[[str], Exception], bound: float = math.inf,
           unit: str = '') -> float:
    """A finite number within ±bound."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise fail(f'{name} must be a finite number, got {value!r}')
    if abs(value) > bound:
        raise fail(f'{name} must be within ±{bound:g}{unit}, got {value!r}')
    return float(value)


def vector(value: Any, name: str, fail: Callable[[str], Exception], bound: float = math.inf,
           unit: str = '') -> tuple[float, float, float]:
    """Three finite numbers, each within ±bound."""
    if not isinstance(value, list) or len(value) != 3:
        raise fail(f'{name} must be a list of three numbers, got {value!r}')
    return tuple(number(v, name, fail, bound, unit) for v in value)  # type: ignore[return-value]
