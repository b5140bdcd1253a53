"""ENU/FLU and NED/FRD at the message boundary, checked with scipy's Rotation."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from hexa_common.core.frames import frame_convention

NED_TO_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
FLU_TO_FRD = np.diag([1.0, -1.0, -1.0])
ENU = frame_convention('enu')


@pytest.mark.parametrize('seed', range(10))
def test_enu_orientation_is_the_same_rotation_in_other_axes(seed):
    r_ned_frd = Rotation.random(random_state=seed)
    q = ENU.quaternion_from_core(tuple(r_ned_frd.as_quat(scalar_first=True)))
    expected = NED_TO_ENU @ r_ned_frd.as_matrix() @ FLU_TO_FRD
    np.testing.assert_allclose(Rotation.from_quat(q, scalar_first=True).as_matrix(), expected, atol=1e-14)
    back = ENU.quaternion_to_core(q)
    assert Rotation.from_quat(back, scalar_first=True).approx_equal(r_ned_frd, atol=1e-12)


def test_vectors_and_heading():
    assert ENU.position_from_core((1.0, 2.0, -3.0)) == (2.0, 1.0, 3.0)
    assert ENU.position_to_core((2.0, 1.0, 3.0)) == (1.0, 2.0, -3.0)
    assert ENU.body_vector_from_core((1.0, 2.0, 3.0)) == (1.0, -2.0, -3.0)
    # Facing north: yaw 0 in NED is +90° (counter-clockwise from east) in ENU.
    assert ENU.yaw_to_core(math.pi / 2) == pytest.approx(0.0)
    assert ENU.position_from_core((0.0, 0.0, 0.0))[2] == 0.0 and math.copysign(1.0, ENU.position_from_core(
        (0.0, 0.0, 0.0))[2]) > 0


def test_frame_ids():
    assert (ENU.world_frame, ENU.body_frame) == ('odom', 'base_link')
    ned = frame_convention('ned', 'hexa2/')
    assert (ned.world_frame, ned.body_frame) == ('hexa2/odom_ned', 'hexa2/base_link_frd')
    assert ned.position_from_core((1.0, 2.0, 3.0)) == (1.0, 2.0, 3.0)
    with pytest.raises(ValueError, match='frame_convention'):
        frame_convention('nwu')
