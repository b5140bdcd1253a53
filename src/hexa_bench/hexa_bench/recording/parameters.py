"""The bench node's parameters, in a module of their own: the docs' tables and the tests read them without the node."""

from __future__ import annotations

from dataclasses import dataclass

from hexa_common.core.parameter_spec import check_described, described


@dataclass(frozen=True)
class BenchParameters:
    """What the bench records, and where."""

    output_dir: str = described('results/bench', 'Folder for the bag, poses.csv and the divergence files.',
                                read_only=True)
    vehicles: tuple[str, ...] = described(('/', '/euler'), 'Namespaces of the vehicles to record; the first is '
                                          'the reference for the divergence.', read_only=True)
    recording: bool = described(True, 'Record while true (also set by ~/start_recording and ~/stop_recording).')
    record_clock: bool = described(True, 'Record /clock as well.', read_only=True)
    record_tf: bool = described(True, "Record /tf (held whole in lockstep, as /clock), /tf_static and each vehicle's "
                                'robot_description, so the bag opens in RViz or Foxglove with the vehicles drawn.',
                                read_only=True)
    bag_split_seconds: float = described(0.0, 'Start a new bag part after this many wall-clock seconds; 0 = one '
                                         'bag.', minimum=0.0, maximum=3600.0, read_only=True)
    record_ground_truth: bool = described(
        False, "Record each vehicle's ground_truth/odom, /pose and /imu too; hexa_suite turns it on when the world "
        'measures (then odom, pose and imu are the measurements).', read_only=True)
    draw_divergence: bool = described(True, 'Draw divergence.png when stopping (matplotlib, about 2 s); hexa_suite '
                                      'turns it off and draws it itself, with its report.', read_only=True)

    def __post_init__(self) -> None:
        object.__setattr__(self, 'vehicles', tuple(self.vehicles))
        if not self.vehicles or any(not v.startswith('/') for v in self.vehicles):
            raise ValueError(f'vehicles must be absolute namespaces such as "/" or "/hexa2", got {self.vehicles!r}')
        if len(set(self.vehicles)) != len(self.vehicles):
            raise ValueError(f'vehicles must not repeat a namespace, got {self.vehicles!r}')
        if not self.output_dir:
            raise ValueError('output_dir must not be empty')
        check_described(self)  # bag_split_seconds' range, as the node's descriptor gives it
