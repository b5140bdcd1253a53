/* The Python module `hexa_dynamics_rk4`: the RK4 kernels of rk4_kernels.c, called from
 * `compiled_model`, and their layout (rk4_kernels.h) by name.
 *
 * Every call checks its arrays (float64, C-contiguous, shapes that agree) and raises
 * TypeError or ValueError naming the one that does not, so a wrong call cannot write past
 * an array. The arrays are numpy arrays, or anything with the buffer protocol.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <string.h>

#include "rk4_kernels.h"

#define MAX_ARRAYS 8

/* The buffers one call holds, released together. */
typedef struct {
    Py_buffer views[MAX_ARRAYS];
    int held;
} Buffers;

static void release(Buffers *b) {
    while (b->held > 0) PyBuffer_Release(&b->views[--b->held]);
}

/* A shape as text: "(3,)", "(11, 19)", "(n, 6)" (a size < 0: any). */
static void dims(char *text, size_t room, int ndim, Py_ssize_t rows, Py_ssize_t cols) {
    char r[24] = "n", c[24] = "m";
    if (rows >= 0) PyOS_snprintf(r, sizeof r, "%zd", rows);
    if (cols >= 0) PyOS_snprintf(c, sizeof c, "%zd", cols);
    if (ndim == 1) PyOS_snprintf(text, room, "(%s,)", r);
    else if (ndim == 2) PyOS_snprintf(text, room, "(%s, %s)", r, c);
    else PyOS_snprintf(text, room, "(%d dimensions)", ndim);
}

/* A float64, C-contiguous array of ndim dimensions (and, where a size is >= 0, that shape); NULL on error. */
static double *doubles(Buffers *b, PyObject *obj, const char *name, int ndim, Py_ssize_t rows, Py_ssize_t cols,
                       int writable) {
    Py_buffer *view = &b->views[b->held];
    const int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, view, flags) < 0) {
        PyErr_Format(PyExc_TypeError, "%s must be a %sC-contiguous float64 array", name, writable ? "writable " : "");
        return NULL;
    }
    b->held++;
    const char *format = view->format ? view->format : "B";
    const int native = !strcmp(format, "d") || !strcmp(format, "=d") || !strcmp(format, "@d")
                       || (PY_LITTLE_ENDIAN && !strcmp(format, "<d"));
    if (view->itemsize != sizeof(double) || !native) {
        PyErr_Format(PyExc_TypeError, "%s must be a float64 array, got format '%s'", name, format);
        return NULL;
    }
    if (view->ndim != ndim || (rows >= 0 && view->shape[0] != rows) || (ndim == 2 && cols >= 0 && view->shape[1] != cols)) {
        char expected[64], got[64];
        dims(expected, sizeof expected, ndim, rows, cols);
        dims(got, sizeof got, view->ndim, view->ndim > 0 ? view->shape[0] : 0, view->ndim > 1 ? view->shape[1] : 0);
        PyErr_Format(PyExc_ValueError, "%s has shape %s, expected %s", name, got, expected);
        return NULL;
    }
    return (double *)view->buf;
}

/* The vehicle of (kind, constants, rotors, work), its shapes checked against each other; 0 on success. */
static int vehicle_of(Buffers *b, PyObject *kind, PyObject *constants, PyObject *rotors, PyObject *work, Vehicle *v) {
    const long k = PyLong_AsLong(kind);
    if (k == -1 && PyErr_Occurred()) return -1;
    if (k != QUATERNION && k != EULER) {
        PyErr_Format(PyExc_ValueError, "kind must be QUATERNION (%d) or EULER (%d), got %ld", QUATERNION, EULER, k);
        return -1;
    }
    v->kind = (int)k;
    if (!(v->c = doubles(b, constants, "constants", 1, CONSTANT_COUNT, -1, 0))) return -1;
    if (!(v->rotor = doubles(b, rotors, "rotors", 2, -1, ROTOR_COLUMN_COUNT, 0))) return -1;
    v->rotors = b->views[b->held - 1].shape[0];
    v->size = 9 + (v->kind == QUATERNION ? 4 : 3) + v->rotors;
    if (!(v->work = doubles(b, work, "work", 2, WORK_ROWS, v->size, 1))) return -1;
    return 0;
}

/* Copies a sequence of exactly `count` numbers to out; 0 on success. */
static int numbers(PyObject *sequence, const char *name, Py_ssize_t count, double *out) {
    PyObject *fast = PySequence_Fast(sequence, name);
    if (!fast) return -1;
    const Py_ssize_t n = PySequence_Fast_GET_SIZE(fast);
    if (n != count) {
        PyErr_Format(PyExc_ValueError, "%s must have %zd values, got %zd", name, count, n);
        Py_DECREF(fast);
        return -1;
    }
    PyObject **items = PySequence_Fast_ITEMS(fast);
    for (Py_ssize_t i = 0; i < n; i++) {
        out[i] = PyFloat_AsDouble(items[i]);
        if (out[i] == -1.0 && PyErr_Occurred()) {
            Py_DECREF(fast);
            return -1;
        }
    }
    Py_DECREF(fast);
    return 0;
}

static int arguments(const char *function, Py_ssize_t nargs, Py_ssize_t expected) {
    if (nargs == expected) return 0;
    PyErr_Format(PyExc_TypeError, "%s() takes %zd arguments (%zd given)", function, expected, nargs);
    return -1;
}

PyDoc_STRVAR(load_state_doc, "load_state(position, velocity, attitude, angular_velocity, rotor_speeds, work)\n--\n\n"
             "A state's sequences, in the flat layout, into work[Y].");

static PyObject *load_state(PyObject *module, PyObject *const *args, Py_ssize_t nargs) {
    (void)module;
    if (arguments("load_state", nargs, 6) < 0) return NULL;
    Buffers b = {.held = 0};
    double *work = doubles(&b, args[5], "work", 2, WORK_ROWS, -1, 1);
    if (!work) goto fail;
    const Py_ssize_t size = b.views[0].shape[1];
    static const char *const names[] = {"position", "velocity", "attitude", "angular_velocity"};
    const Py_ssize_t attitude = PyObject_Length(args[2]);
    if (attitude != 3 && attitude != 4) {
        if (!PyErr_Occurred()) PyErr_Format(PyExc_ValueError, "attitude must have 3 or 4 values, got %zd", attitude);
        goto fail;
    }
    const Py_ssize_t sizes[] = {3, 3, attitude, 3, size - 9 - attitude};
    Py_ssize_t at = 0;
    for (int part = 0; part < 5; part++) {
        if (sizes[part] < 1 || numbers(args[part], part < 4 ? names[part] : "rotor_speeds", sizes[part], work + at) < 0)
            goto fail;
        at += sizes[part];
    }
    release(&b);
    Py_RETURN_NONE;
fail:
    if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "work is too small for this state");
    release(&b);
    return NULL;
}

PyDoc_STRVAR(load_command_doc, "load_command(command, constants, rotors, work)\n--\n\n"
             "The command, clamped as `clamp_command` does (stopped motors to 0), into work[U].");

static PyObject *load_command(PyObject *module, PyObject *const *args, Py_ssize_t nargs) {
    (void)module;
    if (arguments("load_command", nargs, 4) < 0) return NULL;
    Buffers b = {.held = 0};
    const double *c = doubles(&b, args[1], "constants", 1, CONSTANT_COUNT, -1, 0);
    const double *rotor = c ? doubles(&b, args[2], "rotors", 2, -1, ROTOR_COLUMN_COUNT, 0) : NULL;
    const Py_ssize_t n = rotor ? b.views[1].shape[0] : 0;
    double *work = rotor ? doubles(&b, args[3], "work", 2, WORK_ROWS, -1, 1) : NULL;
    if (!work || b.views[2].shape[1] < n) {
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "work is narrower than the rotor count");
        release(&b);
        return NULL;
    }
    double *u = work + U * b.views[2].shape[1];
    if (numbers(args[0], "command", n, u) < 0) {
        release(&b);
        return NULL;
    }
    for (Py_ssize_t i = 0; i < n; i++) u[i] = hexa_clamped(u[i], c[MAX_SPEED], rotor[i * ROTOR_COLUMN_COUNT + STOPPED] != 0.0);
    release(&b);
    Py_RETURN_NONE;
}

static PyObject *taken_and_status(ptrdiff_t taken, int status) { return Py_BuildValue("(ni)", (Py_ssize_t)taken, status); }

static int step_scalars(PyObject *dt_obj, PyObject *count_obj, double *dt, ptrdiff_t *count) {
    *dt = PyFloat_AsDouble(dt_obj);
    if (*dt == -1.0 && PyErr_Occurred()) return -1;
    *count = PyLong_AsSsize_t(count_obj);
    if (*count == -1 && PyErr_Occurred()) return -1;
    if (*count < 0) {
        PyErr_Format(PyExc_ValueError, "count must be >= 0, got %zd", (Py_ssize_t)*count);
        return -1;
    }
    return 0;
}

PyDoc_STRVAR(steps_doc, "steps(kind, dt, count, constants, rotors, ground, work) -> (taken, status)\n--\n\n"
             "`count` steps from work[Y] under the constant command work[U], the result in work[Y]. Stops before a\n"
             "step that does not end OK, leaving work[Y] at the last good state.");

/* The vehicle of `steps` and `step_state` (kind, constants, rotors, work) and their ground flag: 0 or 1, or -1
   with the error set and b released. */
static int grounded_vehicle(Buffers *b, PyObject *kind, PyObject *constants, PyObject *rotors, PyObject *ground,
                            PyObject *work, Vehicle *v) {
    const int on_ground = vehicle_of(b, kind, constants, rotors, work, v) < 0 ? -1 : PyObject_IsTrue(ground);
    if (on_ground < 0) release(b);
    return on_ground;
}

static PyObject *steps(PyObject *module, PyObject *const *args, Py_ssize_t nargs) {
    (void)module;
    if (arguments("steps", nargs, 7) < 0) return NULL;
    Buffers b = {.held = 0};
    Vehicle v;
    double dt;
    ptrdiff_t count;
    const int ground = grounded_vehicle(&b, args[0], args[3], args[4], args[5], args[6], &v);
    if (ground < 0) return NULL;
    if (step_scalars(args[1], args[2], &dt, &count) < 0) {
        release(&b);
        return NULL;
    }
    int status;
    const ptrdiff_t taken = hexa_steps(&v, dt, count, ground, &status);
    release(&b);
    return taken_and_status(taken, status);
}

PyDoc_STRVAR(scheduled_steps_doc,
             "scheduled_steps(kind, dt, count, base, gains, frequencies, phases, constants, rotors, work)"
             " -> (taken, status)\n--\n\n"
             "`count` steps from work[Y] (t = 0) under a command schedule sampled at each RK4 stage, no ground:\n"
             "the study's fixed-step run (`runs.run_rk4`), step for step. Returns as `steps`.");

static PyObject *scheduled_steps(PyObject *module, PyObject *const *args, Py_ssize_t nargs) {
    (void)module;
    if (arguments("scheduled_steps", nargs, 10) < 0) return NULL;
    Buffers b = {.held = 0};
    Vehicle v;
    Schedule s;
    double dt, *sines = NULL;
    ptrdiff_t count;
    if (vehicle_of(&b, args[0], args[7], args[8], args[9], &v) < 0 || step_scalars(args[1], args[2], &dt, &count) < 0
        || !(s.frequencies = doubles(&b, args[5], "frequencies", 1, -1, -1, 0)))
        goto fail;
    s.waves = b.views[b.held - 1].shape[0];
    if (!(s.phases = doubles(&b, args[6], "phases", 1, s.waves, -1, 0))
        || !(s.base = doubles(&b, args[3], "base", 1, v.rotors, -1, 0))
        || !(s.gains = doubles(&b, args[4], "gains", 2, v.rotors, s.waves, 0)))
        goto fail;
    if (!(sines = PyMem_Malloc((size_t)(s.waves > 0 ? s.waves : 1) * sizeof(double)))) {
        PyErr_NoMemory();
        goto fail;
    }
    int status;
    ptrdiff_t taken;
    Py_BEGIN_ALLOW_THREADS  /* a run of the study is seconds long: let other threads (and signals' handlers) on */
    taken = hexa_scheduled_steps(&v, dt, count, &s, sines, &status);
    Py_END_ALLOW_THREADS
    PyMem_Free(sines);
    release(&b);
    return taken_and_status(taken, status);
fail:
    release(&b);
    return NULL;
}

PyDoc_STRVAR(state_parts_doc, "state_parts(work, row, attitude) -> (position, velocity, attitude, angular_velocity, "
             "rotor_speeds)\n--\n\n"
             "work[row] in the flat layout, `attitude` coordinates wide (3 or 4), as the five tuples of a VehicleState:\n"
             "what `from_flat(work[row].tolist())` makes, the same floats, without the list and its slices.");

static PyObject *tuple_of(const double *values, Py_ssize_t count) {
    PyObject *tuple = PyTuple_New(count);
    for (Py_ssize_t i = 0; tuple && i < count; i++) {
        PyObject *value = PyFloat_FromDouble(values[i]);
        if (!value) {
            Py_DECREF(tuple);
            return NULL;
        }
        PyTuple_SET_ITEM(tuple, i, value);
    }
    return tuple;
}

/* The five tuples of the flat state y (size values, `attitude` of them attitude coordinates). */
static PyObject *parts_of(const double *y, Py_ssize_t size, Py_ssize_t attitude) {
    const Py_ssize_t at[] = {0, 3, 6, 6 + attitude, 9 + attitude, size};
    PyObject *parts = PyTuple_New(5);
    for (int part = 0; parts && part < 5; part++) {
        PyObject *tuple = tuple_of(y + at[part], at[part + 1] - at[part]);
        if (!tuple) Py_CLEAR(parts);
        else PyTuple_SET_ITEM(parts, part, tuple);
    }
    return parts;
}

static int attitude_size(PyObject *obj, Py_ssize_t *attitude) {
    *attitude = PyLong_AsSsize_t(obj);
    if (*attitude == -1 && PyErr_Occurred()) return -1;
    if (*attitude != 3 && *attitude != 4) {
        PyErr_Format(PyExc_ValueError, "attitude must be 3 or 4 coordinates, got %zd", *attitude);
        return -1;
    }
    return 0;
}

static PyObject *state_parts(PyObject *module, PyObject *const *args, Py_ssize_t nargs) {
    (void)module;
    if (arguments("state_parts", nargs, 3) < 0) return NULL;
    Py_ssize_t attitude;
    const Py_ssize_t row = PyLong_AsSsize_t(args[1]);
    if ((row == -1 && PyErr_Occurred()) || attitude_size(args[2], &attitude) < 0) return NULL;
    if (row < 0 || row >= WORK_ROWS) {
        PyErr_Format(PyExc_ValueError, "row must be in [0, %d), got %zd", WORK_ROWS, row);
        return NULL;
    }
    Buffers b = {.held = 0};
    const double *work = doubles(&b, args[0], "work", 2, WORK_ROWS, -1, 0);
    const Py_ssize_t size = work ? b.views[0].shape[1] : 0;
    if (work && size < 9 + attitude + 1)
        PyErr_Format(PyExc_ValueError, "work rows of %zd values hold no state with %zd attitude coordinates", size,
                     attitude);
    PyObject *parts = PyErr_Occurred() ? NULL : parts_of(work + row * size, size, attitude);
    release(&b);
    return parts;
}

/* A VehicleState made here as state_from_parts makes one (object.__new__, then each slot's setter), from work
 * row y: layout is state.STATE_LAYOUT, (the class, its six slot descriptors in state_from_parts's order),
 * which layout_checked has looked at; the five tuples of y, and on_ground False. NULL with the error set. */
static int layout_checked(PyObject *layout) {
    PyObject *type = PyTuple_Check(layout) && PyTuple_GET_SIZE(layout) == 2 ? PyTuple_GET_ITEM(layout, 0) : NULL;
    PyObject *slots = type ? PyTuple_GET_ITEM(layout, 1) : NULL;
    int good = type && PyType_Check(type) && PyTuple_Check(slots) && PyTuple_GET_SIZE(slots) == 6;
    for (Py_ssize_t i = 0; good && i < 6; i++) good = Py_TYPE(PyTuple_GET_ITEM(slots, i))->tp_descr_set != NULL;
    if (good) return 0;
    PyErr_SetString(PyExc_TypeError, "layout must be (the state class, its 6 slot descriptors): state.STATE_LAYOUT");
    return -1;
}

static PyObject *state_of(PyObject *layout, const double *y, Py_ssize_t size, Py_ssize_t attitude) {
    PyTypeObject *type = (PyTypeObject *)PyTuple_GET_ITEM(layout, 0);
    PyObject *slots = PyTuple_GET_ITEM(layout, 1), *state = type->tp_alloc(type, 0);
    const Py_ssize_t at[] = {0, 3, 6, 6 + attitude, 9 + attitude, size};
    for (int part = 0; state && part < 6; part++) {
        PyObject *slot = PyTuple_GET_ITEM(slots, part);
        PyObject *value = part < 5 ? tuple_of(y + at[part], at[part + 1] - at[part]) : Py_NewRef(Py_False);
        if (!value || Py_TYPE(slot)->tp_descr_set(slot, state, value) < 0) Py_CLEAR(state);
        Py_XDECREF(value);
    }
    return state;
}

PyDoc_STRVAR(step_state_doc, "step_state(kind, dt, constants, rotors, ground, work, layout) -> state or None\n--\n\n"
             "One step as `steps` takes it; when it ends OK, the state after it, made as state_from_parts makes one\n"
             "(layout: state.STATE_LAYOUT), else None (work[Y] still the state before). `model.step`'s usual case in\n"
             "one call.");

static PyObject *step_state(PyObject *module, PyObject *const *args, Py_ssize_t nargs) {
    (void)module;
    if (arguments("step_state", nargs, 7) < 0) return NULL;
    Buffers b = {.held = 0};
    Vehicle v;
    const int ground = grounded_vehicle(&b, args[0], args[2], args[3], args[4], args[5], &v);
    if (ground < 0) return NULL;
    const double dt = PyFloat_AsDouble(args[1]);
    if ((dt == -1.0 && PyErr_Occurred()) || layout_checked(args[6]) < 0) {
        release(&b);
        return NULL;
    }
    int status;
    hexa_steps(&v, dt, 1, ground, &status);
    PyObject *state = status == OK ? state_of(args[6], v.work + Y * v.size, v.size, v.size - 9 - v.rotors)
                                   : Py_NewRef(Py_None);
    release(&b);
    return state;
}

PyDoc_STRVAR(turbulent_steps_doc,
             "turbulent_steps(kind, dt, count, constants, rotors, ground, work, air, filters, noise, at)"
             " -> (taken, status)\n--\n\n"
             "`count` steps as `steps` takes them, each after the air's own step in a mean wind and Dryden turbulence,\n"
             "as the world flies moving air: `air` the figures AIR_FIGURES names, `filters` the turbulence's state\n"
             "(stepped in place), noise[at:] its draws (DRAWS a step). work[WIND] holds the wind of the step before,\n"
             "and after the call that of the last step whose air was taken (the one that did not end OK included).\n"
             "constants[AIR] must be 1.");

static PyObject *turbulent_steps(PyObject *module, PyObject *const *args, Py_ssize_t nargs) {
    (void)module;
    if (arguments("turbulent_steps", nargs, 11) < 0) return NULL;
    Buffers b = {.held = 0};
    Vehicle v;
    double dt, *filters;
    const double *air, *noise;
    ptrdiff_t count;
    const int ground = grounded_vehicle(&b, args[0], args[3], args[4], args[5], args[6], &v);
    if (ground < 0) return NULL;
    if (step_scalars(args[1], args[2], &dt, &count) < 0
        || !(air = doubles(&b, args[7], "air", 1, AIR_FIGURE_COUNT, -1, 0))
        || !(filters = doubles(&b, args[8], "filters", 1, HEXA_FILTER_SIZE, -1, 1))
        || !(noise = doubles(&b, args[9], "noise", 1, -1, -1, 0)))
        goto fail;
    const Py_ssize_t drawn = b.views[b.held - 1].shape[0], at = PyLong_AsSsize_t(args[10]);
    if (at == -1 && PyErr_Occurred()) goto fail;
    if (at < 0 || at > drawn || (drawn - at) / HEXA_DRAWS < count) {
        PyErr_Format(PyExc_ValueError, "noise holds %zd draws from %zd: fewer than %zd steps take (%zd a step)",
                     drawn - at, at, (Py_ssize_t)count, (Py_ssize_t)HEXA_DRAWS);
        goto fail;
    }
    if (v.c[AIR] != 1.0) {
        PyErr_SetString(PyExc_ValueError, "constants[AIR] must be 1: turbulent_steps models the air");
        goto fail;
    }
    int status;
    const ptrdiff_t taken = hexa_turbulent_steps(&v, dt, count, ground, air, filters, noise + at, &status);
    release(&b);
    return taken_and_status(taken, status);
fail:
    release(&b);
    return NULL;
}

static PyMethodDef methods[] = {
    {"load_state", (PyCFunction)(void (*)(void))load_state, METH_FASTCALL, load_state_doc},
    {"load_command", (PyCFunction)(void (*)(void))load_command, METH_FASTCALL, load_command_doc},
    {"steps", (PyCFunction)(void (*)(void))steps, METH_FASTCALL, steps_doc},
    {"scheduled_steps", (PyCFunction)(void (*)(void))scheduled_steps, METH_FASTCALL, scheduled_steps_doc},
    {"state_parts", (PyCFunction)(void (*)(void))state_parts, METH_FASTCALL, state_parts_doc},
    {"step_state", (PyCFunction)(void (*)(void))step_state, METH_FASTCALL, step_state_doc},
    {"turbulent_steps", (PyCFunction)(void (*)(void))turbulent_steps, METH_FASTCALL, turbulent_steps_doc},
    {NULL, NULL, 0, NULL},
};

/* A tuple of `count` names, under `attribute`; 0 on success. */
static int add_names(PyObject *m, const char *attribute, const char *const *names, int count) {
    PyObject *tuple = PyTuple_New(count);
    int failed = !tuple;
    for (int i = 0; !failed && i < count; i++) {
        PyObject *name = PyUnicode_FromString(names[i]);
        failed = !name || PyTuple_SetItem(tuple, i, name) < 0;
    }
    if (!failed) failed = PyModule_AddObjectRef(m, attribute, tuple) < 0;
    Py_XDECREF(tuple);
    return failed ? -1 : 0;
}

/* The layout by name: integer constants, and the names of `constants`' entries, `rotors`' columns and `air`'s
   figures in order. */
static int add_layout(PyObject *m) {
#define HEXA_ADD_INT(name) if (PyModule_AddIntConstant(m, #name, name) < 0) return -1;
    HEXA_STATUSES(HEXA_ADD_INT)
    HEXA_WORK_ROWS(HEXA_ADD_INT)
    HEXA_ADD_INT(QUATERNION)
    HEXA_ADD_INT(EULER)
    HEXA_ADD_INT(WORK_ROWS)
#if defined(__clang__)
#define HEXA_COMPILER __VERSION__
#elif defined(__GNUC__)
#define HEXA_COMPILER "gcc " __VERSION__
#else
#define HEXA_COMPILER "an unknown compiler"
#endif
    if (PyModule_AddStringConstant(m, "COMPILER", HEXA_COMPILER) < 0) return -1; /* the benchmarks print it */
#define HEXA_NAME(name) #name,
    static const char *const constant_names[] = {HEXA_CONSTANTS(HEXA_NAME)};
    static const char *const column_names[] = {HEXA_ROTOR_COLUMNS(HEXA_NAME)};
    static const char *const air_names[] = {HEXA_AIR_FIGURES(HEXA_NAME)};
    if (PyModule_AddIntConstant(m, "DRAWS", HEXA_DRAWS) < 0 || PyModule_AddIntConstant(m, "FILTER_SIZE", HEXA_FILTER_SIZE) < 0
        || add_names(m, "CONSTANTS", constant_names, CONSTANT_COUNT) < 0
        || add_names(m, "ROTOR_COLUMNS", column_names, ROTOR_COLUMN_COUNT) < 0
        || add_names(m, "AIR_FIGURES", air_names, AIR_FIGURE_COUNT) < 0)
        return -1;
    return 0;
}

static PyModuleDef_Slot slots[] = {
    {Py_mod_exec, add_layout},
    {0, NULL},
};

static struct PyModuleDef module_def = {
    PyModuleDef_HEAD_INIT, .m_name = "hexa_dynamics_rk4",
    .m_doc = "The RK4 kernels of both attitude models, in C (hexa_dynamics.physics.compiled documents them).",
    .m_size = 0, .m_methods = methods, .m_slots = slots,
};

PyMODINIT_FUNC PyInit_hexa_dynamics_rk4(void) { return PyModuleDef_Init(&module_def); }
