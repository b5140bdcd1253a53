"""Parameter overrides that no node of the suite declares, named by file, line and key.

rclpy keeps a `--params-file` or `-p` value for a parameter the node never declares and
says nothing, so a typo (`masss: 2.0`) would fly the default mass. A node therefore checks,
before it declares anything (`ros_parameters.DataclassParameters`), every override rclpy
matched to it: one that some node of the suite declares is fine, its own or another's (one
vehicle file serves the world and the controllers, and `/**:` sections reach every node);
anything else is an error.

A section addressed to one node by its full name (no wildcard: `/hexa1/hexa_dynamics:`, as
the suite writes one per node) is stricter: every name in it must be one that node declares
(`addressed_but_undeclared`, checked once the node is built), so a controller gain put in
the world's section is refused, not silently kept.

Which parameters the suite's nodes declare comes from the ament resource index: each package
registers the names its nodes declare (one a line) under `RESOURCE_TYPE`. Names are data, not
code: this package, below the others, knows the controller's and the bench's names without
importing anything of theirs (test/test_architecture.py checks each list against the
dataclasses its package's nodes declare).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

import yaml
from ament_index_python.resources import get_resource, get_resources

RESOURCE_TYPE = 'hexa_parameter_names'
# Declared by rclpy itself on every node, or handled by it (QoS overrides, REP 2011-style).
ROS_PARAMETERS = frozenset({'use_sim_time', 'start_type_description_service'})
ROS_PREFIXES = ('qos_overrides.',)


@functools.cache
def suite_parameter_names() -> frozenset[str]:
    """Every parameter name some node of the suite declares, from the packages' registrations."""
    names: set[str] = set(ROS_PARAMETERS)
    for package in sorted(get_resources(RESOURCE_TYPE)):
        content, _ = get_resource(RESOURCE_TYPE, package)
        names.update(registered_names(content))
    return frozenset(names)


def registered_names(content: str) -> list[str]:
    """The name lines of a registration, comments and blank lines left out."""
    return [line.strip() for line in content.splitlines() if line.strip() and not line.lstrip().startswith('#')]


def params_file_paths(args: Sequence[str]) -> list[Path]:
    """The files given with --params-file in the ROS arguments."""
    return [Path(args[k + 1]) for k, arg in enumerate(args[:-1]) if arg == '--params-file']


def where_set(key: str, files: Iterable[Path]) -> str | None:
    """'FILE line N' for the first place key is set in a ros__parameters block of files, or None."""
    for path in files:
        for _, name, line in _parameter_lines(path):
            if name == key:
                return f'{path} line {line}'
    return None


def addressed_but_undeclared(node_name: str, declared: Callable[[str], bool], files: Iterable[Path]) -> list[str]:
    """One message per name set in a section addressed to node_name alone (its full name, no wildcard)
    that `declared(name)` says the node does not declare; ROS's own QoS overrides are left to rclpy."""
    problems = []
    for path in files:
        for section, name, line in _parameter_lines(path):
            if ('/' + section.lstrip('/') == node_name and not name.startswith(ROS_PREFIXES)
                    and not declared(name)):
                problems.append(f'{path} line {line}: parameter {name!r} is set for {node_name}, '
                                'which does not declare it')
    return problems


def undeclared_overrides(overrides: Iterable[str], args: Sequence[str]) -> list[str]:
    """One message per override that no node of the suite declares (args: the command line, for the files)."""
    strangers = sorted(name for name in overrides if not name.startswith(ROS_PREFIXES))
    if not strangers:
        return []
    known, files = suite_parameter_names(), params_file_paths(args)
    return [f'{where_set(name, files) or "a -p argument"}: unknown parameter {name!r}: no node of the suite declares it'
            for name in strangers if name not in known]


def _parameter_lines(path: Path) -> list[tuple[str, str, int]]:
    """(section, parameter name, 1-based line) of every ros__parameters entry of a params file, the section
    being the node name it is under ('/**', '/hexa1/hexa_dynamics'); [] if unreadable."""
    try:
        root = yaml.compose(path.read_text())
    except (OSError, yaml.YAMLError):
        return []  # rcl has refused such a file already, with its own line
    found: list[tuple[str, str, int]] = []

    def walk(node: yaml.Node, section: str, inside: bool, prefix: str) -> None:
        if not isinstance(node, yaml.MappingNode):
            return
        for key, value in node.value:
            name = str(key.value)
            if inside:
                if isinstance(value, yaml.MappingNode):
                    walk(value, section, True, f'{prefix}{name}.')
                else:
                    found.append((section, prefix + name, key.start_mark.line + 1))
            elif name == 'ros__parameters':
                walk(value, section, True, '')
            else:  # a node name, or a namespace level of the nested form (`hexa1: hexa_dynamics: ...`)
                walk(value, f'{section}/{name}'.replace('//', '/'), False, '')

    if root is not None:
        walk(root, '', False, '')
    return found
