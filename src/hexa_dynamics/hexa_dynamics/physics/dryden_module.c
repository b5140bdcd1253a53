/* The Python module `hexa_dynamics_dryden`: one step of the Dryden turbulence of turbulence.py, in C.
 *
 * The arithmetic is dryden_kernels.h's (the reference's, bit for bit; its comment says how); this
 * is the call from Python (`compiled_turbulence`), with its arrays checked.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <string.h>

#include "dryden_kernels.h"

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
    double out[3];
    dryden_step(x, (const double *)noise_view.buf + at, s[0], s[1], s[2], s[3], s[4], out);
    PyBuffer_Release(&noise_view);
    PyBuffer_Release(&filters_view);
    return Py_BuildValue("(ddd)", out[0], out[1], out[2]);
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
    PyObject *result = Py_BuildValue("(ddd)", sc.sigma_u * x[FILTER_U], sc.sigma_v * lateral_output(x + FILTER_V1),
                                     sc.sigma_w * lateral_output(x + FILTER_W1));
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
