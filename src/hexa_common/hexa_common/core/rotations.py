"""Attitude mathematics of the physics core, in plain floats.

Conventions (the seed paper's, its printed errors corrected as docs/equations.md gives them):
- World frame NED, body frame FRD.
- Quaternions are scalar-first, q = (q0, q1, q2, q3), Hamilton product, unit norm, and
  rotate body vectors into the world: v_world = q ⊗ v_body ⊗ q*.
- Euler angles are the ZYX sequence (yaw ψ, then pitch θ, then roll φ), returned and taken
  as (φ, θ, ψ).
Rotation matrices are tuples of three row tuples. Plain floats beat small numpy arrays by
several times at this size, and the integrator calls these in its inner loop.
"""

from __future__ import annotations

import math

Vector3 = tuple[float, float, float]
Quaternion = tuple[float, float, float, float]
Matrix3 = tuple[Vector3, Vector3, Vector3]

IDENTITY_QUATERNION: Quaternion = (1.0, 0.0, 0.0, 0.0)


def quaternion_multiply(a: Quaternion, b: Quaternion) -> Quaternion:
    """Hamilton product a ⊗ b."""
    a0, a1, a2, a3 = a
    b0, b1, b2, b3 = b
    return (
        a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
        a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
        a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
        a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
    )


def quaternion_conjugate(q: Quaternion) -> Quaternion:
    return (q[0], -q[1], -q[2], -q[3])


def quaternion_normalize(q: Quaternion) -> Quaternion:
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if not n > 0.0 or not math.isfinite(n):
        raise ValueError(f'cannot normalise quaternion {q!r}')
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def quaternion_exp(rotation_vector: Vector3) -> Quaternion:
    """Unit quaternion of a rotation by |v| about v/|v| (the exponential map of v/2)."""
    x, y, z = rotation_vector
    angle = math.sqrt(x * x + y * y + z * z)
    if angle < 1e-12:
        # Second-order series keeps the map smooth through zero.
        return quaternion_normalize((1.0 - angle * angle / 8.0, 0.5 * x, 0.5 * y, 0.5 * z))
    s = math.sin(0.5 * angle) / angle
    return (math.cos(0.5 * angle), s * x, s * y, s * z)


def quaternion_log(q: Quaternion) -> Vector3:
    """Rotation vector of a unit quaternion, taking the short way round (angle in [0, π])."""
    q0, q1, q2, q3 = q if q[0] >= 0.0 else (-q[0], -q[1], -q[2], -q[3])
    vector_norm = math.sqrt(q1 * q1 + q2 * q2 + q3 * q3)
    if vector_norm < 1e-12:
        return (2.0 * q1, 2.0 * q2, 2.0 * q3)
    angle = 2.0 * math.atan2(vector_norm, q0)
    scale = angle / vector_norm
    return (scale * q1, scale * q2, scale * q3)


def quaternion_to_rotation_matrix(q: Quaternion) -> Matrix3:
    """Body-to-world rotation Q_BE (docs/equations.md)."""
    q0, q1, q2, q3 = q
    return (
        (1.0 - 2.0 * (q2 * q2 + q3 * q3), 2.0 * (q1 * q2 - q0 * q3), 2.0 * (q1 * q3 + q0 * q2)),
        (2.0 * (q1 * q2 + q0 * q3), 1.0 - 2.0 * (q1 * q1 + q3 * q3), 2.0 * (q2 * q3 - q0 * q1)),
        (2.0 * (q1 * q3 - q0 * q2), 2.0 * (q2 * q3 + q0 * q1), 1.0 - 2.0 * (q1 * q1 + q2 * q2)),
    )


def euler_to_rotation_matrix(euler: Vector3) -> Matrix3:
    """Body-to-world rotation R_BE from ZYX Euler angles (docs/equations.md)."""
    phi, theta, psi = euler
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return (
        (ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp),
        (ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp),
        (-st, sf * ct, cf * ct),
    )


def euler_to_quaternion(euler: Vector3) -> Quaternion:
    """ZYX Euler angles to a unit quaternion (docs/equations.md)."""
    phi, theta, psi = euler
    cf, sf = math.cos(0.5 * phi), math.sin(0.5 * phi)
    ct, st = math.cos(0.5 * theta), math.sin(0.5 * theta)
    cp, sp = math.cos(0.5 * psi), math.sin(0.5 * psi)
    return (
        cf * ct * cp + sf * st * sp,
        sf * ct * cp - cf * st * sp,
        cf * st * cp + sf * ct * sp,
        cf * ct * sp - sf * st * cp,
    )


def quaternion_to_euler(q: Quaternion) -> Vector3:
    """Unit quaternion to ZYX Euler angles (φ, θ, ψ) (docs/equations.md).

    At θ = ±90° roll and yaw are not separable; atan2 then returns one valid split.
    """
    q0, q1, q2, q3 = q
    sin_pitch = 2.0 * (q0 * q2 - q1 * q3)
    sin_pitch = 1.0 if sin_pitch > 1.0 else (-1.0 if sin_pitch < -1.0 else sin_pitch)
    return (
        math.atan2(2.0 * (q0 * q1 + q2 * q3), 1.0 - 2.0 * (q1 * q1 + q2 * q2)),
        math.asin(sin_pitch),
        math.atan2(2.0 * (q0 * q3 + q1 * q2), 1.0 - 2.0 * (q2 * q2 + q3 * q3)),
    )


def yaw_quaternion(yaw: float) -> Quaternion:
    """Rotation by yaw about the world z axis (NED, so positive yaw turns nose to the east)."""
    return (math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw))


def quaternion_kinematics(q0: float, q1: float, q2: float, q3: float, p: float, r_q: float,  # noqa: PLR0917
                          r: float) -> tuple[Vector3, Quaternion]:
    """(R e3, q̇) for q = (q0, q1, q2, q3) and the body rate ω = (p, q, r): the body z axis in the world
    frame, and q̇ = ½ q ⊗ (0, ω) (docs/equations.md).

    The model's right-hand side needs both at every evaluation, four times a step: hence the
    seven floats (as the flat state holds them) rather than two tuples to build and unpack.
    """
    body_z = (2.0 * (q1 * q3 + q0 * q2), 2.0 * (q2 * q3 - q0 * q1), 1.0 - 2.0 * (q1 * q1 + q2 * q2))
    return body_z, (
        0.5 * (-q1 * p - q2 * r_q - q3 * r),
        0.5 * (q0 * p - q3 * r_q + q2 * r),
        0.5 * (q3 * p + q0 * r_q - q1 * r),
        0.5 * (-q2 * p + q1 * r_q + q0 * r),
    )


def quaternion_rates(q: Quaternion, omega: Vector3) -> Quaternion:
    """q̇ = S(q) ω = ½ q ⊗ (0, ω), with ω the body rate (docs/equations.md)."""
    return quaternion_kinematics(*q, *omega)[1]


def euler_kinematics(phi: float, theta: float, psi: float, p: float, q: float,  # noqa: PLR0917 - as above
                     r: float) -> tuple[Vector3, Vector3]:
    """(R e3, η̇) for ZYX angles η = (φ, θ, ψ) and the body rate ω = (p, q, r): the body z axis in the
    world frame, and η̇ = W(η) ω (docs/equations.md).

    The sines and cosines are taken once for both; six floats, as `quaternion_kinematics`. At
    cos θ = 0 (gimbal lock) the roll and yaw rates are infinite, signed as their numerator.
    """
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    body_z = (cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct)
    yaw_rate = (sf * q + cf * r) / ct if ct != 0.0 else math.copysign(math.inf, sf * q + cf * r)
    return body_z, (p + yaw_rate * st, cf * q - sf * r, yaw_rate)


def euler_rates(euler: Vector3, omega: Vector3) -> Vector3:
    """η̇ = W(η) ω for ZYX angles (docs/equations.md). Undefined at cos θ = 0 (gimbal lock)."""
    return euler_kinematics(*euler, *omega)[1]


def body_rates_from_euler_rates(euler: Vector3, euler_dot: Vector3) -> Vector3:
    """ω = W(η)⁻¹ η̇ for ZYX angles; defined everywhere (docs/equations.md)."""
    phi, theta, _ = euler
    d_phi, d_theta, d_psi = euler_dot
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    return (
        d_phi - st * d_psi,
        cf * d_theta + sf * ct * d_psi,
        -sf * d_theta + cf * ct * d_psi,
    )


def rotate(matrix: Matrix3, v: Vector3) -> Vector3:
    """matrix · v."""
    r0, r1, r2 = matrix
    return (
        r0[0] * v[0] + r0[1] * v[1] + r0[2] * v[2],
        r1[0] * v[0] + r1[1] * v[1] + r1[2] * v[2],
        r2[0] * v[0] + r2[1] * v[1] + r2[2] * v[2],
    )


def rotate_transposed(matrix: Matrix3, v: Vector3) -> Vector3:
    """matrixᵀ · v (world to body, for a body-to-world matrix)."""
    r0, r1, r2 = matrix
    return (
        r0[0] * v[0] + r1[0] * v[1] + r2[0] * v[2],
        r0[1] * v[0] + r1[1] * v[1] + r2[1] * v[2],
        r0[2] * v[0] + r1[2] * v[1] + r2[2] * v[2],
    )


def quaternion_angle_between(a: Quaternion, b: Quaternion) -> float:
    """Angle of the rotation that takes a to b, rad, in [0, π].

    atan2 of the relative quaternion keeps full precision for small angles, where acos of
    the dot product would lose half the digits.
    """
    d0, d1, d2, d3 = quaternion_multiply(quaternion_conjugate(a), b)
    return 2.0 * math.atan2(math.sqrt(d1 * d1 + d2 * d2 + d3 * d3), abs(d0))


def rotation_matrix_to_quaternion(m: Matrix3) -> Quaternion:
    """Unit quaternion (q0 >= 0) of a body-to-world rotation matrix (Shepperd's method)."""
    (m00, m01, m02), (m10, m11, m12), (m20, m21, m22) = m
    trace = m00 + m11 + m22
    # Divide by the largest of the four candidates, for precision at any attitude.
    if trace >= m00 and trace >= m11 and trace >= m22:
        s = 2.0 * math.sqrt(max(1.0 + trace, 0.0))
        q = (0.25 * s, (m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s)
    elif m00 >= m11 and m00 >= m22:
        s = 2.0 * math.sqrt(max(1.0 + m00 - m11 - m22, 0.0))
        q = ((m21 - m12) / s, 0.25 * s, (m01 + m10) / s, (m02 + m20) / s)
    elif m11 >= m22:
        s = 2.0 * math.sqrt(max(1.0 + m11 - m00 - m22, 0.0))
        q = ((m02 - m20) / s, (m01 + m10) / s, 0.25 * s, (m12 + m21) / s)
    else:
        s = 2.0 * math.sqrt(max(1.0 + m22 - m00 - m11, 0.0))
        q = ((m10 - m01) / s, (m02 + m20) / s, (m12 + m21) / s, 0.25 * s)
    q = quaternion_normalize(q)
    return q if q[0] >= 0.0 else (-q[0], -q[1], -q[2], -q[3])


def heading(q: Quaternion) -> float:
    """Direction of the body x axis in the world's horizontal plane, rad (NED: from north)."""
    q0, q1, q2, q3 = q
    return math.atan2(2.0 * (q1 * q2 + q0 * q3), 1.0 - 2.0 * (q2 * q2 + q3 * q3))


def tilt(q: Quaternion) -> float:
    """Angle between the body z axis and the world's vertical, rad, in [0, π]; heading aside.

    The body z axis in the world is (2(q1q3 + q0q2), 2(q2q3 - q0q1), 1 - 2(q1² + q2²)); atan2
    of its horizontal length and its vertical part keeps precision near level.
    """
    q0, q1, q2, q3 = q
    horizontal = 2.0 * math.hypot(q1 * q3 + q0 * q2, q2 * q3 - q0 * q1)
    return math.atan2(horizontal, 1.0 - 2.0 * (q1 * q1 + q2 * q2))
