/* The Python module `hexa_dynamics_dryden`: one step of the Dryden turbulence of turbulence.py, in C.
 *
 * turbulence.py is the reference and its docstring the derivation; this is the same arithmetic,
 * operation for operation and in the same order (pow where Python writes **, the comparisons
 * Python's max and min make), built without fast-math or fused multiply-adds (setup.py), with the
 * same libm: its results are the reference's bit for bit, which test_compiled_turbulence checks.
 * That is what lets the world and the campaign use it without changing any earlier output.
 *
 * The filters' state is one float64 array of FILTER_SIZE, in the order of FILTER_NAMES:
 *   u        the longitudinal filter's state (σ = 1)
 *   v1, v2   the lateral filter's state; vT its time constant, s
 *   w1, w2   the vertical filter's (also lateral in form); wT its time constant, s
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <math.h>
#include <string.h>

enum { U, V1, V2, VT, W1, W2, WT, FILTER_SIZE };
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

static double *filter_array(PyObject *obj, Py_buffer *view) {
    if (PyObject_GetBuffer(obj, view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | PyBUF_WRITABLE) < 0) return NULL;
    if (view->ndim != 1 || view->itemsize != 8 || !view->format || strcmp(view->format, "d") != 0 ||
        view->shape[0] != FILTER_SIZE) {
        PyBuffer_Release(view);
        PyErr_Format(PyExc_TypeError, "filters must be a writable float64 array of %d", FILTER_SIZE);
        return NULL;
    }
    return (double *)view->buf;
}

static int arguments(const char *function, Py_ssize_t nargs, Py_ssize_t expected) {
    if (nargs == expected) return 0;
    PyErr_Format(PyExc_TypeError, "%s() takes %zd arguments (%zd given)", function, expected, nargs);
    return -1;
}

static int scalars(PyObject *const *args, Py_ssize_t count, double *out) {
    for (Py_ssize_t i = 0; i < count; i++) {
        out[i] = PyFloat_AsDouble(args[i]);
        if (out[i] == -1.0 && PyErr_Occurred()) return -1;
    }
    return 0;
}

PyDoc_STRVAR(step_doc, "step(filters, noise, at, height, airspeed, dt, wind_at_20ft, airspeed_floor) -> (u, v, w)\n--\n\n"
             "DrydenTurbulence.step on `filters` (in place), with the DRAWS normal draws noise[at:at + DRAWS].");

static PyObject *step(PyObject *module, PyObject *const *args, Py_ssize_t nargs) {
    (void)module;
    if (arguments("step", nargs, 8) < 0) return NULL;
    const Py_ssize_t at = PyLong_AsSsize_t(args[2]);
    double s[5]; /* height, airspeed, dt, wind_at_20ft, airspeed_floor */
    if ((at == -1 && PyErr_Occurred()) || scalars(args + 3, 5, s) < 0) return NULL;
    Py_buffer filters_view, noise_view;
    double *x = filter_array(args[0], &filters_view);
    if (!x) return NULL;
    if (PyObject_GetBuffer(args[1], &noise_view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) {
        PyBuffer_Release(&filters_view);
        return NULL;
    }
    const Py_ssize_t drawn = noise_view.ndim == 1 && noise_view.itemsize == 8 && noise_view.format &&
                                     strcmp(noise_view.format, "d") == 0 ? noise_view.shape[0] : -1;
    if (drawn < 0 || at < 0 || at + DRAWS > drawn) {
        PyBuffer_Release(&noise_view);
        PyBuffer_Release(&filters_view);
        PyErr_Format(PyExc_ValueError, "noise must be a float64 array holding %d draws from %zd", DRAWS, at);
        return NULL;
    }
    const double *n = (const double *)noise_view.buf + at;
    const double height = s[0], airspeed = s[1], dt = s[2], wind_at_20ft = s[3], floor_ = s[4];
    const Scales sc = scales_at(height, wind_at_20ft);
    const double speed = floor_ > airspeed ? floor_ : airspeed; /* max(airspeed, floor) */
    /* LongitudinalFilter.advance */
    const double time_u = sc.length_u / speed;
    const double decay = exp(-dt / time_u);
    x[U] = decay * x[U] + sqrt(-expm1(-2.0 * dt / time_u)) * n[0];
    const double u = x[U];
    const double v = lateral_advance(x + V1, sc.length_v / speed, dt, n[1], n[2]);
    const double w = lateral_advance(x + W1, sc.length_w / speed, dt, n[3], n[4]);
    PyBuffer_Release(&noise_view);
    PyBuffer_Release(&filters_view);
    return Py_BuildValue("(ddd)", sc.sigma_u * u, sc.sigma_v * v, sc.sigma_w * w);
}

PyDoc_STRVAR(current_doc, "current(filters, height, wind_at_20ft) -> (u, v, w)\n--\n\n"
             "DrydenTurbulence.current: the velocities where the filters stand, without a step.");

static PyObject *current(PyObject *module, PyObject *const *args, Py_ssize_t nargs) {
    (void)module;
    if (arguments("current", nargs, 3) < 0) return NULL;
    double s[2];
    if (scalars(args + 1, 2, s) < 0) return NULL;
    Py_buffer view;
    double *x = filter_array(args[0], &view);
    if (!x) return NULL;
    const Scales sc = scales_at(s[0], s[1]);
    PyObject *result = Py_BuildValue("(ddd)", sc.sigma_u * x[U], sc.sigma_v * lateral_output(x + V1),
                                     sc.sigma_w * lateral_output(x + W1));
    PyBuffer_Release(&view);
    return result;
}

static PyMethodDef methods[] = {
    {"step", (PyCFunction)(void (*)(void))step, METH_FASTCALL, step_doc},
    {"current", (PyCFunction)(void (*)(void))current, METH_FASTCALL, current_doc},
    {NULL, NULL, 0, NULL},
};

/* A float constant under its own name, for compiled_turbulence to hold against turbulence.py's. */
static int add_float(PyObject *m, const char *name, double value) {
    PyObject *number = PyFloat_FromDouble(value);
    if (!number) return -1;
    const int failed = PyModule_AddObjectRef(m, name, number) < 0;
    Py_DECREF(number);
    return failed ? -1 : 0;
}

static int add_layout(PyObject *m) {
    if (PyModule_AddIntConstant(m, "FILTER_SIZE", FILTER_SIZE) < 0 || PyModule_AddIntConstant(m, "DRAWS", DRAWS) < 0
        || PyModule_AddIntConstant(m, "SERIES_TERMS", SERIES_TERMS) < 0 || add_float(m, "FEET", FEET) < 0
        || add_float(m, "MIN_HEIGHT_FT", MIN_HEIGHT_FT) < 0 || add_float(m, "MAX_HEIGHT_FT", MAX_HEIGHT_FT) < 0
        || add_float(m, "SERIES_BELOW", SERIES_BELOW) < 0)
        return -1;
    PyObject *names = Py_BuildValue("(sssssss)", "u", "v1", "v2", "vT", "w1", "w2", "wT");
    if (!names) return -1;
    const int failed = PyModule_AddObjectRef(m, "FILTER_NAMES", names) < 0;
    Py_DECREF(names);
    return failed ? -1 : 0;
}

static PyModuleDef_Slot slots[] = {
    {Py_mod_exec, add_layout},
    {0, NULL},
};

static struct PyModuleDef module_def = {
    PyModuleDef_HEAD_INIT, .m_name = "hexa_dynamics_dryden",
    .m_doc = "One step of the Dryden turbulence, in C (hexa_dynamics.physics.turbulence is the reference).",
    .m_size = 0, .m_methods = methods, .m_slots = slots,
};

PyMODINIT_FUNC PyInit_hexa_dynamics_dryden(void) { return PyModuleDef_Init(&module_def); }
