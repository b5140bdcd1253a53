/* The RK4 step of both attitude models in C: the same equations as `rigid_body` and `model`.
 *
 * The readable Python models stay the reference: test_compiled checks these kernels against
 * them to 1e-12 per step and over whole flights. The kernels do the reference's IEEE
 * operations in the reference's order (setup.py builds them with -ffp-contract=off and
 * without fast-math: no fused multiply-adds, no reordering), and call the same libm. Layout:
 * rk4_kernels.h.
 */
#include "rk4_kernels.h"
#include "dryden_kernels.h"

#include <math.h>
#include <string.h>

/* The air's forces and moments added to out (`Aerodynamics.add`, the same operations in the same
 * order), r the body-to-world rotation, row-major, the wind in work[WIND]. */
static void add_air(const Vehicle *v, const double *y, double *out, const double r[9]) {
    const double *c = v->c, *wind = hexa_row(v, WIND);
    const int oi = v->kind == QUATERNION ? 10 : 9, wi = oi + 3;
    const double cx = c[BODY_DRAG_X], cy = c[BODY_DRAG_Y], cz = c[BODY_DRAG_Z], k_d = c[ROTOR_DRAG];
    const double c_rm = c[ROLLING_MOMENT];
    const double ax = y[3] - wind[0], ay = y[4] - wind[1], az = y[5] - wind[2];
    const double bx = r[0] * ax + r[3] * ay + r[6] * az;
    const double by = r[1] * ax + r[4] * ay + r[7] * az;
    const double bz = r[2] * ax + r[5] * ay + r[8] * az;
    const double speed = sqrt(bx * bx + by * by + bz * bz);
    double fx = -cx * speed * bx, fy = -cy * speed * by, fz = -cz * speed * bz;
    const double wx = y[oi], wy = y[oi + 1], wz = y[oi + 2];
    double tx = -c[DAMPING_X] * wx, ty = -c[DAMPING_Y] * wy, tz = -c[DAMPING_Z] * wz;
    for (ptrdiff_t i = 0; i < v->rotors; i++) {
        const double *rotor = v->rotor + i * ROTOR_COLUMN_COUNT, w = y[wi + i];
        const double hx = rotor[HUB_X], hy = rotor[HUB_Y], hz = rotor[HUB_Z];
        const double ux = bx + (wy * hz - wz * hy);
        const double uy = by + (wz * hx - wx * hz);
        const double h_x = -k_d * w * ux, h_y = -k_d * w * uy;
        fx += h_x;
        fy += h_y;
        const double roll = c_rm * w * rotor[DIRECTION];
        tx += -hz * h_y - roll * ux;
        ty += hz * h_x - roll * uy;
        tz += hx * h_y - hy * h_x;
    }
    const double inv_mass = c[INV_MASS];
    out[3] += (r[0] * fx + r[1] * fy + r[2] * fz) * inv_mass;
    out[4] += (r[3] * fx + r[4] * fy + r[5] * fz) * inv_mass;
    out[5] += (r[6] * fx + r[7] * fy + r[8] * fz) * inv_mass;
    out[oi] += tx / c[IXX];
    out[oi + 1] += ty / c[IYY];
    out[oi + 2] += tz / c[IZZ];
}

/* dy/dt of the flat state into out: `MultirotorModel._rates` with the model's kinematics. */
static void derivative(const Vehicle *v, const double *y, const double *u, double *out) {
    const double *c = v->c;
    const int a = v->kind == QUATERNION ? 4 : 3, oi = 6 + a, wi = oi + 3;
    const double wx = y[oi], wy = y[oi + 1], wz = y[oi + 2];
    double b30, b31, b32;
    double r[9] = {0.0}; /* the whole rotation, only while the air is modelled */
    const int air = c[AIR] != 0.0;
    if (v->kind == QUATERNION) {
        const double q0 = y[6], q1 = y[7], q2 = y[8], q3 = y[9];
        b30 = 2.0 * (q1 * q3 + q0 * q2);
        b31 = 2.0 * (q2 * q3 - q0 * q1);
        b32 = 1.0 - 2.0 * (q1 * q1 + q2 * q2);
        if (air) { /* quaternion_to_rotation_matrix */
            r[0] = 1.0 - 2.0 * (q2 * q2 + q3 * q3), r[1] = 2.0 * (q1 * q2 - q0 * q3), r[2] = b30;
            r[3] = 2.0 * (q1 * q2 + q0 * q3), r[4] = 1.0 - 2.0 * (q1 * q1 + q3 * q3), r[5] = b31;
            r[6] = 2.0 * (q1 * q3 - q0 * q2), r[7] = 2.0 * (q2 * q3 + q0 * q1), r[8] = b32;
        }
        out[6] = 0.5 * (-q1 * wx - q2 * wy - q3 * wz);
        out[7] = 0.5 * (q0 * wx - q3 * wy + q2 * wz);
        out[8] = 0.5 * (q3 * wx + q0 * wy - q1 * wz);
        out[9] = 0.5 * (-q2 * wx + q1 * wy + q0 * wz);
    } else {
        const double cf = cos(y[6]), sf = sin(y[6]), ct = cos(y[7]), st = sin(y[7]), cp = cos(y[8]), sp = sin(y[8]);
        b30 = cf * st * cp + sf * sp;
        b31 = cf * st * sp - sf * cp;
        b32 = cf * ct;
        if (air) { /* euler_to_rotation_matrix */
            r[0] = ct * cp, r[1] = sf * st * cp - cf * sp, r[2] = b30;
            r[3] = ct * sp, r[4] = sf * st * sp + cf * cp, r[5] = b31;
            r[6] = -st, r[7] = sf * ct, r[8] = b32;
        }
        const double numerator = sf * wy + cf * wz;
        const double yaw_rate = ct != 0.0 ? numerator / ct : copysign(INFINITY, numerator);
        out[6] = wx + yaw_rate * st;
        out[7] = cf * wy - sf * wz;
        out[8] = yaw_rate;
    }
    double thrust = 0.0, roll = 0.0, pitch = 0.0, yaw = 0.0, spin = 0.0, spin_up = 0.0;
    const double inv_tau = c[INV_TAU];
    for (ptrdiff_t i = 0; i < v->rotors; i++) {
        const double *r = v->rotor + i * ROTOR_COLUMN_COUNT;
        const double w = y[wi + i], w2 = w * w;
        thrust += r[EFFICIENCY] * w2;
        roll += r[ROLL] * w2;
        pitch += r[PITCH] * w2;
        yaw += r[YAW] * w2;
        spin += r[SPIN] * w;
        const double rate = (u[i] - w) * inv_tau; /* ideal motors (inv_tau 0): ±0, as in the Python model */
        out[wi + i] = rate;
        spin_up += r[SPIN] * rate;
    }
    const double f = thrust * c[K_OVER_MASS], drag = c[DRAG_OVER_MASS];
    const double ixx = c[IXX], iyy = c[IYY], izz = c[IZZ], j_r = c[ROTOR_INERTIA];
    const double hx = ixx * wx, hy = iyy * wy, hz = izz * wz + j_r * spin;
    out[0] = y[3];
    out[1] = y[4];
    out[2] = y[5];
    out[3] = -f * b30 - drag * y[3];
    out[4] = -f * b31 - drag * y[4];
    out[5] = c[GRAVITY] - f * b32 - drag * y[5];
    out[oi] = (roll - (wy * hz - wz * hy)) / ixx;
    out[oi + 1] = (pitch - (wz * hx - wx * hz)) / iyy;
    out[oi + 2] = (yaw - j_r * spin_up - (wx * hy - wy * hx)) / izz;
    if (air) add_air(v, y, out, r);
}

static inline double larger_magnitude(double a, double b, double c) {
    const double m = fabs(a) > fabs(b) ? fabs(a) : fabs(b);
    return m > fabs(c) ? m : fabs(c);
}

/* One RK4 step from work[Y] into work[OUT] (`step_inputs` and `finish_step`); a status.
 * work[Y] may be changed (the ideal motors' jump); rows K1..PROBE are scratch. */
static int rk4_step(const Vehicle *v, double dt, int ground) {
    const double *c = v->c;
    double *y = hexa_row(v, Y), *out = hexa_row(v, OUT), *u = hexa_row(v, U);
    double *k1 = hexa_row(v, K1), *k2 = hexa_row(v, K2), *k3 = hexa_row(v, K3), *k4 = hexa_row(v, K4), *probe = hexa_row(v, PROBE);
    const ptrdiff_t size = v->size;
    const int a = v->kind == QUATERNION ? 4 : 3, oi = 6 + a, wi = 9 + a;
    if (c[INV_TAU] == 0.0) { /* ideal motors: the body takes the jump of the rotors' momentum */
        double jump = 0.0;
        for (ptrdiff_t i = 0; i < v->rotors; i++) {
            jump += v->rotor[i * ROTOR_COLUMN_COUNT + SPIN] * (u[i] - y[wi + i]);
            y[wi + i] = u[i];
        }
        y[oi + 2] -= c[ROTOR_INERTIA] * jump / c[IZZ];
    }
    if (v->kind == EULER && fabs(cos(y[7])) < c[SINGULAR_COS]) return GIMBAL_LOCK;
    const double half = 0.5 * dt;
    derivative(v, y, u, k1);
    for (ptrdiff_t i = 0; i < size; i++) probe[i] = y[i] + half * k1[i];
    derivative(v, probe, hexa_row(v, U_MIDDLE), k2);
    for (ptrdiff_t i = 0; i < size; i++) probe[i] = y[i] + half * k2[i];
    derivative(v, probe, hexa_row(v, U_MIDDLE), k3);
    for (ptrdiff_t i = 0; i < size; i++) probe[i] = y[i] + dt * k3[i];
    derivative(v, probe, hexa_row(v, U_END), k4);
    const double sixth = dt / 6.0;
    double total = 0.0;
    for (ptrdiff_t i = 0; i < size; i++) {
        out[i] = y[i] + sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        total += out[i];
    }
    if (!isfinite(total)) return NOT_FINITE;
    if (larger_magnitude(out[0], out[1], out[2]) > c[MAX_POSITION]
        || larger_magnitude(out[3], out[4], out[5]) > c[MAX_SPEED_LINEAR]
        || larger_magnitude(out[oi], out[oi + 1], out[oi + 2]) > c[MAX_BODY_RATE])
        return OUT_OF_BOUNDS;
    if (v->kind == QUATERNION) {
        const double norm = sqrt(out[6] * out[6] + out[7] * out[7] + out[8] * out[8] + out[9] * out[9]);
        for (int i = 6; i < 10; i++) out[i] /= norm;
    } else if (fabs(cos(out[7])) < c[SINGULAR_COS] || cos(y[7]) * cos(out[7]) < 0.0) {
        return GIMBAL_LOCK;
    }
    const double top = c[MAX_SPEED];
    for (ptrdiff_t i = wi; i < size; i++) out[i] = out[i] < 0.0 ? 0.0 : (out[i] > top ? top : out[i]);
    return ground && out[2] >= 0.0 ? ON_GROUND : OK;
}

static int kept_step(const Vehicle *v, double dt, int ground) {
    const size_t bytes = (size_t)v->size * sizeof(double);
    memcpy(hexa_row(v, KEPT), hexa_row(v, Y), bytes); /* rk4_step may change work[Y]: keep the start of the step */
    const int status = rk4_step(v, dt, ground);
    memcpy(hexa_row(v, Y), hexa_row(v, status == OK ? OUT : KEPT), bytes);
    return status;
}

/* u_i(t) = base_i + Σ_j gains[i, j] sin(frequencies[j] t + phases[j]), clamped, into out (`Schedule`). */
static void scheduled_command(const Vehicle *v, double t, const Schedule *s, double *sines, double *out) {
    const double top = v->c[MAX_SPEED];
    for (ptrdiff_t j = 0; j < s->waves; j++) sines[j] = sin(s->frequencies[j] * t + s->phases[j]); /* every rotor's */
    for (ptrdiff_t i = 0; i < v->rotors; i++) {
        double u = s->base[i];
        for (ptrdiff_t j = 0; j < s->waves; j++) u += s->gains[i * s->waves + j] * sines[j];
        out[i] = hexa_clamped(u, top, v->rotor[i * ROTOR_COLUMN_COUNT + STOPPED] != 0.0);
    }
}

ptrdiff_t hexa_steps(const Vehicle *v, double dt, ptrdiff_t count, int ground, int *status) {
    const size_t bytes = (size_t)v->rotors * sizeof(double);
    memcpy(hexa_row(v, U_MIDDLE), hexa_row(v, U), bytes);
    memcpy(hexa_row(v, U_END), hexa_row(v, U), bytes);
    for (ptrdiff_t taken = 0; taken < count; taken++) {
        *status = kept_step(v, dt, ground);
        if (*status != OK) return taken;
    }
    *status = OK;
    return count;
}

const ptrdiff_t HEXA_FILTER_SIZE = FILTER_SIZE, HEXA_DRAWS = DRAWS;

ptrdiff_t hexa_turbulent_steps(const Vehicle *v, double dt, ptrdiff_t count, int ground, const double *air,
                               double *filters, const double *noise, int *status) {
    const size_t bytes = (size_t)v->rotors * sizeof(double);
    memcpy(hexa_row(v, U_MIDDLE), hexa_row(v, U), bytes);
    memcpy(hexa_row(v, U_END), hexa_row(v, U), bytes);
    const double *y = hexa_row(v, Y);
    double *wind = hexa_row(v, WIND), turbulence[3];
    const double c = air[AXIS_COS], s = air[AXIS_SIN];
    for (ptrdiff_t taken = 0; taken < count; taken++) {
        /* WindField.step: Python's ** is libm's pow (setup.py keeps gcc's own out), the terms summed in order */
        const double airspeed = sqrt(pow(y[3] - wind[0], 2.0) + pow(y[4] - wind[1], 2.0) + pow(y[5] - wind[2], 2.0));
        dryden_step(filters, noise + taken * DRAWS, -y[2], airspeed, dt, air[WIND_AT_20FT], air[AIRSPEED_FLOOR],
                    turbulence);
        wind[0] = air[MEAN_NORTH] + (c * turbulence[0] - s * turbulence[1]);
        wind[1] = air[MEAN_EAST] + (s * turbulence[0] + c * turbulence[1]);
        wind[2] = air[MEAN_DOWN] + turbulence[2];
        *status = kept_step(v, dt, ground);
        if (*status != OK) return taken;
    }
    *status = OK;
    return count;
}

ptrdiff_t hexa_scheduled_steps(const Vehicle *v, double dt, ptrdiff_t count, const Schedule *s, double *sines,
                               int *status) {
    const size_t bytes = (size_t)v->rotors * sizeof(double);
    scheduled_command(v, 0.0, s, sines, hexa_row(v, U_END));
    for (ptrdiff_t taken = 0; taken < count; taken++) {
        const double t = taken * dt;
        memcpy(hexa_row(v, U), hexa_row(v, U_END), bytes);
        scheduled_command(v, t + 0.5 * dt, s, sines, hexa_row(v, U_MIDDLE));
        scheduled_command(v, t + dt, s, sines, hexa_row(v, U_END));
        *status = kept_step(v, dt, 0);
        if (*status != OK) return taken;
    }
    *status = OK;
    return count;
}
