"""The controller node's and the controller host's own parameters, in a module of their own: the docs'
tables and the tests read them without paying for the nodes' imports."""

from __future__ import annotations

from dataclasses import dataclass

from hexa_common.core.parameter_spec import check_described, described
from hexa_control.control.controller import MODES

RATE_SOURCES = ('odometry', 'imu')


@dataclass(frozen=True)
class ControlNodeParameters:
    """How the node reads its inputs."""

    mode: str = described('position', 'position: track position and heading; attitude: orientation and altitude.',
                          choices=MODES)
    frame_prefix: str = described('', "Prefix of the frame ids, as the dynamics node's frame_prefix.",
                                  read_only=True)
    # Finite but absurd inputs are refused as NaN is: far beyond any flight, a rotor-failure spin included.
    input_max_position: float = described(1e6, 'Odometry and setpoints farther than this from the origin, on any '
                                          'axis, are refused and counted, m.', positive=True, maximum=1e9)  # m
    input_max_speed: float = described(1e3, 'Odometry faster than this on any body axis is refused and counted, m/s.',
                                       positive=True, maximum=1e6)  # m/s
    input_max_body_rate: float = described(100.0, 'Odometry turning faster than this about any body axis is refused '
                                           'and counted, rad/s.', positive=True, maximum=1e4)  # rad/s
    rate_source: str = described(
        'odometry', "Where the rate loop's body rate comes from: odometry (its twist) or imu (the gyroscope: each "
        'odometry is flown once the imu of the same stamp is in, so a lockstep run still repeats).',
        choices=RATE_SOURCES, read_only=True)

    def __post_init__(self) -> None:
        check_described(self)


@dataclass(frozen=True)
class ControllerHostParameters:
    """Which vehicles the host controls."""

    vehicles: tuple[str, ...] = described(
        (), "Namespaces of the vehicles to control, e.g. ['/hexa1', '/hexa2']; each is a node "
        '/<ns>/hexa_controller with its own parameters.', read_only=True,
    )

    def __post_init__(self) -> None:
        check_described(self)
        if len(set(self.vehicles)) != len(self.vehicles):
            raise ValueError(f'vehicles must not repeat a namespace, got {list(self.vehicles)}')
        if any(not ns.startswith('/') or ns == '/' for ns in self.vehicles):
            raise ValueError(f"vehicles must be absolute namespaces such as '/hexa1', got {list(self.vehicles)}")
