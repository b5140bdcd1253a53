"""The attainable-set analysis against closed forms and the two papers' verdicts."""

import dataclasses
import math

import numpy as np
import pytest

from hexa_bench.study.authority import authority, control_authority_index, failure_table, thrust_allocation
from hexa_common.core.vehicle import VehicleParameters

FIREFLY = VehicleParameters()  # PNPNPN
PPNNPN = dataclasses.replace(FIREFLY, rotor_directions=(1, 1, -1, -1, 1, -1))


def test_the_healthy_default_vehicle_has_positive_authority_and_its_closed_form_thrust_to_weight():
    healthy = authority(FIREFLY)
    f_max = FIREFLY.thrust_coefficient * FIREFLY.max_rotor_speed**2
    assert healthy.controllable and healthy.acai > 0.1
    assert healthy.thrust_to_weight == pytest.approx(6 * f_max / (FIREFLY.mass * FIREFLY.gravity), rel=1e-9)


def test_a_plus_quadrotor_against_the_index_worked_by_hand():
    # Rotors at 0, 90, 180, 270 degrees, arm 1 m, yaw moment 0.5 m, 1 N each at most, weight 2 N.
    # The set is the parallelotope f in [0, 1]^4 under B; at hover every f_i = 1/2, and the facet
    # f_i = 0 lies 0.5 / |row i of B^-1| away: row 1 = (1/4, 0, 1/2, 1/2), norm 3/4, so 2/3.
    quad = VehicleParameters(mass=0.2, gravity=10.0, arm_length=1.0, moment_constant=0.5,
                             thrust_coefficient=1e-4, max_rotor_speed=100.0,
                             rotor_angles=(0.0, math.pi / 2, math.pi, 3 * math.pi / 2),
                             rotor_directions=(1, -1, 1, -1))
    rows = np.linalg.inv(thrust_allocation(quad))
    assert np.linalg.norm(rows, axis=1) == pytest.approx([0.75] * 4)
    assert authority(quad).acai == pytest.approx(2.0 / 3.0, rel=1e-12)
    assert authority(quad).thrust_to_weight == pytest.approx(2.0)
    assert authority(quad, failed=[1]).acai < 0  # three rotors: no zero-torque hover at all
    # Level hover: f1 = f3 = a, f2 = f4 = b, a + b = 1, yaw torque 0.5 (2a - 2b) = a - b in [-1, 1];
    # without rotor 1, f3 = 0 too, f2 = f4 = 1: exactly -1 N m, the least the controller can fly with.
    assert authority(quad).level_hover_yaw == pytest.approx((-1.0, 1.0), abs=1e-9)
    assert authority(quad, failed=[1]).level_hover_yaw == pytest.approx((-1.0, -1.0), abs=1e-9)


def test_pnpnpn_loses_full_control_with_any_stop_yet_carries_its_weight():
    """Du, Quan and Cai (arXiv 1307.0276): uncontrollable after one failure, though over-actuated."""
    for rotor in range(1, 7):
        stopped = authority(FIREFLY, failed=[rotor])
        assert not stopped.controllable and abs(stopped.acai) < 1e-9, rotor
        assert stopped.thrust_to_weight > 1.0, rotor


def test_ppnnpn_keeps_positive_authority_for_some_single_stops():
    """Du, Quan, Yang and Cai (arXiv 1403.5986): PPNNPN tolerates some single failures."""
    survivable = [rotor for rotor in range(1, 7) if authority(PPNNPN, failed=[rotor]).controllable]
    assert survivable == [1, 2, 3, 4]


def test_weaker_rotors_shrink_the_set_and_a_flat_set_has_no_interior():
    half = authority(FIREFLY, efficiency=[0.5] * 6)
    assert half.thrust_to_weight == pytest.approx(authority(FIREFLY).thrust_to_weight / 2)
    flat = control_authority_index(np.eye(4)[:, :3], np.ones(3), np.array([0.5, 0.5, 0.5, 0.0]))
    assert flat == 0.0
    with pytest.raises(ValueError, match='rotor 7'):
        authority(FIREFLY, failed=[7])


def test_the_table_lists_no_stop_every_single_and_every_pair():
    table = failure_table(FIREFLY)
    assert [a.failed for a in table][:8] == [(), (1,), (2,), (3,), (4,), (5,), (6,), (1, 2)]
    assert len(table) == 1 + 6 + 15


def test_the_shipped_ppnnpn_vehicle_file_has_the_analysed_spins():
    import pathlib

    import yaml

    from hexa_bench.study.authority import LAYOUTS

    config = pathlib.Path(__file__).resolve().parents[2] / 'hexa_common' / 'config'
    for name, layout in (('firefly.yaml', 'PNPNPN'), ('firefly_ppnnpn.yaml', 'PPNNPN')):
        spins = yaml.safe_load((config / name).read_text())['/**']['ros__parameters']['rotor_directions']
        assert tuple(spins) == LAYOUTS[layout], name
    assert LAYOUTS['PNPNPN'] == VehicleParameters().rotor_directions
