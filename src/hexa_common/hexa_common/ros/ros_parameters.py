"""ROS parameters declared from frozen parameter dataclasses, validated on every change.

Each field of each dataclass becomes one parameter, with a `ParameterDescriptor` built from
the field's metadata (description, range, choices, read-only). A change is checked by
building the dataclasses anew with it: `__post_init__` is the one validator, at start-up
and at run time, and a refused change leaves the old values in force.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from dataclasses import Field
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

from hexa_common.core.parameter_spec import parameter_fields
from hexa_common.ros.params_files import undeclared_overrides
from hexa_common.ros.rclpy_private import parameter_overrides

_TYPES = {
    bool: Parameter.Type.BOOL, int: Parameter.Type.INTEGER, float: Parameter.Type.DOUBLE, str: Parameter.Type.STRING,
}


class ParameterError(ValueError):
    """A parameter value the node cannot start with; the message names the parameter, `name` too if one."""

    def __init__(self, message: str, name: str = '') -> None:
        super().__init__(message)
        self.name = name


class UnknownParametersError(ParameterError):
    """Overrides (--params-file, -p) that no node of the suite declares, or that the one node they are
    addressed to does not; `problems` has one line each."""

    def __init__(self, problems: list[str]) -> None:
        super().__init__('; '.join(problems))
        self.problems = problems


class DataclassParameters:
    """The ROS parameters of a node, mirrored by instances of parameter dataclasses."""

    def __init__(
        self,
        node: Node,
        classes: Sequence[type],
        on_change: Callable[[tuple[Any, ...]], None] | None = None,
        check: Callable[[tuple[Any, ...]], None] | None = None,
    ) -> None:
        """`check(values)` may refuse a combination the dataclasses accept one by one (ValueError)."""
        # Before anything is declared or started: a typo in a parameter file ends the node here.
        # rclpy has no public view of the overrides it holds for a node (rclpy_private); none on stock rclpy.
        overrides = parameter_overrides(node)
        strangers = undeclared_overrides(overrides, sys.argv) if overrides is not None else []
        if strangers:
            raise UnknownParametersError(strangers)
        self._node = node
        self._classes = tuple(classes)
        self._on_change = on_change
        self._check_values = check
        self._fields: dict[str, tuple[type, Field]] = {}
        for cls in self._classes:
            instance = cls()
            for f in parameter_fields(cls):
                if f.name in self._fields:
                    raise RuntimeError(f'parameter {f.name!r} is defined twice')
                self._fields[f.name] = (cls, f)
                self._declare(f, getattr(instance, f.name))
        self.values = self._build({name: self._read(name) for name in self._fields})
        node.add_on_set_parameters_callback(self._check)
        node.add_post_set_parameters_callback(self._apply)

    def _declare(self, f: Field, default: Any) -> None:
        meta = f.metadata
        kind = _parameter_type(default, str(f.type))
        # Every parameter is statically typed, an empty list too: its element type comes from the field's
        # annotation, so `ros2 param describe` says 'boolean array' (not rclpy's guess for [], 'byte array')
        # and a set of the wrong type is refused by rclpy and changes nothing.
        descriptor = ParameterDescriptor(
            name=f.name, type=kind.value, description=meta['description'], read_only=meta['read_only'])
        if meta['choices']:
            descriptor.additional_constraints = 'one of: ' + ', '.join(meta['choices'])
        if isinstance(default, float) and (meta['minimum'] is not None or meta['maximum'] is not None):
            descriptor.floating_point_range = [FloatingPointRange(
                from_value=meta['minimum'] if meta['minimum'] is not None else -sys.float_info.max,
                to_value=meta['maximum'] if meta['maximum'] is not None else sys.float_info.max,
                step=0.0,
            )]
        elif type(default) is int and meta['minimum'] is not None and meta['maximum'] is not None:
            descriptor.integer_range = [IntegerRange(from_value=int(meta['minimum']), to_value=int(meta['maximum']),
                                                     step=1)]
        try:
            if default == ():
                # rclpy cannot declare a typed empty list (it infers 'byte array' from []), and rcl reads an
                # empty list in a parameters file or `-p name:=[]` (what `ros2 param dump` writes) as no value:
                # declare the type, give an empty one the typed empty list, and only then make it read-only.
                writable = ParameterDescriptor()
                writable.name, writable.type, writable.description = f.name, kind.value, descriptor.description
                declared = self._node.declare_parameter(f.name, kind, writable)
                if declared.type_ == Parameter.Type.NOT_SET:
                    self._node.set_parameters([Parameter(f.name, kind, [])])
                if descriptor.read_only:
                    self._node.set_descriptor(f.name, descriptor)
            else:
                self._node.declare_parameter(f.name, _ros_value(default), descriptor)
        except Exception as error:  # rclpy raises several unrelated types for a bad override
            raise ParameterError(f'parameter {f.name!r}: {error}', f.name) from None

    def _read(self, name: str) -> Any:
        return _python_value(self._node.get_parameter(name).value)

    def _build(self, values: dict[str, Any]) -> tuple[Any, ...]:
        built = []
        for cls in self._classes:
            kwargs = {name: values[name] for name, (owner, _) in self._fields.items() if owner is cls}
            try:
                built.append(cls(**kwargs))
            except (TypeError, ValueError) as error:
                raise ParameterError(str(error), getattr(error, 'field', '')) from None
        if self._check_values is not None:
            try:
                self._check_values(tuple(built))
            except ValueError as error:
                raise ParameterError(str(error)) from None
        return tuple(built)

    def _check(self, changes: list[Parameter]) -> SetParametersResult:
        values = {name: self._read(name) for name in self._fields}
        for change in changes:
            if change.name in self._fields:
                values[change.name] = _python_value(change.value)
        try:
            self._pending = self._build(values)
        except ParameterError as error:
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    def _apply(self, changes: list[Parameter]) -> None:
        if not any(change.name in self._fields for change in changes):
            return
        self.values = self._pending
        if self._on_change is not None:
            self._on_change(self.values)


def _parameter_type(default: Any, annotation: str) -> Parameter.Type:
    """The ROS type of a field; an empty tuple default takes its element type from the annotation."""
    if isinstance(default, tuple):
        named = next((t for t in (str, bool, int, float) if f'[{t.__name__},' in annotation), float)
        element = type(default[0]) if default else named
        return {float: Parameter.Type.DOUBLE_ARRAY, int: Parameter.Type.INTEGER_ARRAY,
                bool: Parameter.Type.BOOL_ARRAY, str: Parameter.Type.STRING_ARRAY}[element]
    return _TYPES[type(default)]


def _ros_value(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def _python_value(value: Any) -> Any:
    if isinstance(value, (list, tuple)) or type(value).__name__ == 'array':
        return tuple(value)
    return value
