/* One step of the Dryden turbulence of turbulence.py, in C: the arithmetic both extension modules use.
 *
 * turbulence.py is the reference and its docstring the derivation; this is the same arithmetic,
 * operation for operation and in the same order (pow where Python writes **, the comparisons
 * Python's max and min make), built without fast-math, fused multiply-adds or gcc's own pow
 * (setup.py), with the same libm: its results are the reference's bit for bit, which
 * test_compiled_turbulence checks. dryden_module.c steps it alone (`compiled_turbulence`);
 * rk4_kernels.c steps it with the physics, one step of each in turn (`turbulent_steps`).
 *
 * The filters' state is one float64 array of FILTER_SIZE, in the order of FILTER_NAMES:
 *   u        the longitudinal filter's state (sigma = 1)
 *   v1, v2   the lateral filter's state; vT its time constant, s
 *   w1, w2   the vertical filter's (also lateral in form); wT its time constant, s
 * Everything here is static: each module that includes it has its own copy.
 */
#ifndef HEXA_DRYDEN_KERNELS_H
#define HEXA_DRYDEN_KERNELS_H

#include <math.h>

/* Prefixed: rk4_kernels.h names a work row U. */
enum { FILTER_U, FILTER_V1, FILTER_V2, FILTER_VT, FILTER_W1, FILTER_W2, FILTER_WT, FILTER_SIZE };
#define DRAWS 5 /* normal draws a step */

static const double FEET = 0.3048;            /* m per ft */
static const double MIN_HEIGHT_FT = 10.0;     /* the low-altitude model's band, ft */
static const double MAX_HEIGHT_FT = 1000.0;
static const double SERIES_BELOW = 0.5;       /* 2 dt / T under which the Q integrals are summed as series */
enum { SERIES_TERMS = 18 };

typedef struct {
    double length_u, length_v, length_w, sigma_u, sigma_v, sigma_w;
} Scales;

/* dryden_scales */
static Scales scales_at(double height, double wind_at_20ft) {
    double h = height / FEET;
    h = MIN_HEIGHT_FT > h ? MIN_HEIGHT_FT : h; /* max(h, 10), as Python picks */
    h = MAX_HEIGHT_FT < h ? MAX_HEIGHT_FT : h; /* min(h, 1000) */
    const double base = 0.177 + 0.000823 * h;
    const double length_uv = h / pow(base, 1.2) * FEET;
    const double sigma_w = 0.1 * wind_at_20ft;
    const double sigma_uv = sigma_w / pow(base, 0.4);
    return (Scales){length_uv, length_uv, h * FEET, sigma_uv, sigma_uv, sigma_w};
}

/* _exp_moments: I_n = ∫₀^dt τⁿ e^{-2aτ} dτ for n = 0, 1, 2 */
static void exp_moments(double a, double dt, double *i0, double *i1, double *i2) {
    const double x = 2.0 * a * dt;
    if (x < SERIES_BELOW) {
        double s0 = 0.0, s1 = 0.0, s2 = 0.0, term = 1.0;
        for (int k = 0; k < SERIES_TERMS; k++) {
            s0 += term / (k + 1);
            s1 += term / (k + 2);
            s2 += term / (k + 3);
            term *= -x / (k + 1);
            if (fabs(term) < 1e-17) break;
        }
        *i0 = s0 * dt;
        *i1 = s1 * pow(dt, 2.0);
        *i2 = s2 * pow(dt, 3.0);
        return;
    }
    const double e = exp(-x);
    *i0 = (1.0 - e) / (2.0 * a);
    *i1 = (1.0 - e * (1.0 + x)) / (4.0 * a * a);
    *i2 = (2.0 - e * (2.0 + 2.0 * x + x * x)) / (8.0 * pow(a, 3.0));
}

/* LateralFilter.output */
static double lateral_output(const double *x) {
    const double t = x[2], a = 1.0 / t;
    return sqrt(t) * (a * a * x[0] + sqrt(3.0) * a * x[1]);
}

/* LateralFilter.advance on x = (x1, x2, T) with lateral_transition inline */
static double lateral_advance(double *x, double time_constant, double dt, double noise1, double noise2) {
    if (time_constant != x[2]) {
        const double ratio = time_constant / x[2];
        x[0] *= pow(ratio, 1.5);
        x[1] *= pow(ratio, 0.5);
        x[2] = time_constant;
    }
    const double a = 1.0 / time_constant;
    double i0, i1, i2;
    exp_moments(a, dt, &i0, &i1, &i2);
    const double e = exp(-a * dt);
    const double e11 = e * (1.0 + a * dt), e12 = e * dt, e21 = -e * a * a * dt, e22 = e * (1.0 - a * dt);
    const double q11 = i2, q12 = i1 - a * i2, q22 = i0 - 2.0 * a * i1 + a * a * i2;
    const double l11 = sqrt(q11);
    const double l21 = q12 / l11;
    const double rest = q22 - l21 * l21;
    const double l22 = sqrt(0.0 > rest ? 0.0 : rest); /* max(rest, 0.0) */
    const double x1 = x[0], x2 = x[1];
    x[0] = e11 * x1 + e12 * x2 + l11 * noise1;
    x[1] = e21 * x1 + e22 * x2 + l21 * noise1 + l22 * noise2;
    return lateral_output(x);
}

/* DrydenTurbulence.step on the filters x (in place) with the DRAWS normal draws n: the velocities (u, v, w),
 * m/s along the turbulence axes, into out. */
static void dryden_step(double *x, const double *n, double height, double airspeed, double dt, double wind_at_20ft,
                        double floor_, double *out) {
    const Scales sc = scales_at(height, wind_at_20ft);
    const double speed = floor_ > airspeed ? floor_ : airspeed; /* max(airspeed, floor) */
    /* LongitudinalFilter.advance */
    const double time_u = sc.length_u / speed;
    const double decay = exp(-dt / time_u);
    x[FILTER_U] = decay * x[FILTER_U] + sqrt(-expm1(-2.0 * dt / time_u)) * n[0];
    out[0] = sc.sigma_u * x[FILTER_U];
    out[1] = sc.sigma_v * lateral_advance(x + FILTER_V1, sc.length_v / speed, dt, n[1], n[2]);
    out[2] = sc.sigma_w * lateral_advance(x + FILTER_W1, sc.length_w / speed, dt, n[3], n[4]);
}

#endif
