/* Compiled allocation step of the runner (coordland/runner.py, _apply), for the 40 Hz loop
   (issue 11): the effectiveness row (effectiveness.py, pitch_effectiveness_pair), the demand
   (allocator.py, control_moment for an increment, B . request for a request), the position box
   intersected with the rate box (PitchAllocator._box), the exact two-variable box-constrained
   weighted least squares (solve_box_wls, through PitchAllocator._solve) or, for a feasible
   request, the request itself, and the active limits (PitchAllocator._finish).

   Every formula is the Python reference's, operation for operation and in the same order, so
   the results are the same bits: IEEE double arithmetic, no fast-math, no FMA contraction
   (setup.py: -ffp-contract=off); cos and sin are the C library's, as Python's math.cos and
   math.sin are; the norm beta = math.hypot(bt1, bt2) is Python's own math.hypot, called
   through the function object given to the constructor (CPython computes hypot with its own
   algorithm, not the C library's). tests/unit/test_allocation_kernel.py checks the results
   bit for bit against the Python reference, and against scipy where test_allocator.py does.

   Alloc(lo1, hi1, lo2, hi2, a1, a2, rate1_dps, rate2_dps, gamma, cm_de, area_ft2, chord_ft,
         arm_ft, z_e_ft, u1_deg, u2_deg, hypot[, set_mode, set_elevator, set_tvc])
   .apply(t_s, qbar_psf, thrust_lbs, tvc_pos_deg, request_e, request_t, dcm, dt_s)
       -> the /V/command row (t_s, False, request_e, request_t, elevator_deg, tvc_deg, v_demand,
          v_achieved, "active,limits"), or None (nothing changed) where an input is not a
          finite float or dt_s < 0: the caller then takes the checked Python path, which names
          the bad input. dcm None: honour the request; a float: the increment demand. With the
          three setters (bound set_double_value of the JSBSim nodes ap/pitch-mode and the two
          external commands) it also writes 1, elevator_deg and tvc_deg to them, as
          Vehicle.command_pitch does.
   .last -> (elevator_deg, tvc_deg) of the last step (PitchAllocator.last_deg). */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>

#define KERNEL_VERSION 1

static const double RAD_PER_DEG = M_PI / 180.0; /* math.pi / 180.0, math.radians' factor */

typedef struct {
    PyObject_HEAD
    double lo1, hi1, lo2, hi2;       /* position limits, deg */
    double s1, s2, s1r, s2r;         /* half-ranges, deg and rad */
    double a1, a2, r1, r2, gamma;    /* weights squared, rates (deg/s), moment weight */
    double cm_de, area, chord, arm, z_e;
    double u1, u2;                   /* last allocation, deg */
    PyObject *hypot, *set_mode, *set_e, *set_t;
} Alloc;

/* solve_box_wls of allocator.py, the same operations in the same order */
static void solve_box_wls(double a1, double a2, double p1, double p2, double b1, double b2,
                          double v, double gamma, double lo1, double hi1, double lo2,
                          double hi2, double *out1, double *out2)
{
    const double c1 = b1 / a1;
    const double c2 = b2 / a2;
    const double k = (v - b1 * p1 - b2 * p2) / (b1 * c1 + b2 * c2 + 1.0 / gamma);
    const double x1 = p1 + c1 * k;
    const double x2 = p2 + c2 * k;
    if (lo1 <= x1 && x1 <= hi1 && lo2 <= x2 && x2 <= hi2) {
        *out1 = x1;
        *out2 = x2;
        return;
    }
    const double gb1 = gamma * b1;
    const double gb2 = gamma * b2;
    const double d1 = a1 + gb1 * b1;
    const double d2 = a2 + gb2 * b2;
    const double n1 = a1 * p1 + gb1 * v;
    const double n2 = a2 * p2 + gb2 * v;

    double best1 = lo1;
    const double y = (n2 - gb2 * b1 * lo1) / d2;
    double best2 = y < lo2 ? lo2 : (y > hi2 ? hi2 : y);

    double cand1[3], cand2[3];
    cand1[0] = hi1;
    cand2[0] = (n2 - gb2 * b1 * hi1) / d2;
    cand1[1] = (n1 - gb1 * b2 * lo2) / d1;
    cand2[1] = lo2;
    cand1[2] = (n1 - gb1 * b2 * hi2) / d1;
    cand2[2] = hi2;
    for (int i = 0; i < 3; i++) {
        double e = cand1[i], t = cand2[i];
        if (e < lo1)
            e = lo1;
        else if (e > hi1)
            e = hi1;
        if (t < lo2)
            t = lo2;
        else if (t > hi2)
            t = hi2;
        const double e1 = e - best1;
        const double e2 = t - best2;
        const double diff = a1 * e1 * (e + best1 - 2.0 * p1) + a2 * e2 * (t + best2 - 2.0 * p2) +
                            gamma * (b1 * e1 + b2 * e2) *
                                (b1 * (e + best1) + b2 * (t + best2) - 2.0 * v);
        if (diff < 0.0) {
            best1 = e;
            best2 = t;
        }
    }
    *out1 = best1;
    *out2 = best2;
}

typedef struct {
    double lo1, hi1, lo2, hi2, rlo1, rhi1, rlo2, rhi2;
} Box;

static Box make_box(const Alloc *A, double dt)
{
    Box b;
    const double step1 = A->r1 * dt;
    const double step2 = A->r2 * dt;
    b.rlo1 = A->u1 - step1;
    b.rhi1 = A->u1 + step1;
    b.rlo2 = A->u2 - step2;
    b.rhi2 = A->u2 + step2;
    b.lo1 = A->lo1 > b.rlo1 ? A->lo1 : b.rlo1;
    b.hi1 = A->hi1 < b.rhi1 ? A->hi1 : b.rhi1;
    b.lo2 = A->lo2 > b.rlo2 ? A->lo2 : b.rlo2;
    b.hi2 = A->hi2 < b.rhi2 ? A->hi2 : b.rhi2;
    return b;
}

/* PitchAllocator._solve: scaling, the solver, back to degrees; -1 on a Python error */
static int solve(Alloc *A, double b1, double b2, double v, double p1, double p2, const Box *box,
                 double *e_out, double *t_out)
{
    const double s1 = A->s1, s2 = A->s2;
    const double bt1 = b1 * A->s1r;
    const double bt2 = b2 * A->s2r;
    PyObject *args[2];
    args[0] = PyFloat_FromDouble(bt1);
    args[1] = PyFloat_FromDouble(bt2);
    PyObject *r = NULL;
    if (args[0] != NULL && args[1] != NULL) r = PyObject_Vectorcall(A->hypot, args, 2, NULL);
    Py_XDECREF(args[0]);
    Py_XDECREF(args[1]);
    if (r == NULL) return -1;
    double beta = PyFloat_AsDouble(r);
    Py_DECREF(r);
    if (beta == -1.0 && PyErr_Occurred()) return -1;
    if (beta == 0.0) beta = 1.0;
    double x1, x2;
    solve_box_wls(A->a1, A->a2, p1 / s1, p2 / s2, bt1 / beta, bt2 / beta, v / beta, A->gamma,
                  box->lo1 / s1, box->hi1 / s1, box->lo2 / s2, box->hi2 / s2, &x1, &x2);
    double e, t;
    if (x1 == box->lo1 / s1) {
        e = box->lo1;
    } else if (x1 == box->hi1 / s1) {
        e = box->hi1;
    } else {
        e = x1 * s1;
        e = e < box->lo1 ? box->lo1 : (e > box->hi1 ? box->hi1 : e);
    }
    if (x2 == box->lo2 / s2) {
        t = box->lo2;
    } else if (x2 == box->hi2 / s2) {
        t = box->hi2;
    } else {
        t = x2 * s2;
        t = t < box->lo2 ? box->lo2 : (t > box->hi2 ? box->hi2 : t);
    }
    *e_out = e;
    *t_out = t;
    return 0;
}

/* PitchAllocator._finish's active limits, joined with "," */
static PyObject *active_limits(const Alloc *A, double e, double t, const Box *b)
{
    static const char *names[6] = {"elevator_min", "elevator_max", "tvc_min",
                                   "tvc_max",      "elevator_rate", "tvc_rate"};
    int on[6];
    on[0] = e == b->lo1 && b->lo1 == A->lo1;
    on[1] = e == b->hi1 && b->hi1 == A->hi1;
    on[2] = t == b->lo2 && b->lo2 == A->lo2;
    on[3] = t == b->hi2 && b->hi2 == A->hi2;
    on[4] = (e == b->lo1 && b->lo1 == b->rlo1) || (e == b->hi1 && b->hi1 == b->rhi1);
    on[5] = (t == b->lo2 && b->lo2 == b->rlo2) || (t == b->hi2 && b->hi2 == b->rhi2);
    char text[96];
    size_t n = 0;
    for (int i = 0; i < 6; i++) {
        if (!on[i]) continue;
        if (n) text[n++] = ',';
        size_t len = strlen(names[i]);
        memcpy(text + n, names[i], len);
        n += len;
    }
    return PyUnicode_FromStringAndSize(text, (Py_ssize_t)n);
}

static int finite_arg(PyObject *o, double *x)
{
    if (!PyFloat_Check(o)) {
        if (!PyLong_Check(o)) return 0;
        double v = PyLong_AsDouble(o);
        if (v == -1.0 && PyErr_Occurred()) {
            PyErr_Clear();
            return 0;
        }
        *x = v;
    } else {
        *x = PyFloat_AS_DOUBLE(o);
    }
    return isfinite(*x);
}

static int call_setter(PyObject *set, double x)
{
    PyObject *v = PyFloat_FromDouble(x);
    if (v == NULL) return -1;
    PyObject *r = PyObject_CallOneArg(set, v);
    Py_DECREF(v);
    if (r == NULL) return -1;
    Py_DECREF(r);
    return 0;
}

static PyObject *Alloc_apply(Alloc *A, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 8) {
        PyErr_Format(PyExc_TypeError, "apply() takes 8 arguments (%zd given)", nargs);
        return NULL;
    }
    double t_s, qbar_raw, thrust_raw, tvc_deg, r1, r2, dcm = 0.0, dt;
    const int increment = args[6] != Py_None;
    if (!finite_arg(args[0], &t_s) || !finite_arg(args[1], &qbar_raw) ||
        !finite_arg(args[2], &thrust_raw) || !finite_arg(args[3], &tvc_deg) ||
        !finite_arg(args[4], &r1) || !finite_arg(args[5], &r2) ||
        (increment && !finite_arg(args[6], &dcm)) || !finite_arg(args[7], &dt) || dt < 0.0)
        Py_RETURN_NONE;
    /* the runner's arguments of pitch_effectiveness_pair: max(qbar, 1.0), max(thrust, 0.0),
       math.radians(tvc) (Python's max keeps its first argument unless the second is larger) */
    const double qbar = 1.0 > qbar_raw ? 1.0 : qbar_raw;
    const double thrust = 0.0 > thrust_raw ? 0.0 : thrust_raw;
    const double tvc_rad = tvc_deg * RAD_PER_DEG;
    const double b1 = A->cm_de;
    const double b2 = -thrust * (A->arm * cos(tvc_rad) + A->z_e * sin(tvc_rad)) /
                      (qbar * A->area * A->chord);
    if (!isfinite(b2)) Py_RETURN_NONE;
    const Box box = make_box(A, dt);
    double e, t, v;
    if (!increment) { /* honour: v = B . request; a feasible request is the answer */
        v = (b1 * r1 + b2 * r2) * RAD_PER_DEG;
        if (box.lo1 <= r1 && r1 <= box.hi1 && box.lo2 <= r2 && r2 <= box.hi2) {
            e = r1;
            t = r2;
        } else if (solve(A, b1, b2, v, r1, r2, &box, &e, &t) < 0) {
            return NULL;
        }
    } else { /* allocate: v = control_moment(B, last) + dcm, preferred = request */
        v = (b1 * A->u1 + b2 * A->u2) * RAD_PER_DEG + dcm;
        if (!isfinite(v)) Py_RETURN_NONE;
        if (solve(A, b1, b2, v, r1, r2, &box, &e, &t) < 0) return NULL;
    }
    PyObject *limits = active_limits(A, e, t, &box);
    if (limits == NULL) return NULL;
    A->u1 = e;
    A->u2 = t;
    if (A->set_mode != NULL &&
        (call_setter(A->set_mode, 1.0) < 0 || call_setter(A->set_e, e) < 0 ||
         call_setter(A->set_t, t) < 0)) {
        Py_DECREF(limits);
        return NULL;
    }
    PyObject *row = PyTuple_New(9);
    if (row == NULL) {
        Py_DECREF(limits);
        return NULL;
    }
    const double achieved = (b1 * e + b2 * t) * RAD_PER_DEG;
    PyTuple_SET_ITEM(row, 0, Py_NewRef(args[0]));
    PyTuple_SET_ITEM(row, 1, Py_NewRef(Py_False));
    PyTuple_SET_ITEM(row, 2, Py_NewRef(args[4]));
    PyTuple_SET_ITEM(row, 3, Py_NewRef(args[5]));
    PyObject *vals[4] = {PyFloat_FromDouble(e), PyFloat_FromDouble(t), PyFloat_FromDouble(v),
                         PyFloat_FromDouble(achieved)};
    for (int i = 0; i < 4; i++) {
        if (vals[i] == NULL) {
            for (int j = i + 1; j < 4; j++) Py_XDECREF(vals[j]);
            Py_DECREF(limits);
            for (int j = 0; j < i; j++) PyTuple_SET_ITEM(row, 4 + j, vals[j]);
            Py_DECREF(row);
            return NULL;
        }
    }
    for (int i = 0; i < 4; i++) PyTuple_SET_ITEM(row, 4 + i, vals[i]);
    PyTuple_SET_ITEM(row, 8, limits);
    return row;
}

static PyObject *Alloc_last(Alloc *A, void *closure)
{
    (void)closure;
    return Py_BuildValue("(dd)", A->u1, A->u2);
}

static int Alloc_init(Alloc *A, PyObject *args, PyObject *kwds)
{
    if (kwds != NULL && PyDict_GET_SIZE(kwds) > 0) {
        PyErr_SetString(PyExc_TypeError, "Alloc() takes positional arguments only");
        return -1;
    }
    PyObject *hypot, *set_mode = NULL, *set_e = NULL, *set_t = NULL;
    if (!PyArg_ParseTuple(args, "ddddddddddddddddO|OOO", &A->lo1, &A->hi1, &A->lo2, &A->hi2,
                          &A->a1, &A->a2, &A->r1, &A->r2, &A->gamma, &A->cm_de, &A->area,
                          &A->chord, &A->arm, &A->z_e, &A->u1, &A->u2, &hypot, &set_mode,
                          &set_e, &set_t))
        return -1;
    if (!PyCallable_Check(hypot) || (set_mode != NULL && set_mode != Py_None &&
                                     (set_e == NULL || set_t == NULL))) {
        PyErr_SetString(PyExc_TypeError, "Alloc: hypot and the three setters must be callables");
        return -1;
    }
    if (set_mode == Py_None) set_mode = NULL;
    /* PitchAllocator.__init__: half-ranges, the scaling of x */
    A->s1 = 0.5 * (A->hi1 - A->lo1);
    A->s2 = 0.5 * (A->hi2 - A->lo2);
    A->s1r = A->s1 * RAD_PER_DEG;
    A->s2r = A->s2 * RAD_PER_DEG;
    Py_XSETREF(A->hypot, Py_NewRef(hypot));
    Py_XSETREF(A->set_mode, Py_XNewRef(set_mode));
    Py_XSETREF(A->set_e, set_mode ? Py_XNewRef(set_e) : NULL);
    Py_XSETREF(A->set_t, set_mode ? Py_XNewRef(set_t) : NULL);
    return 0;
}

static void Alloc_dealloc(Alloc *A)
{
    Py_XDECREF(A->hypot);
    Py_XDECREF(A->set_mode);
    Py_XDECREF(A->set_e);
    Py_XDECREF(A->set_t);
    Py_TYPE(A)->tp_free((PyObject *)A);
}

static PyMethodDef Alloc_methods[] = {
    {"apply", (PyCFunction)(void (*)(void))Alloc_apply, METH_FASTCALL,
     "apply(t_s, qbar_psf, thrust_lbs, tvc_pos_deg, request_e, request_t, dcm, dt_s) -> the "
     "/V/command row, or None for an input the checked path must judge"},
    {NULL, NULL, 0, NULL},
};

static PyGetSetDef Alloc_getset[] = {
    {"last", (getter)Alloc_last, NULL, "(elevator_deg, tvc_deg) of the last step", NULL},
    {NULL, NULL, NULL, NULL, NULL},
};

static PyTypeObject AllocType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "coordland.controllers.allocation._wls.Alloc",
    .tp_doc = "The runner's allocation step (effectiveness, box, exact WLS, active limits)",
    .tp_basicsize = sizeof(Alloc),
    .tp_itemsize = 0,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Alloc_init,
    .tp_dealloc = (destructor)Alloc_dealloc,
    .tp_methods = Alloc_methods,
    .tp_getset = Alloc_getset,
};

/* solve_box_wls(a1, a2, p1, p2, b1, b2, v, gamma, lo1, hi1, lo2, hi2) -> (x1, x2), for tests */
static PyObject *py_solve_box_wls(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 12) {
        PyErr_Format(PyExc_TypeError, "solve_box_wls() takes 12 arguments (%zd given)", nargs);
        return NULL;
    }
    double x[12];
    for (int i = 0; i < 12; i++) {
        x[i] = PyFloat_AsDouble(args[i]);
        if (x[i] == -1.0 && PyErr_Occurred()) return NULL;
    }
    double o1, o2;
    solve_box_wls(x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], x[8], x[9], x[10], x[11], &o1,
                  &o2);
    return Py_BuildValue("(dd)", o1, o2);
}

static PyMethodDef module_methods[] = {
    {"solve_box_wls", (PyCFunction)(void (*)(void))py_solve_box_wls, METH_FASTCALL,
     "the exact box-constrained two-variable WLS of allocator.solve_box_wls"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef wls_module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "_wls",
    .m_doc = "Compiled allocation step (controllers/allocation/_wls.c)",
    .m_size = -1,
    .m_methods = module_methods,
};

PyMODINIT_FUNC PyInit__wls(void)
{
    if (PyType_Ready(&AllocType) < 0) return NULL;
    PyObject *mod = PyModule_Create(&wls_module);
    if (mod == NULL) return NULL;
    if (PyModule_AddIntConstant(mod, "KERNEL_VERSION", KERNEL_VERSION) < 0 ||
        PyModule_AddObjectRef(mod, "Alloc", (PyObject *)&AllocType) < 0) {
        Py_DECREF(mod);
        return NULL;
    }
    return mod;
}
