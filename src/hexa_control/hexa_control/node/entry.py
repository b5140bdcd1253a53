"""Console-script entries of hexa_control: stop signals are caught before the heavy imports."""

from hexa_common.ros.stop_signals import launch


def controller_node() -> int:
    return launch('hexa_control.node.controller_node')


def controller_host() -> int:
    return launch('hexa_control.node.controller_host')
