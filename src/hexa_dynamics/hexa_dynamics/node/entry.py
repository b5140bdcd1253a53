"""Console-script entries of hexa_dynamics: stop signals are caught before the heavy imports."""

from hexa_common.ros.stop_signals import launch


def dynamics_node() -> int:
    return launch('hexa_dynamics.node.dynamics_node')
