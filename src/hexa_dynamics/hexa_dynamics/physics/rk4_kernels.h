/* The RK4 kernels of both attitude models (rk4_kernels.c) and their layout, which the Python
 * module (rk4_module.c) exports by name, so that this file is the one source of it.
 *
 * Frames and layout are the core's: world NED, body FRD, quaternions scalar-first, flat state
 * [x, y, z, vx, vy, vz, <attitude>, p, q, r, w_1 .. w_n]. A kernel reads the vehicle from two
 * float64 arrays: `constants` (HEXA_CONSTANTS, in that order) and `rotors`, one row per rotor
 * (HEXA_ROTOR_COLUMNS), and works in one scratch array of WORK_ROWS rows of the state's size,
 * so a step allocates nothing.
 */
#ifndef HEXA_RK4_KERNELS_H
#define HEXA_RK4_KERNELS_H

#include <stddef.h>

enum { QUATERNION, EULER };
/* What a step returns besides the state; anything but OK sends the step to the Python model,
 * which raises the error it names (or, at the ground, settles the vehicle). */
#define HEXA_STATUSES(X) X(OK) X(NOT_FINITE) X(OUT_OF_BOUNDS) X(GIMBAL_LOCK) X(ON_GROUND)
/* The vehicle's constants: SI units; the bounds are `state`'s, singular_cos the Euler model's |cos θ| limit.
 * The air's (`aerodynamics.Aerodynamics`): body drag per axis, rotor drag, rolling moment, rate damping per
 * axis, and AIR, 1 while the air is modelled (its wind, NED, in work[WIND]) and 0 in still air unmodelled. */
#define HEXA_CONSTANTS(X) X(K_OVER_MASS) X(DRAG_OVER_MASS) X(GRAVITY) X(ROTOR_INERTIA) X(IXX) X(IYY) X(IZZ) \
    X(INV_TAU) X(MAX_SPEED) X(MAX_POSITION) X(MAX_SPEED_LINEAR) X(MAX_BODY_RATE) X(SINGULAR_COS) X(INV_MASS) \
    X(BODY_DRAG_X) X(BODY_DRAG_Y) X(BODY_DRAG_Z) X(ROTOR_DRAG) X(ROLLING_MOMENT) X(DAMPING_X) X(DAMPING_Y) \
    X(DAMPING_Z) X(AIR)
/* Per rotor: its share of thrust (efficiency), roll, pitch and yaw torque per ω², spin sign about
 * z_B (FRD), 1 if its motor has stopped, its hub (FRD, m) and direction (+1 counter-clockwise seen from above). */
#define HEXA_ROTOR_COLUMNS(X) X(EFFICIENCY) X(ROLL) X(PITCH) X(YAW) X(SPIN) X(STOPPED) X(HUB_X) X(HUB_Y) X(HUB_Z) \
    X(DIRECTION)
/* Rows of the work array: the state, the result, RK4's stages, the start of the step kept, the
 * command at the start, middle and end of the step (its first rotor-count entries), and the wind. */
#define HEXA_WORK_ROWS(X) X(Y) X(OUT) X(K1) X(K2) X(K3) X(K4) X(PROBE) X(KEPT) X(U) X(U_MIDDLE) X(U_END) X(WIND)

/* The air `hexa_turbulent_steps` flies in (`wind.WindField`'s, NED, m/s): the mean wind, the turbulence axes'
 * heading (cos, sin: u along the mean wind, horizontally), W20 and the airspeed floor. */
#define HEXA_AIR_FIGURES(X) X(MEAN_NORTH) X(MEAN_EAST) X(MEAN_DOWN) X(AXIS_COS) X(AXIS_SIN) X(WIND_AT_20FT) \
    X(AIRSPEED_FLOOR)

#define HEXA_ENUM_ENTRY(name) name,
enum { HEXA_STATUSES(HEXA_ENUM_ENTRY) };
enum { HEXA_CONSTANTS(HEXA_ENUM_ENTRY) CONSTANT_COUNT };
enum { HEXA_ROTOR_COLUMNS(HEXA_ENUM_ENTRY) ROTOR_COLUMN_COUNT };
enum { HEXA_WORK_ROWS(HEXA_ENUM_ENTRY) WORK_ROWS };
enum { HEXA_AIR_FIGURES(HEXA_ENUM_ENTRY) AIR_FIGURE_COUNT };

/* One vehicle's arrays, as the module checked them. */
typedef struct {
    int kind;             /* QUATERNION or EULER */
    ptrdiff_t rotors;     /* rotor count */
    ptrdiff_t size;       /* state size: 9 + attitude size + rotors */
    const double *c;      /* CONSTANT_COUNT constants */
    const double *rotor;  /* rotors x ROTOR_COLUMN_COUNT, row-major */
    double *work;         /* WORK_ROWS x size, row-major */
} Vehicle;

/* One rotor's command as `clamp_command` limits it: [0, top], and 0 for a stopped motor. */
static inline double hexa_clamped(double u, double top, int stopped) {
    return u < 0.0 || stopped ? 0.0 : (u > top ? top : u);
}

static inline double *hexa_row(const Vehicle *v, int row) { return v->work + row * v->size; }

/* A command schedule: u_i(t) = base_i + Σ_j gains[i, j] sin(frequencies[j] t + phases[j]), clamped. */
typedef struct {
    const double *base;         /* rotors */
    const double *gains;        /* rotors x waves, row-major */
    const double *frequencies;  /* waves, rad/s */
    const double *phases;       /* waves, rad */
    ptrdiff_t waves;
} Schedule;

/* `count` steps from work[Y] under the constant command work[U], the result in work[Y]: the
 * steps taken, and in *status that of the last. Stops before a step that does not end OK,
 * leaving work[Y] at the last good state, so that the caller can replay that step on the
 * Python model. */
ptrdiff_t hexa_steps(const Vehicle *v, double dt, ptrdiff_t count, int ground, int *status);

/* `count` steps from work[Y] (t = 0) under a schedule sampled at each RK4 stage, no ground:
 * the study's fixed-step run (`runs.run_rk4`), step for step; returns as hexa_steps. sines
 * is scratch of s->waves entries. */
ptrdiff_t hexa_scheduled_steps(const Vehicle *v, double dt, ptrdiff_t count, const Schedule *s, double *sines,
                               int *status);

/* `count` steps from work[Y] under the constant command work[U] in a mean wind and Dryden turbulence, as the
 * world takes them in moving air, one at a time: first the air moves on (`WindField.step`: the airspeed
 * against work[WIND], the wind of the step before; the filters stepped on the next DRAWS draws of `noise`,
 * dryden_kernels.h; the new wind into work[WIND]), then the vehicle flies one step in it (the constant AIR
 * must be 1). Returns as hexa_steps; the step that does not end OK has had its air (the filters, its draws
 * and work[WIND] are past it), so that the caller can replay that step alone in that wind. */
/* The Dryden filters' size and the normal draws a step takes (dryden_kernels.h), for the module's checks. */
extern const ptrdiff_t HEXA_FILTER_SIZE, HEXA_DRAWS;

ptrdiff_t hexa_turbulent_steps(const Vehicle *v, double dt, ptrdiff_t count, int ground, const double *air,
                               double *filters, const double *noise, int *status);

#endif
