"""Attitude mathematics against scipy's Rotation and against finite differences."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from hexa_common.core import rotations as rot

RNG = np.random.default_rng(20261214)
RANDOM_ROTATIONS = Rotation.random(200, random_state=RNG)


def _scalar_first(r: Rotation) -> tuple[float, ...]:
    return tuple(r.as_quat(scalar_first=True))


def _same_quaternion(a, b, tol=1e-12):
    """Equal up to the double cover (q and -q are one rotation)."""
    a, b = np.asarray(a), np.asarray(b)
    return min(np.max(np.abs(a - b)), np.max(np.abs(a + b))) < tol


@pytest.mark.parametrize('index', range(0, 200, 7))
def test_quaternion_matrix_matches_scipy(index):
    r = RANDOM_ROTATIONS[index]
    ours = np.array(rot.quaternion_to_rotation_matrix(_scalar_first(r)))
    np.testing.assert_allclose(ours, r.as_matrix(), atol=1e-14)


@pytest.mark.parametrize('index', range(0, 200, 7))
def test_euler_matrix_and_conversions_match_scipy(index):
    r = RANDOM_ROTATIONS[index]
    psi, theta, phi = r.as_euler('ZYX')
    euler = (phi, theta, psi)
    np.testing.assert_allclose(np.array(rot.euler_to_rotation_matrix(euler)), r.as_matrix(), atol=1e-14)
    assert _same_quaternion(rot.euler_to_quaternion(euler), _scalar_first(r))
    np.testing.assert_allclose(rot.quaternion_to_euler(_scalar_first(r)), euler, atol=1e-10)


def test_quaternion_product_matches_scipy_composition():
    a, b = RANDOM_ROTATIONS[3], RANDOM_ROTATIONS[4]
    assert _same_quaternion(rot.quaternion_multiply(_scalar_first(a), _scalar_first(b)), _scalar_first(a * b))


def test_exp_and_log_match_scipy_rotation_vectors():
    for r in RANDOM_ROTATIONS[:50]:
        v = r.as_rotvec()
        assert _same_quaternion(rot.quaternion_exp(tuple(v)), _scalar_first(r))
        np.testing.assert_allclose(rot.quaternion_log(_scalar_first(r)), v, atol=1e-12)


def test_yaw_quaternion_is_a_world_z_rotation():
    assert _same_quaternion(rot.yaw_quaternion(1.2), _scalar_first(Rotation.from_euler('z', 1.2)))


def test_angle_between_is_precise_for_small_angles():
    a = _scalar_first(RANDOM_ROTATIONS[5])
    b = rot.quaternion_multiply(a, rot.quaternion_exp((1e-9, 0.0, 0.0)))
    assert rot.quaternion_angle_between(a, b) == pytest.approx(1e-9, rel=1e-6)


def _rotation_at(r0: Rotation, omega: np.ndarray, t: float) -> Rotation:
    """Constant body rate: R(t) = R0 exp([ω]× t)."""
    return r0 * Rotation.from_rotvec(omega * t)


@pytest.mark.parametrize('index', range(0, 200, 11))
def test_quaternion_kinematics_match_finite_differences(index):
    r0 = RANDOM_ROTATIONS[index]
    omega = RNG.normal(size=3)
    h = 1e-6
    q0 = np.array(_scalar_first(r0))
    q_plus = np.array(_scalar_first(_rotation_at(r0, omega, h)))
    q_minus = np.array(_scalar_first(_rotation_at(r0, omega, -h)))
    # Keep the neighbours on q0's sheet of the double cover.
    q_plus *= np.sign(q_plus @ q0)
    q_minus *= np.sign(q_minus @ q0)
    numeric = (q_plus - q_minus) / (2 * h)
    np.testing.assert_allclose(rot.quaternion_rates(tuple(q0), tuple(omega)), numeric, atol=1e-8)


@pytest.mark.parametrize('index', range(0, 200, 11))
def test_euler_kinematics_match_finite_differences(index):
    r0 = RANDOM_ROTATIONS[index]
    psi, theta, phi = r0.as_euler('ZYX')
    if abs(math.cos(theta)) < 0.1:
        theta = 0.5  # these are the smooth-region kinematics; gimbal lock is tested elsewhere
        r0 = Rotation.from_euler('ZYX', [psi, theta, phi])
    omega = RNG.normal(size=3)
    h = 1e-6
    plus = _rotation_at(r0, omega, h).as_euler('ZYX')[::-1]
    minus = _rotation_at(r0, omega, -h).as_euler('ZYX')[::-1]
    # Unwrap the ±π seam of roll and yaw before differencing.
    delta = (plus - minus + math.pi) % (2 * math.pi) - math.pi
    numeric = delta / (2 * h)
    euler = (phi, theta, psi)
    np.testing.assert_allclose(rot.euler_rates(euler, tuple(omega)), numeric, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(rot.body_rates_from_euler_rates(euler, tuple(numeric)), omega, atol=1e-6)


def test_rotate_and_transpose_are_inverse():
    r = RANDOM_ROTATIONS[9]
    m = rot.quaternion_to_rotation_matrix(_scalar_first(r))
    v = (0.3, -1.2, 2.5)
    np.testing.assert_allclose(rot.rotate(m, v), r.apply(v), atol=1e-14)
    np.testing.assert_allclose(rot.rotate_transposed(m, rot.rotate(m, v)), v, atol=1e-14)


@pytest.mark.parametrize('index', range(0, 200, 5))
def test_matrix_to_quaternion_matches_scipy(index):
    r = RANDOM_ROTATIONS[index]
    assert _same_quaternion(rot.rotation_matrix_to_quaternion(tuple(map(tuple, r.as_matrix()))), _scalar_first(r))


def test_matrix_to_quaternion_at_half_turns():
    for axis in ('x', 'y', 'z'):
        r = Rotation.from_euler(axis, math.pi)
        assert _same_quaternion(rot.rotation_matrix_to_quaternion(tuple(map(tuple, r.as_matrix()))), _scalar_first(r))


def test_tilt_is_the_body_z_axis_angle_from_vertical_whatever_the_heading():
    for r in RANDOM_ROTATIONS[:50]:
        body_z = r.apply([0.0, 0.0, 1.0])
        assert rot.tilt(_scalar_first(r)) == pytest.approx(math.acos(np.clip(body_z[2], -1.0, 1.0)), abs=1e-9)
    turned = Rotation.from_euler('ZYX', [2.5, 0.3, 0.0])  # 143 deg of heading, 17 deg of pitch
    assert rot.tilt(_scalar_first(turned)) == pytest.approx(0.3, abs=1e-12)
    assert rot.tilt(rot.yaw_quaternion(3.0)) == 0.0
