"""Field metadata that lets a frozen parameter dataclass describe itself to ROS.

A node declares one ROS parameter per field, with the description, range and read-only flag
given here, so the dataclass stays the single place where a parameter is defined. This
module holds no rclpy; `hexa_dynamics.ros_parameters` turns the metadata into descriptors.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import Field, field, fields
from typing import Any


def described(
    default: Any = None,
    description: str = '',
    *,
    minimum: float | None = None,
    maximum: float | None = None,
    read_only: bool = False,
    choices: tuple[str, ...] = (),
    factory: Callable[[], Any] | None = None,
) -> Any:
    """A dataclass field carrying its ROS parameter description, range and choices."""
    metadata = {
        'description': description,
        'minimum': minimum,
        'maximum': maximum,
        'read_only': read_only,
        'choices': choices,
    }
    if factory is not None:
        return field(default_factory=factory, metadata=metadata)
    return field(default=default, metadata=metadata)


def parameter_fields(cls: type) -> tuple[Field, ...]:
    """The fields of a parameter dataclass that are declared as ROS parameters."""
    return tuple(f for f in fields(cls) if 'description' in f.metadata)
