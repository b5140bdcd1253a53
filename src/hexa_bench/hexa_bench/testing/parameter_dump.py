"""`ros2 param dump` and `ros2 param describe` through a probe, for tests on machines without ros2cli.

The YAML is what ros2cli's dump verb writes (Jazzy): the node's full name, `ros__parameters`,
every listed parameter in name order, dotted names nested, `yaml.dump(default_flow_style=False)`,
so a test can feed it back with `--params-file` exactly as a user would.
"""

from __future__ import annotations

from typing import Any

import yaml

from hexa_bench.bringup.probe import RosProbe

TYPE_NAMES = {1: 'boolean', 2: 'integer', 3: 'double', 4: 'string', 5: 'byte array', 6: 'boolean array',
              7: 'integer array', 8: 'double array', 9: 'string array'}  # as `ros2 param describe` prints them


def parameter_names(probe: RosProbe, node: str) -> list[str]:
    from rcl_interfaces.srv import ListParameters

    return sorted(probe.call(ListParameters, f'{node}/list_parameters', ListParameters.Request()).result.names)


def dump(probe: RosProbe, node: str) -> str:
    """The node's parameters as `ros2 param dump <node>` prints them."""
    from rcl_interfaces.srv import GetParameters
    from rclpy.parameter import parameter_value_to_python

    names = parameter_names(probe, node)
    values = probe.call(GetParameters, f'{node}/get_parameters', GetParameters.Request(names=names)).values
    parameters: dict[str, Any] = {}
    for name, value in zip(names, values):
        python = parameter_value_to_python(value)
        branch = parameters
        *path, leaf = name.split('.')
        for part in path:
            branch = branch.setdefault(part, {})
        branch[leaf] = list(python) if isinstance(python, (list, tuple)) or type(python).__name__ == 'array' \
            else python
    return yaml.dump({node: {'ros__parameters': parameters}}, default_flow_style=False)


def described_types(probe: RosProbe, node: str) -> dict[str, str]:
    """Each parameter's type as `ros2 param describe` names it ('boolean array', ...)."""
    from rcl_interfaces.srv import DescribeParameters

    names = parameter_names(probe, node)
    descriptors = probe.call(DescribeParameters, f'{node}/describe_parameters',
                             DescribeParameters.Request(names=names)).descriptors
    return {d.name: TYPE_NAMES.get(d.type, f'type {d.type}') for d in descriptors}
