/*
 * The yaw stepper's history scheme in C: run_history(stepper, sp, cmd, n) takes up to n steps of
 * mavsail/model/stepper_history.py's run_history_py on the stepper's own state and ring lists, and stops
 * before the first step that must draw noise (the numpy generator stays in Python, which takes that step).
 * It returns the number of steps taken.
 *
 * The same numbers, bit for bit. Every double operation below is the one the Python code does, on the same
 * operands, in the same order (a + b + c is (a + b) + c in both languages), and each one rounds to double
 * exactly as a Python float operation does, because:
 *   - the build passes -ffp-contract=off: otherwise the compiler may fuse a * b + c into one fused
 *     multiply-add (one rounding instead of two) where the machine has one (aarch64, x86-64 with FMA);
 *   - no -ffast-math (or any of its parts): no reassociation, no reciprocal for a division, NaN compares
 *     kept (the cached stage sine relies on NaN == x being false);
 *   - on x86-64 doubles are computed in SSE registers (no x87 extended precision);
 *   - sin() is the C library's, the very function math.sin calls; the degree constant comes from Python.
 * tests/model/test_stepper_core.py compares the two cores on random models, float.hex for float.hex.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>

#define N_CONSTS 33 /* stepper_history.CONSTS_FIELDS */

typedef struct {
    double dt, t0;
    Py_ssize_t size;
    PyObject *ry, *rr, *fyl, *frl, *fyr, *frr;
    Py_ssize_t pa1, pb1, pa2, pb2;
    double wa1, wfa1, wb1, wfb1, wa2, wfa2, wb2, wfb2;
    double accel, damp, h6;
    long mode;
    double gp, gd, gi, lim, ilim, noise_std;
    int sensor;
    double deg;
} Consts;

/* the stepper's slots this reads and writes (interned at import) */
enum { A_CONSTS, A_K, A_Y, A_R, A_RUDDER, A_INTEGRAL, A_YL0, A_RL0, A_RA_LAST, A_A_LAST, A_NOISE,
       A_NOISE_NEXT_T, N_ATTRS };
static const char *attr_names[N_ATTRS] = {
    "_history_consts", "_k", "_y", "_r", "_rudder", "_integral", "_yl0", "_rl0", "_ra_last", "_a_last",
    "_noise", "_noise_next_t"};
static PyObject *attrs[N_ATTRS];

static int get_double(PyObject *o, double *out) {
    if (PyFloat_CheckExact(o)) {
        *out = PyFloat_AS_DOUBLE(o);
        return 0;
    }
    *out = PyFloat_AsDouble(o);
    return (*out == -1.0 && PyErr_Occurred()) ? -1 : 0;
}

static int get_ring(PyObject *o, Py_ssize_t size, PyObject **out) {
    if (!PyList_CheckExact(o) || PyList_GET_SIZE(o) != size) {
        PyErr_SetString(PyExc_ValueError, "_stepcore: a ring is not a list of the ring's size");
        return -1;
    }
    *out = o;
    return 0;
}

static int get_offset(PyObject *o, Py_ssize_t size, Py_ssize_t *out) {
    *out = PyLong_AsSsize_t(o);
    if (*out == -1 && PyErr_Occurred()) return -1;
    if (*out < -size || *out > 0) {
        PyErr_SetString(PyExc_ValueError, "_stepcore: a lag offset outside the ring");
        return -1;
    }
    return 0;
}

/* the constants of the last tuple read, which stays alive (and, a tuple, unchanged) while held here */
static PyObject *cached_tup = NULL;
static Consts cached;

static int parse_consts(PyObject *tup, Consts *c) {
    if (!PyTuple_CheckExact(tup) || PyTuple_GET_SIZE(tup) != N_CONSTS) {
        PyErr_SetString(PyExc_TypeError, "_stepcore: _history_consts is not the tuple of CONSTS_FIELDS");
        return -1;
    }
    PyObject **it = &PyTuple_GET_ITEM(tup, 0);
    c->size = PyLong_AsSsize_t(it[2]);
    if (c->size == -1 && PyErr_Occurred()) return -1;
    if (c->size < 1) {
        PyErr_SetString(PyExc_ValueError, "_stepcore: an empty ring");
        return -1;
    }
    long mode = PyLong_AsLong(it[24]);
    if (mode == -1 && PyErr_Occurred()) return -1;
    c->mode = mode;
    c->sensor = PyObject_IsTrue(it[31]);
    if (c->sensor < 0) return -1;
    if (get_double(it[0], &c->dt) || get_double(it[1], &c->t0)
        || get_ring(it[3], c->size, &c->ry) || get_ring(it[4], c->size, &c->rr)
        || get_ring(it[5], c->size, &c->fyl) || get_ring(it[6], c->size, &c->frl)
        || get_ring(it[7], c->size, &c->fyr) || get_ring(it[8], c->size, &c->frr)
        || get_offset(it[9], c->size, &c->pa1) || get_offset(it[10], c->size, &c->pb1)
        || get_double(it[11], &c->wa1) || get_double(it[12], &c->wfa1)
        || get_double(it[13], &c->wb1) || get_double(it[14], &c->wfb1)
        || get_offset(it[15], c->size, &c->pa2) || get_offset(it[16], c->size, &c->pb2)
        || get_double(it[17], &c->wa2) || get_double(it[18], &c->wfa2)
        || get_double(it[19], &c->wb2) || get_double(it[20], &c->wfb2)
        || get_double(it[21], &c->accel) || get_double(it[22], &c->damp) || get_double(it[23], &c->h6)
        || get_double(it[25], &c->gp) || get_double(it[26], &c->gd) || get_double(it[27], &c->gi)
        || get_double(it[28], &c->lim) || get_double(it[29], &c->ilim)
        || get_double(it[30], &c->noise_std) || get_double(it[32], &c->deg))
        return -1;
    return 0;
}

/* the stepper's constants: parsed once per tuple (a stepper makes a new one whenever they change) */
static int read_consts(PyObject *tup, Consts *c) {
    if (tup != cached_tup) {
        Consts fresh;
        if (parse_consts(tup, &fresh)) return -1;
        Py_INCREF(tup);
        Py_XSETREF(cached_tup, tup);
        cached = fresh;
    }
    *c = cached;
    return 0;
}

/* the lists are the stepper's and can change length between runs (or in a __float__ that reading the state
 * ran); the loop indexes them unchecked, so this is checked last before it */
static int check_rings(Consts *c) {
    return get_ring(c->ry, c->size, &c->ry) || get_ring(c->rr, c->size, &c->rr)
           || get_ring(c->fyl, c->size, &c->fyl) || get_ring(c->frl, c->size, &c->frl)
           || get_ring(c->fyr, c->size, &c->fyr) || get_ring(c->frr, c->size, &c->frr);
}

/* a ring's item as a double; sets *err on anything but a float. No __float__ is called: Python code run
 * here could resize or refill the rings under the borrowed pointers and indices this loop holds */
static inline double item(PyObject *list, Py_ssize_t i, int *err) {
    PyObject *o = PyList_GET_ITEM(list, i);
    if (PyFloat_Check(o)) return PyFloat_AS_DOUBLE(o);
    if (!*err)
        PyErr_Format(PyExc_TypeError, "_stepcore: a ring holds a %.100s, not a float", Py_TYPE(o)->tp_name);
    *err = 1;
    return 0.0;
}

/* *grave keeps the replaced items that are not exact floats (numpy's float64 from a model of numpy
 * scalars, a float subclass) until the run ends: freeing one could run Python code (a __del__, a weakref
 * callback) in the middle of the loop */
static inline int put(PyObject *list, Py_ssize_t i, double v, PyObject **grave) {
    PyObject *old = PyList_GET_ITEM(list, i);
    if (!PyFloat_CheckExact(old)) {
        if (*grave == NULL && (*grave = PyList_New(0)) == NULL) return -1;
        if (PyList_Append(*grave, old)) return -1;
    }
    PyObject *o = PyFloat_FromDouble(v);
    if (o == NULL) return -1;
    PyList_SET_ITEM(list, i, o);
    Py_DECREF(old); /* an exact float, or one the grave holds: no Python code runs */
    return 0;
}

/* the lagged (heading, rate) of a plan: y[a] wa + f_right[a] wfa + y[b] wb + f_left[b] wfb, Python's order */
static inline void lag(const Consts *c, Py_ssize_t base, Py_ssize_t pa, Py_ssize_t pb, double wa, double wfa,
                       double wb, double wfb, double *yl, double *rl, int *err) {
    Py_ssize_t a = base + pa, b = base + pb;
    if (a < 0) a += c->size; /* Python's negative index */
    if (b < 0) b += c->size;
    *yl = item(c->ry, a, err) * wa + item(c->fyr, a, err) * wfa + item(c->ry, b, err) * wb
          + item(c->fyl, b, err) * wfb;
    *rl = item(c->rr, a, err) * wa + item(c->frr, a, err) * wfa + item(c->rr, b, err) * wb
          + item(c->frl, b, err) * wfb;
}

static inline double law(const Consts *c, double e, double x) {
    if (c->mode == 1) {
        double m = fabs(e + x);
        return (e > 0.0 ? c->gp : (e < 0.0 ? -c->gp : 0.0)) * (m > c->lim ? c->lim : m);
    }
    double ra = c->gp * (e + x);
    if (c->mode == 2) ra = ra > c->lim ? c->lim : (ra < -c->lim ? -c->lim : ra);
    return ra;
}

/* the mutable state of one run, written back to the stepper when the run ends */
typedef struct {
    long long k;
    double y, r, rudder, integral, yl0, rl0, ra_last, a_last;
} State;

/* one step (run_history_py's loop body, for a step without a noise draw); -1 on error */
static int step(const Consts *c, State *s, double sp, int held, double cmd, double a_held, double noise,
                PyObject **grave) {
    int err = 0;
    Py_ssize_t base = (Py_ssize_t)(s->k % c->size);
    double ylh, rlh, yl1, rl1, a0, ah, a1, ra0, ie0 = 0.0;
    lag(c, base, c->pa1, c->pb1, c->wa1, c->wfa1, c->wb1, c->wfb1, &ylh, &rlh, &err);
    lag(c, base, c->pa2, c->pb2, c->wa2, c->wfa2, c->wb2, c->wfb2, &yl1, &rl1, &err);
    if (err) return -1;
    if (!held) {
        double iz = c->gi * s->integral;
        double e0 = sp - s->yl0 - c->gd * s->rl0 + iz;
        double eh = sp - ylh - c->gd * rlh + iz;
        double e1 = sp - yl1 - c->gd * rl1 + iz;
        double x = c->noise_std == 0.0 ? 0.0 : noise;
        ie0 = sp - s->yl0;
        ra0 = law(c, e0, x);
        double ra_h = law(c, eh, x), ra1 = law(c, e1, x);
        a0 = s->ra_last == ra0 ? s->a_last : c->accel * sin(ra0 * c->deg);
        ah = c->accel * sin(ra_h * c->deg);
        a1 = c->accel * sin(ra1 * c->deg);
        s->ra_last = ra1;
        s->a_last = a1;
    } else {
        ra0 = cmd;
        a0 = ah = a1 = a_held;
        s->ra_last = NAN;
    }
    double y = s->y, r = s->r, dt = c->dt, damp = c->damp, y_new, r_new, fy0, fr0, fy1, fr1;
    if (c->sensor) { /* stepper_history.rk4_sensor */
        double h6 = dt / 6.0;
        double k1r = a0 - damp * r;
        double k2y = r + 0.5 * dt * k1r;
        double k2r = ah - damp * k2y;
        double k3y = r + 0.5 * dt * k2r;
        double k3r = ah - damp * k3y;
        double k4y = r + dt * k3r;
        double k4r = a1 - damp * k4y;
        y_new = y + h6 * (r + 2.0 * (k2y + k3y) + k4y);
        r_new = r + h6 * (k1r + 2.0 * (k2r + k3r) + k4r);
        fy0 = r, fr0 = k1r, fy1 = r_new, fr1 = a1 - damp * r_new;
    } else {
        double k1r = a0 - damp * s->rl0;
        double k4r = a1 - damp * rl1;
        y_new = y + c->h6 * (s->rl0 + 4.0 * rlh + rl1);
        r_new = r + c->h6 * (k1r + 4.0 * (ah - damp * rlh) + k4r);
        fy0 = s->rl0, fr0 = k1r, fy1 = rl1, fr1 = k4r;
    }
    Py_ssize_t s1 = base + 1 == c->size ? 0 : base + 1;
    if (put(c->fyr, base, fy0, grave) || put(c->frr, base, fr0, grave) || put(c->ry, s1, y_new, grave)
        || put(c->rr, s1, r_new, grave) || put(c->fyl, s1, fy1, grave) || put(c->frl, s1, fr1, grave))
        return -1;
    s->y = y_new, s->r = r_new, s->yl0 = yl1, s->rl0 = rl1, s->rudder = ra0;
    if (c->gi != 0.0) {
        double z = s->integral + ie0 * dt;
        s->integral = z > c->ilim ? c->ilim : (z < -c->ilim ? -c->ilim : z);
    }
    return 0;
}

static int get_attr_double(PyObject *st, int which, double *out) {
    PyObject *o = PyObject_GetAttr(st, attrs[which]);
    if (o == NULL) return -1;
    int rc = get_double(o, out);
    Py_DECREF(o);
    return rc;
}

static int set_attr_double(PyObject *st, int which, double v) {
    PyObject *o = PyFloat_FromDouble(v);
    if (o == NULL) return -1;
    int rc = PyObject_SetAttr(st, attrs[which], o);
    Py_DECREF(o);
    return rc;
}

static int read_state(PyObject *st, State *s, double *noise, double *noise_next_t) {
    PyObject *k = PyObject_GetAttr(st, attrs[A_K]);
    if (k == NULL) return -1;
    s->k = PyLong_AsLongLong(k);
    Py_DECREF(k);
    if (s->k == -1 && PyErr_Occurred()) return -1;
    if (s->k < 0) {
        PyErr_SetString(PyExc_ValueError, "_stepcore: a negative step count");
        return -1;
    }
    return get_attr_double(st, A_Y, &s->y) || get_attr_double(st, A_R, &s->r)
           || get_attr_double(st, A_RUDDER, &s->rudder) || get_attr_double(st, A_INTEGRAL, &s->integral)
           || get_attr_double(st, A_YL0, &s->yl0) || get_attr_double(st, A_RL0, &s->rl0)
           || get_attr_double(st, A_RA_LAST, &s->ra_last) || get_attr_double(st, A_A_LAST, &s->a_last)
           || get_attr_double(st, A_NOISE, noise) || get_attr_double(st, A_NOISE_NEXT_T, noise_next_t)
               ? -1 : 0;
}

static int write_state(PyObject *st, const State *s) {
    PyObject *k = PyLong_FromLongLong(s->k);
    if (k == NULL) return -1;
    int rc = PyObject_SetAttr(st, attrs[A_K], k);
    Py_DECREF(k);
    if (rc) return -1;
    return set_attr_double(st, A_Y, s->y) || set_attr_double(st, A_R, s->r)
           || set_attr_double(st, A_RUDDER, s->rudder) || set_attr_double(st, A_INTEGRAL, s->integral)
           || set_attr_double(st, A_YL0, s->yl0) || set_attr_double(st, A_RL0, s->rl0)
           || set_attr_double(st, A_RA_LAST, s->ra_last) || set_attr_double(st, A_A_LAST, s->a_last)
               ? -1 : 0;
}

static PyObject *run_history(PyObject *module, PyObject *const *args, Py_ssize_t nargs) {
    (void)module;
    if (nargs != 4) {
        PyErr_SetString(PyExc_TypeError, "run_history(stepper, sp, cmd, n) takes 4 arguments");
        return NULL;
    }
    PyObject *st = args[0];
    double sp, cmd = 0.0, a_held = 0.0, noise, noise_next_t;
    int held = args[2] != Py_None;
    Py_ssize_t n = PyLong_AsSsize_t(args[3]);
    if (n == -1 && PyErr_Occurred()) return NULL;
    if (get_double(args[1], &sp) || (held && get_double(args[2], &cmd))) return NULL;
    PyObject *tup = PyObject_GetAttr(st, attrs[A_CONSTS]);
    if (tup == NULL) return NULL;
    Consts c;
    State s;
    Py_ssize_t done = 0;
    PyObject *grave = NULL;
    if (read_consts(tup, &c) || read_state(st, &s, &noise, &noise_next_t) || check_rings(&c)) goto fail;
    if (held) a_held = c.accel * sin(cmd * c.deg);
    for (; done < n; done++, s.k++) {
        /* t as Python forms it, t0 + k * dt, never a running sum; k is exact in a double below 2**53 */
        double t = c.t0 + (double)s.k * c.dt;
        if (!held && c.noise_std != 0.0 && !(t + c.dt < noise_next_t)) break; /* a draw is due: Python's */
        if (step(&c, &s, sp, held, cmd, a_held, noise, &grave)) goto fail;
    }
    if (done > 0 && write_state(st, &s)) goto fail;
    Py_DECREF(tup);
    Py_XDECREF(grave);
    return PyLong_FromSsize_t(done);
fail:
    if (done > 0) { /* the rings hold the steps taken: the state must say so too, or the stepper is torn */
        PyObject *type, *value, *traceback;
        PyErr_Fetch(&type, &value, &traceback);
        if (write_state(st, &s)) PyErr_Clear(); /* the first error is the one to report */
        PyErr_Restore(type, value, traceback);
    }
    Py_DECREF(tup);
    Py_XDECREF(grave);
    return NULL;
}

static PyMethodDef methods[] = {
    {"run_history", (PyCFunction)(void (*)(void))run_history, METH_FASTCALL,
     "run_history(stepper, sp, cmd, n) -> steps taken: the history scheme's steps until a noise draw is due."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module_def = {
    PyModuleDef_HEAD_INIT, "_stepcore",
    "The compiled core of the yaw stepper's history scheme (see mavsail.model.stepper_history).", -1,
    methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__stepcore(void) {
    for (int i = 0; i < N_ATTRS; i++) {
        attrs[i] = PyUnicode_InternFromString(attr_names[i]);
        if (attrs[i] == NULL) return NULL;
    }
    return PyModule_Create(&module_def);
}
