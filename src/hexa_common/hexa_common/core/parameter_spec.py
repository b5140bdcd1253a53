"""Field metadata that lets a frozen parameter dataclass describe and check itself.

Each field's description, range, choices and read-only flag are written once, here in
`described(...)`. `check_described` enforces them in the dataclass's `__post_init__`, and
`hexa_common.ros.ros_parameters` turns the same metadata into the node's descriptors, so a
value the dataclass accepts is one the node accepts. No rclpy here.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import Field, field, fields
from typing import Any


class FieldRangeError(ValueError):
    """A described field's value outside its range or choices; `field` names it."""

    def __init__(self, field_name: str, message: str) -> None:
        super().__init__(message)
        self.field = field_name


def described(
    default: Any = None,
    description: str = '',
    *,
    minimum: float | None = None,
    maximum: float | None = None,
    positive: bool = False,
    read_only: bool = False,
    choices: tuple[str, ...] = (),
    factory: Callable[[], Any] | None = None,
) -> Any:
    """A dataclass field carrying its ROS parameter description, range and choices.

    `minimum` and `maximum` are inclusive; `positive` also refuses the minimum itself (which
    a ROS range cannot say, so the node's descriptor shows the minimum and the check refuses it).
    """
    if positive and minimum is None:
        minimum = 0.0
    metadata = {
        'description': description,
        'minimum': minimum,
        'maximum': maximum,
        'positive': positive,
        'read_only': read_only,
        'choices': choices,
    }
    if factory is not None:
        return field(default_factory=factory, metadata=metadata)
    return field(default=default, metadata=metadata)


def parameter_fields(cls: type) -> tuple[Field, ...]:
    """The fields of a parameter dataclass that are declared as ROS parameters."""
    return tuple(f for f in fields(cls) if 'description' in f.metadata)


def check_described(instance: Any) -> None:
    """Enforce every described field's range and choices; numbers become floats. Call in __post_init__.

    Raises FieldRangeError (a ValueError) naming the field. A field with a range must be a finite number.
    """
    for f in parameter_fields(type(instance)):
        meta, value = f.metadata, getattr(instance, f.name)
        if meta['choices'] and value not in meta['choices']:
            raise FieldRangeError(f.name, f'{f.name} must be one of {list(meta["choices"])}, got {value!r}')
        low, high = meta['minimum'], meta['maximum']
        if low is None and high is None:
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise FieldRangeError(f.name, f'{f.name} must be a finite number, got {value!r}')
        too_low = low is not None and (value <= low if meta['positive'] else value < low)
        if too_low or (high is not None and value > high):
            raise FieldRangeError(f.name, f'{f.name} must be in {range_text(meta)}, got {value!r}')
        if isinstance(f.default, float) or f.type in ('float', float):
            object.__setattr__(instance, f.name, float(value))
        elif f.type in ('int', int) and value != int(value):
            raise FieldRangeError(f.name, f'{f.name} must be a whole number, got {value!r}')
        elif f.type in ('int', int):
            object.__setattr__(instance, f.name, int(value))


def range_text(meta: dict[str, Any]) -> str:
    """A field's range as an interval: '[0, 10]', '(0, ]' for positive, '[1, ]' with no maximum."""
    low = '' if meta['minimum'] is None else f'{meta["minimum"]:g}'
    high = '' if meta['maximum'] is None else f'{meta["maximum"]:g}'
    return f'{"(" if meta["positive"] else "["}{low}, {high}]'
