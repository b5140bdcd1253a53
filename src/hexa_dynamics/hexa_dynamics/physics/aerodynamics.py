"""The forces and moments of the air on a multirotor: body drag, rotor drag, rolling moments, rate damping.

Used by `rigid_body.MultirotorModel` only while the world models the air (a wind is given to
the step, zero or not); in still air unmodelled none of it is computed, and the model is the
paper's. The compiled kernels (`rk4_kernels.c`, `add_air`) take the same operations in the
same order. Figures (`VehicleParameters`): body_drag, rotor_drag_coefficient,
rolling_moment_coefficient, rate_damping; frames the core's (NED, FRD).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from hexa_common.core.rotations import Matrix3, Vector3
from hexa_common.core.vehicle import VehicleParameters, rotor_hub_positions


class Aerodynamics:
    """The air's terms of one vehicle's right-hand side."""

    def __init__(self, params: VehicleParameters, omega_index: int) -> None:
        # Per rotor its hub (FRD, m) and spin direction (+1 counter-clockwise seen from above).
        self.rotors = tuple((x, y, z, float(d)) for (x, y, z), d in zip(rotor_hub_positions(params),
                                                                         params.rotor_directions))
        self.figures = (*params.body_drag, params.rotor_drag_coefficient, params.rolling_moment_coefficient,
                        *params.rate_damping)
        self._omega_index = omega_index
        self._inv_mass = 1.0 / params.mass
        self._inertia = params.inertia

    def add(self, y: Sequence[float], rates: list[float], r: Matrix3, wind: Vector3) -> None:
        """Add to rates the forces and moments of air moving at `wind`, with r the body-to-world rotation.

        With v_a = Rᵀ (v - wind) the airspeed in the body frame (docs/equations.md, "Air"):
            body drag       F = -(c_x |v_a| v_ax, c_y |v_a| v_ay, c_z |v_a| v_az)
            per rotor i     u_i = in-plane part of v_a + ω × r_i (the airspeed at its hub)
                            H_i = -k_d ω_i u_i at the hub: force, and moment r_i × H_i
                            M_i = -c_rm ω_i s_i u_i (rolling moment, s_i = +1 counter-clockwise)
            rate damping    τ = -(d_x p, d_y q, d_z r)
        The sums are taken in this order, as the compiled kernel takes them.
        """
        cx, cy, cz, k_d, c_rm, dx, dy, dz = self.figures
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = r
        ax, ay, az = y[3] - wind[0], y[4] - wind[1], y[5] - wind[2]
        bx = r00 * ax + r10 * ay + r20 * az
        by = r01 * ax + r11 * ay + r21 * az
        bz = r02 * ax + r12 * ay + r22 * az
        speed = math.sqrt(bx * bx + by * by + bz * bz)
        fx, fy, fz = -cx * speed * bx, -cy * speed * by, -cz * speed * bz
        oi = self._omega_index
        wx, wy, wz = y[oi], y[oi + 1], y[oi + 2]
        tx, ty, tz = -dx * wx, -dy * wy, -dz * wz
        for (hx, hy, hz, direction), w in zip(self.rotors, y[oi + 3:]):
            ux = bx + (wy * hz - wz * hy)
            uy = by + (wz * hx - wx * hz)
            h_x, h_y = -k_d * w * ux, -k_d * w * uy
            fx += h_x
            fy += h_y
            roll = c_rm * w * direction
            tx += -hz * h_y - roll * ux
            ty += hz * h_x - roll * uy
            tz += hx * h_y - hy * h_x
        inv_mass = self._inv_mass
        rates[3] += (r00 * fx + r01 * fy + r02 * fz) * inv_mass
        rates[4] += (r10 * fx + r11 * fy + r12 * fz) * inv_mass
        rates[5] += (r20 * fx + r21 * fy + r22 * fz) * inv_mass
        ixx, iyy, izz = self._inertia
        rates[oi] += tx / ixx
        rates[oi + 1] += ty / iyy
        rates[oi + 2] += tz / izz
