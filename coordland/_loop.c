/* Compiled per-vehicle work of the runner's controller step (coordland/runner.py), for the
   40 Hz loop (issue 11): the state read, the usual case of its checks, the references, the
   Observation and the /V/state row. Each is the Python function it replaces done in C with
   the same operations, so the same objects and bits: tests/unit/test_loop_kernel.py compares
   them with runner.references, runner.observation, runner.state_values and Vehicle.raw_state,
   and tests/sim/test_compiled_loop.py flies both paths to the same log bytes.

   Step(getters, thrust_getters, structure_getters, env, sum, obs_type, refs_type, obs_spec,
        row_spec, indices, alpha_trim_deg, dt_s, rad_to_deg)
     getters: the bound readers of Vehicle.STATE_PROPS; thrust_getters, structure_getters: of
       the engines' thrust and the structural contacts; env: (max_bank_deg, min_alpha_deg,
       max_alpha_deg, min_vc_kts_airborne, max_cross_track_m, max_h_agl_ft); sum: Python's
       builtin sum (the total thrust is sum() of the engines' values, as Vehicle.raw_state);
       obs_type, refs_type: Observation and References (slotted dataclasses: their instances
       are made as object.__new__ and filled through their slots, as their generated __init__
       would); obs_spec, row_spec: (source, kind) per field, see runner._loop_kernel; indices:
       (I_PHI, I_ALPHA, I_VC, I_Y, I_H_AGL, I_WOW, I_VG, I_FLARE, I_HDOT_CMD, I_SPD_CMD).
   .read() -> (raw list, ok): ok True when the state is finite, no structural contact, off the
       wheels and inside the envelope, where runner._check_state only clears ground_since_s;
       else False, and the caller runs _check_state.
   .observe(raw, guidance, flare_hdot) -> (References, Observation): runner.references and
       runner.observation.
   .state_row(raw, refs, h_ref, t_s) -> the /V/state tuple: runner.state_values.

   step_fdms(...): the FDM-rate stepping of the lockstep loop (runner._step_fdms_python is the
   same in Python), see below.

   Tail(...): the usual rest of a vehicle's controller step after the controller returned
   (the finite check, the allocation, the telemetry, state and command messages), see below.

   ErrorMap(...): the error-map controllers' step (controllers/error_map.py), see below.

   Appender(...): the run log's message appends with the chunk builder's bookkeeping done per
   batch (coordland/log/mcap_append.py MessageAppender is the reference), see below. */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <string.h>
#include <structmember.h>

#define KERNEL_VERSION 8
#define MAX_FIELDS 64

/* kinds of a field's source */
enum { K_RAW, K_RAW_SCALED, K_RAW_BOOL, K_DT, K_REFS, K_T, K_HREF, K_REF_FIELD };

enum { X_PHI, X_ALPHA, X_VC, X_Y, X_H_AGL, X_WOW, X_VG, X_FLARE, X_HDOT_CMD, X_SPD_CMD, N_X };

typedef struct {
    int kind;
    Py_ssize_t src;    /* raw index, or the References field index for K_REF_FIELD */
    Py_ssize_t offset; /* Observation slot offset (obs_spec only) */
} Field;

typedef struct {
    PyObject_HEAD
    PyObject *getters, *thrust, *structure, *sum, *obs_type, *refs_type, *alpha_trim, *dt;
    PyObject *hdot_cmd_name, *speed_cmd_name;
    double env[6], rad_to_deg;
    Py_ssize_t x[N_X];
    Field obs[MAX_FIELDS], row[MAX_FIELDS];
    Py_ssize_t n_obs, n_row;
    Py_ssize_t ref_offset[5]; /* References slots: hdot_d, gamma_d, alpha_d, speed_cmd, flare */
} Step;

static int slot_offset(PyObject *type, PyObject *name, Py_ssize_t *offset)
{
    PyObject *descr = PyDict_GetItemWithError(((PyTypeObject *)type)->tp_dict, name);
    if (descr == NULL) {
        if (!PyErr_Occurred())
            PyErr_Format(PyExc_TypeError, "Step: %R has no slot %R", type, name);
        return -1;
    }
    if (!Py_IS_TYPE(descr, &PyMemberDescr_Type) ||
        ((PyMemberDescrObject *)descr)->d_member->type != T_OBJECT_EX ||
        (((PyMemberDescrObject *)descr)->d_member->flags & READONLY)) {
        PyErr_Format(PyExc_TypeError, "Step: %R.%U is not a writable object slot", type, name);
        return -1;
    }
    *offset = ((PyMemberDescrObject *)descr)->d_member->offset;
    return 0;
}

/* object.__new__(type) for a slotted class without a __new__ of its own, slots empty */
static PyObject *new_instance(PyObject *type)
{
    PyTypeObject *tp = (PyTypeObject *)type;
    return tp->tp_alloc(tp, 0);
}

static inline void set_slot(PyObject *obj, Py_ssize_t offset, PyObject *value)
{
    PyObject **slot = (PyObject **)((char *)obj + offset);
    Py_XSETREF(*slot, value);
}

static inline double raw_at(PyObject *raw, Py_ssize_t i)
{
    return PyFloat_AS_DOUBLE(PyList_GET_ITEM(raw, i));
}

static PyObject *call_float(PyObject *getter)
{
    PyObject *v = PyObject_CallNoArgs(getter);
    if (v == NULL || PyFloat_CheckExact(v)) return v;
    PyObject *f = PyNumber_Float(v); /* a float subclass or a number: its float */
    Py_DECREF(v);
    return f;
}

static PyObject *Step_read(Step *S, PyObject *unused)
{
    (void)unused;
    const Py_ssize_t n = PyTuple_GET_SIZE(S->getters);
    const Py_ssize_t m = PyTuple_GET_SIZE(S->thrust);
    PyObject *raw = PyList_New(n + 1);
    if (raw == NULL) return NULL;
    int finite = 1;
    double total = 0.0;
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *v = call_float(PyTuple_GET_ITEM(S->getters, i));
        if (v == NULL) goto fail;
        PyList_SET_ITEM(raw, i, v);
        const double x = PyFloat_AS_DOUBLE(v);
        finite &= isfinite(x) && fabs(x) < 1e300;
        total += x;
    }
    /* the total thrust as Vehicle.raw_state computes it: sum() of a list of the values */
    PyObject *thrusts = PyList_New(m);
    if (thrusts == NULL) goto fail;
    for (Py_ssize_t j = 0; j < m; j++) {
        PyObject *v = PyObject_CallNoArgs(PyTuple_GET_ITEM(S->thrust, j));
        if (v == NULL) {
            Py_DECREF(thrusts);
            goto fail;
        }
        PyList_SET_ITEM(thrusts, j, v);
    }
    PyObject *thrust = PyObject_CallOneArg(S->sum, thrusts);
    Py_DECREF(thrusts);
    if (thrust == NULL) goto fail;
    PyList_SET_ITEM(raw, n, thrust);
    if (PyFloat_CheckExact(thrust)) {
        const double x = PyFloat_AS_DOUBLE(thrust);
        finite &= isfinite(x) && fabs(x) < 1e300;
        total += x;
    } else {
        finite = 0; /* the Python check decides */
    }
    int ok = finite && isfinite(total);
    if (ok) {
        for (Py_ssize_t j = 0; j < PyTuple_GET_SIZE(S->structure); j++) {
            PyObject *v = PyObject_CallNoArgs(PyTuple_GET_ITEM(S->structure, j));
            if (v == NULL) goto fail;
            const double c = PyFloat_AsDouble(v);
            Py_DECREF(v);
            if (c == -1.0 && PyErr_Occurred()) goto fail;
            if (c > 0.5) {
                ok = 0;
                break;
            }
        }
    }
    if (ok) { /* off the wheels and inside the envelope (runner._check_envelope) */
        const double *e = S->env;
        const double alpha = raw_at(raw, S->x[X_ALPHA]);
        ok = raw_at(raw, S->x[X_WOW]) < 0.5 && fabs(raw_at(raw, S->x[X_PHI])) <= e[0] &&
             e[1] <= alpha && alpha <= e[2] && raw_at(raw, S->x[X_VC]) >= e[3] &&
             fabs(raw_at(raw, S->x[X_Y])) <= e[4] && raw_at(raw, S->x[X_H_AGL]) <= e[5];
    }
    PyObject *out = PyTuple_New(2);
    if (out == NULL) goto fail;
    PyTuple_SET_ITEM(out, 0, raw);
    PyTuple_SET_ITEM(out, 1, Py_NewRef(ok ? Py_True : Py_False));
    return out;
fail:
    Py_DECREF(raw);
    return NULL;
}

static int check_raw(Step *S, PyObject *raw)
{
    if (!PyList_CheckExact(raw) || PyList_GET_SIZE(raw) != PyTuple_GET_SIZE(S->getters) + 1) {
        PyErr_SetString(PyExc_TypeError, "Step: raw must be the list read()/raw_state() made");
        return -1;
    }
    for (Py_ssize_t i = 0; i < PyList_GET_SIZE(raw); i++) {
        if (!PyFloat_Check(PyList_GET_ITEM(raw, i))) {
            PyErr_SetString(PyExc_TypeError, "Step: raw must hold floats");
            return -1;
        }
    }
    return 0;
}

/* a field of one of the two specs, as a new reference */
static PyObject *field_value(Step *S, const Field *f, PyObject *raw, PyObject *refs,
                             PyObject *h_ref, PyObject *t_s)
{
    switch (f->kind) {
    case K_RAW:
        return Py_NewRef(PyList_GET_ITEM(raw, f->src));
    case K_RAW_SCALED:
        return PyFloat_FromDouble(raw_at(raw, f->src) * S->rad_to_deg);
    case K_RAW_BOOL:
        return Py_NewRef(raw_at(raw, f->src) > 0.5 ? Py_True : Py_False);
    case K_DT:
        return Py_NewRef(S->dt);
    case K_REFS:
        return Py_NewRef(refs);
    case K_T:
        return Py_NewRef(t_s);
    case K_HREF:
        return Py_NewRef(h_ref);
    case K_REF_FIELD: {
        PyObject *v = *(PyObject **)((char *)refs + S->ref_offset[f->src]);
        if (v == NULL) {
            PyErr_SetString(PyExc_AttributeError, "Step: a References field is not set");
            return NULL;
        }
        return Py_NewRef(v);
    }
    }
    PyErr_SetString(PyExc_SystemError, "Step: bad field kind");
    return NULL;
}

static PyObject *Step_observe(Step *S, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 3) {
        PyErr_Format(PyExc_TypeError, "observe() takes 3 arguments (%zd given)", nargs);
        return NULL;
    }
    PyObject *raw = args[0], *guidance = args[1], *flare_hdot = args[2];
    if (check_raw(S, raw) < 0) return NULL;
    /* runner.references */
    const double vg = raw_at(raw, S->x[X_VG]);
    const int flare = raw_at(raw, S->x[X_FLARE]) > 0.5;
    PyObject *hdot_cmd, *speed_cmd;
    if (guidance == Py_None) {
        hdot_cmd = Py_NewRef(PyList_GET_ITEM(raw, S->x[X_HDOT_CMD]));
        speed_cmd = Py_NewRef(PyList_GET_ITEM(raw, S->x[X_SPD_CMD]));
    } else {
        if (!flare)
            hdot_cmd = PyObject_GetAttr(guidance, S->hdot_cmd_name);
        else if (flare_hdot == Py_None)
            hdot_cmd = Py_NewRef(PyList_GET_ITEM(raw, S->x[X_HDOT_CMD]));
        else
            hdot_cmd = Py_NewRef(flare_hdot);
        if (hdot_cmd == NULL) return NULL;
        speed_cmd = PyObject_GetAttr(guidance, S->speed_cmd_name);
        if (speed_cmd == NULL) {
            Py_DECREF(hdot_cmd);
            return NULL;
        }
    }
    /* math.degrees(math.atan2(hdot_cmd, vg)): the path angle over the ground */
    const double h = PyFloat_AsDouble(hdot_cmd);
    if (h == -1.0 && PyErr_Occurred()) goto fail_cmds;
    PyObject *gamma_d = PyFloat_FromDouble(atan2(h, vg) * S->rad_to_deg);
    if (gamma_d == NULL) goto fail_cmds;
    PyObject *refs = new_instance(S->refs_type);
    if (refs == NULL) {
        Py_DECREF(gamma_d);
        goto fail_cmds;
    }
    set_slot(refs, S->ref_offset[0], hdot_cmd);
    set_slot(refs, S->ref_offset[1], gamma_d);
    set_slot(refs, S->ref_offset[2], Py_NewRef(S->alpha_trim));
    set_slot(refs, S->ref_offset[3], speed_cmd);
    set_slot(refs, S->ref_offset[4], Py_NewRef(flare ? Py_True : Py_False));
    /* runner.observation */
    PyObject *obs = new_instance(S->obs_type);
    if (obs == NULL) {
        Py_DECREF(refs);
        return NULL;
    }
    for (Py_ssize_t i = 0; i < S->n_obs; i++) {
        PyObject *v = field_value(S, &S->obs[i], raw, refs, Py_None, Py_None);
        if (v == NULL) {
            Py_DECREF(obs);
            Py_DECREF(refs);
            return NULL;
        }
        set_slot(obs, S->obs[i].offset, v);
    }
    PyObject *out = PyTuple_New(2);
    if (out == NULL) {
        Py_DECREF(obs);
        Py_DECREF(refs);
        return NULL;
    }
    PyTuple_SET_ITEM(out, 0, refs);
    PyTuple_SET_ITEM(out, 1, obs);
    return out;
fail_cmds:
    Py_DECREF(hdot_cmd);
    Py_DECREF(speed_cmd);
    return NULL;
}

static PyObject *Step_state_row(Step *S, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 4) {
        PyErr_Format(PyExc_TypeError, "state_row() takes 4 arguments (%zd given)", nargs);
        return NULL;
    }
    PyObject *raw = args[0], *refs = args[1];
    if (check_raw(S, raw) < 0) return NULL;
    if (!PyObject_TypeCheck(refs, (PyTypeObject *)S->refs_type)) {
        PyErr_SetString(PyExc_TypeError, "state_row(): refs must be a References");
        return NULL;
    }
    PyObject *row = PyTuple_New(S->n_row);
    if (row == NULL) return NULL;
    for (Py_ssize_t i = 0; i < S->n_row; i++) {
        PyObject *v = field_value(S, &S->row[i], raw, refs, args[2], args[3]);
        if (v == NULL) {
            Py_DECREF(row);
            return NULL;
        }
        PyTuple_SET_ITEM(row, i, v);
    }
    return row;
}

static int parse_spec(Step *S, PyObject *spec, Field *out, Py_ssize_t *n, int with_offsets,
                      Py_ssize_t n_raw)
{
    if (!PyTuple_Check(spec) || PyTuple_GET_SIZE(spec) > MAX_FIELDS) {
        PyErr_SetString(PyExc_TypeError, "Step: a spec must be a tuple of at most 64 fields");
        return -1;
    }
    *n = PyTuple_GET_SIZE(spec);
    for (Py_ssize_t i = 0; i < *n; i++) {
        PyObject *item = PyTuple_GET_ITEM(spec, i);
        PyObject *name = NULL;
        int kind;
        Py_ssize_t src;
        if (with_offsets) {
            if (!PyArg_ParseTuple(item, "Uin", &name, &kind, &src)) return -1;
        } else {
            if (!PyArg_ParseTuple(item, "in", &kind, &src)) return -1;
        }
        if (kind < K_RAW || kind > K_REF_FIELD ||
            ((kind == K_RAW || kind == K_RAW_SCALED || kind == K_RAW_BOOL) &&
             (src < 0 || src >= n_raw)) ||
            (kind == K_REF_FIELD && (src < 0 || src >= 5))) {
            PyErr_SetString(PyExc_ValueError, "Step: bad field in a spec");
            return -1;
        }
        out[i].kind = kind;
        out[i].src = src;
        out[i].offset = 0;
        if (with_offsets && slot_offset(S->obs_type, name, &out[i].offset) < 0) return -1;
    }
    return 0;
}

static int Step_init(Step *S, PyObject *args, PyObject *kwds)
{
    if (kwds != NULL && PyDict_GET_SIZE(kwds) > 0) {
        PyErr_SetString(PyExc_TypeError, "Step() takes positional arguments only");
        return -1;
    }
    PyObject *getters, *thrust, *structure, *env, *sum, *obs_type, *refs_type, *obs_spec,
        *row_spec, *indices, *alpha_trim, *dt;
    double rad_to_deg;
    if (!PyArg_ParseTuple(args, "O!O!O!O!OO!O!O!O!O!O!O!d", &PyTuple_Type, &getters,
                          &PyTuple_Type, &thrust, &PyTuple_Type, &structure, &PyTuple_Type, &env,
                          &sum, &PyType_Type, &obs_type, &PyType_Type, &refs_type, &PyTuple_Type,
                          &obs_spec, &PyTuple_Type, &row_spec, &PyTuple_Type, &indices,
                          &PyFloat_Type, &alpha_trim, &PyFloat_Type, &dt, &rad_to_deg))
        return -1;
    if (PyTuple_GET_SIZE(env) != 6 || PyTuple_GET_SIZE(indices) != N_X) {
        PyErr_SetString(PyExc_ValueError, "Step: env needs 6 limits and indices 10 indices");
        return -1;
    }
    for (int i = 0; i < 6; i++) {
        S->env[i] = PyFloat_AsDouble(PyTuple_GET_ITEM(env, i));
        if (S->env[i] == -1.0 && PyErr_Occurred()) return -1;
    }
    const Py_ssize_t n_raw = PyTuple_GET_SIZE(getters) + 1;
    for (int i = 0; i < N_X; i++) {
        S->x[i] = PyLong_AsSsize_t(PyTuple_GET_ITEM(indices, i));
        if (S->x[i] == -1 && PyErr_Occurred()) return -1;
        if (S->x[i] < 0 || S->x[i] >= n_raw) {
            PyErr_SetString(PyExc_ValueError, "Step: an index is outside the state");
            return -1;
        }
    }
    S->rad_to_deg = rad_to_deg;
    Py_XSETREF(S->obs_type, Py_NewRef(obs_type));
    Py_XSETREF(S->refs_type, Py_NewRef(refs_type));
    static const char *ref_names[5] = {"hdot_d_fps", "gamma_d_deg", "alpha_d_deg",
                                       "speed_cmd_kts", "flare"};
    for (int i = 0; i < 5; i++) {
        PyObject *name = PyUnicode_InternFromString(ref_names[i]);
        if (name == NULL) return -1;
        const int rc = slot_offset(refs_type, name, &S->ref_offset[i]);
        Py_DECREF(name);
        if (rc < 0) return -1;
    }
    if (parse_spec(S, obs_spec, S->obs, &S->n_obs, 1, n_raw) < 0 ||
        parse_spec(S, row_spec, S->row, &S->n_row, 0, n_raw) < 0)
        return -1;
    Py_XSETREF(S->getters, Py_NewRef(getters));
    Py_XSETREF(S->thrust, Py_NewRef(thrust));
    Py_XSETREF(S->structure, Py_NewRef(structure));
    Py_XSETREF(S->sum, Py_NewRef(sum));
    Py_XSETREF(S->alpha_trim, Py_NewRef(alpha_trim));
    Py_XSETREF(S->dt, Py_NewRef(dt));
    Py_XSETREF(S->hdot_cmd_name, PyUnicode_InternFromString("hdot_cmd_fps"));
    Py_XSETREF(S->speed_cmd_name, PyUnicode_InternFromString("speed_cmd_kts"));
    if (S->hdot_cmd_name == NULL || S->speed_cmd_name == NULL) return -1;
    return 0;
}

static void Step_dealloc(Step *S)
{
    Py_XDECREF(S->getters);
    Py_XDECREF(S->thrust);
    Py_XDECREF(S->structure);
    Py_XDECREF(S->sum);
    Py_XDECREF(S->obs_type);
    Py_XDECREF(S->refs_type);
    Py_XDECREF(S->alpha_trim);
    Py_XDECREF(S->dt);
    Py_XDECREF(S->hdot_cmd_name);
    Py_XDECREF(S->speed_cmd_name);
    Py_TYPE(S)->tp_free((PyObject *)S);
}

/* step_fdms(runs, wows, watch, alive, pos, end) -> None or (pos, kind): the FDM-rate work of
   runner._run_scenario. Positions pos .. end-1 are (sub-step, vehicle) = divmod(pos, n) with n
   = len(runs): for each vehicle i still alive (alive[i]), runs[i]() (FGFDMExec.run); a false
   result stops here with kind 0 (the script ended); then, where watch[i] (no touchdown yet),
   wows[i]() > 0.5 stops here with kind 1 (touchdown). The caller handles the event, updates
   the flags and goes on from pos + 1. */
static PyObject *step_fdms(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 6 || !PyTuple_Check(args[0]) || !PyTuple_Check(args[1]) ||
        !PyByteArray_Check(args[2]) || !PyByteArray_Check(args[3])) {
        PyErr_SetString(PyExc_TypeError,
                        "step_fdms(tuple runs, tuple wows, bytearray watch, bytearray alive, "
                        "int pos, int end)");
        return NULL;
    }
    PyObject *runs = args[0], *wows = args[1];
    const Py_ssize_t n = PyTuple_GET_SIZE(runs);
    if (PyTuple_GET_SIZE(wows) != n || PyByteArray_GET_SIZE(args[2]) != n ||
        PyByteArray_GET_SIZE(args[3]) != n) {
        PyErr_SetString(PyExc_ValueError, "step_fdms: one entry per vehicle in each argument");
        return NULL;
    }
    const Py_ssize_t pos = PyLong_AsSsize_t(args[4]), end = PyLong_AsSsize_t(args[5]);
    if ((pos == -1 || end == -1) && PyErr_Occurred()) return NULL;
    if (n == 0) Py_RETURN_NONE;
    for (Py_ssize_t p = pos; p < end; p++) {
        const Py_ssize_t i = p % n;
        /* the flags are read at each step: the caller changes them between calls only */
        if (!PyByteArray_AS_STRING(args[3])[i]) continue;
        PyObject *r = PyObject_CallNoArgs(PyTuple_GET_ITEM(runs, i));
        if (r == NULL) return NULL;
        const int ok = PyObject_IsTrue(r);
        Py_DECREF(r);
        if (ok < 0) return NULL;
        if (!ok) return Py_BuildValue("(ni)", p, 0);
        if (PyByteArray_AS_STRING(args[2])[i]) {
            PyObject *w = PyObject_CallNoArgs(PyTuple_GET_ITEM(wows, i));
            if (w == NULL) return NULL;
            const double x = PyFloat_AsDouble(w);
            Py_DECREF(w);
            if (x == -1.0 && PyErr_Occurred()) return NULL;
            if (x > 0.5) return Py_BuildValue("(ni)", p, 1);
        }
    }
    Py_RETURN_NONE;
}

/* Throttle(throttle_trim_norm, thrust_trim_lbs, set_mode, set_throttle)(thrust_lbs or None):
   Vehicle.command_thrust (coordland/vehicle.py) with the same operations: None writes 0 to
   ap/throttle-mode (the autothrottle); a number writes 1 there and
   min(1, throttle_trim * sqrt(max(F, 0) / max(T_trim, 1))) to the external throttle. */
typedef struct {
    PyObject_HEAD
    double trim_norm, trim_lbs;
    PyObject *set_mode, *set_throttle;
} Throttle;

static int set_double(PyObject *setter, double x)
{
    PyObject *v = PyFloat_FromDouble(x);
    if (v == NULL) return -1;
    PyObject *r = PyObject_CallOneArg(setter, v);
    Py_DECREF(v);
    if (r == NULL) return -1;
    Py_DECREF(r);
    return 0;
}

static PyObject *Throttle_call(Throttle *T, PyObject *args, PyObject *kwds)
{
    PyObject *thrust;
    if (kwds != NULL && PyDict_GET_SIZE(kwds) > 0) {
        PyErr_SetString(PyExc_TypeError, "Throttle() takes one positional argument");
        return NULL;
    }
    if (!PyArg_ParseTuple(args, "O", &thrust)) return NULL;
    if (thrust == Py_None) {
        if (set_double(T->set_mode, 0.0) < 0) return NULL;
        Py_RETURN_NONE;
    }
    const double f = PyFloat_AsDouble(thrust);
    if (f == -1.0 && PyErr_Occurred()) return NULL;
    const double pos = 0.0 > f ? 0.0 : f;                          /* max(thrust, 0.0) */
    const double trim = 1.0 > T->trim_lbs ? 1.0 : T->trim_lbs;     /* max(trim, 1.0) */
    const double x = T->trim_norm * sqrt(pos / trim);
    const double throttle = x < 1.0 ? x : 1.0;                     /* min(1.0, x) */
    if (set_double(T->set_mode, 1.0) < 0 || set_double(T->set_throttle, throttle) < 0)
        return NULL;
    Py_RETURN_NONE;
}

static int Throttle_init(Throttle *T, PyObject *args, PyObject *kwds)
{
    PyObject *set_mode, *set_throttle;
    if (kwds != NULL && PyDict_GET_SIZE(kwds) > 0) {
        PyErr_SetString(PyExc_TypeError, "Throttle() takes positional arguments only");
        return -1;
    }
    if (!PyArg_ParseTuple(args, "ddOO", &T->trim_norm, &T->trim_lbs, &set_mode, &set_throttle))
        return -1;
    if (!PyCallable_Check(set_mode) || !PyCallable_Check(set_throttle)) {
        PyErr_SetString(PyExc_TypeError, "Throttle: the setters must be callables");
        return -1;
    }
    Py_XSETREF(T->set_mode, Py_NewRef(set_mode));
    Py_XSETREF(T->set_throttle, Py_NewRef(set_throttle));
    return 0;
}

static void Throttle_dealloc(Throttle *T)
{
    Py_XDECREF(T->set_mode);
    Py_XDECREF(T->set_throttle);
    Py_TYPE(T)->tp_free((PyObject *)T);
}

static PyTypeObject ThrottleType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "coordland._loop.Throttle",
    .tp_doc = "Vehicle.command_thrust through the bound writers of its two nodes",
    .tp_basicsize = sizeof(Throttle),
    .tp_itemsize = 0,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Throttle_init,
    .tp_dealloc = (destructor)Throttle_dealloc,
    .tp_call = (ternaryfunc)Throttle_call,
};

/* Maker(type, names)(*values): an instance of the slotted class ``type`` with the slots
   ``names`` set to ``values`` (all of them, in order), made as object.__new__ and filled as a
   dataclass's generated __init__ fills them (for a frozen one through object.__setattr__):
   for dataclasses without __post_init__, such as PitchCommand, the same object; about a
   fifth of the cost of the frozen __init__. */
typedef struct {
    PyObject_HEAD
    PyObject *type;
    Py_ssize_t n;
    Py_ssize_t offsets[16];
} Maker;

static PyObject *Maker_call(Maker *M, PyObject *args, PyObject *kwds)
{
    if ((kwds != NULL && PyDict_GET_SIZE(kwds) > 0) || PyTuple_GET_SIZE(args) != M->n) {
        PyErr_Format(PyExc_TypeError, "Maker: takes exactly %zd positional arguments", M->n);
        return NULL;
    }
    PyObject *obj = new_instance(M->type);
    if (obj == NULL) return NULL;
    for (Py_ssize_t i = 0; i < M->n; i++)
        set_slot(obj, M->offsets[i], Py_NewRef(PyTuple_GET_ITEM(args, i)));
    return obj;
}

static int Maker_init(Maker *M, PyObject *args, PyObject *kwds)
{
    PyObject *type, *names;
    if (kwds != NULL && PyDict_GET_SIZE(kwds) > 0) {
        PyErr_SetString(PyExc_TypeError, "Maker() takes positional arguments only");
        return -1;
    }
    if (!PyArg_ParseTuple(args, "O!O!", &PyType_Type, &type, &PyTuple_Type, &names)) return -1;
    if (PyTuple_GET_SIZE(names) > 16) {
        PyErr_SetString(PyExc_ValueError, "Maker: at most 16 fields");
        return -1;
    }
    M->n = PyTuple_GET_SIZE(names);
    for (Py_ssize_t i = 0; i < M->n; i++)
        if (slot_offset(type, PyTuple_GET_ITEM(names, i), &M->offsets[i]) < 0) return -1;
    Py_XSETREF(M->type, Py_NewRef(type));
    return 0;
}

static void Maker_dealloc(Maker *M)
{
    Py_XDECREF(M->type);
    Py_TYPE(M)->tp_free((PyObject *)M);
}

static PyTypeObject MakerType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "coordland._loop.Maker",
    .tp_doc = "Instances of a slotted dataclass from all its fields, positionally",
    .tp_basicsize = sizeof(Maker),
    .tp_itemsize = 0,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Maker_init,
    .tp_dealloc = (destructor)Maker_dealloc,
    .tp_call = (ternaryfunc)Maker_call,
};

/* row_dict(names, kinds, values) -> dict: RowEncoder.encode's conversions and its dict
   (coordland/log/writer.py), in its order: every float field through float() (PyNumber_Float:
   an exact float as it is), then every bool field through bool(), then every str field
   checked, then every int field through int(); then {name: value} in field order. kinds:
   b"f", b"b", b"s", b"i" per field; len(values) == len(names), which the caller checked. */
static PyObject *row_dict(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 3 || !PyTuple_Check(args[0]) || !PyBytes_Check(args[1]) ||
        PyBytes_GET_SIZE(args[1]) != PyTuple_GET_SIZE(args[0])) {
        PyErr_SetString(PyExc_TypeError, "row_dict(tuple names, bytes kinds, values)");
        return NULL;
    }
    PyObject *names = args[0];
    const char *kinds = PyBytes_AS_STRING(args[1]);
    const Py_ssize_t n = PyTuple_GET_SIZE(names);
    PyObject *seq = PySequence_Fast(args[2], "row_dict: values must be a sequence");
    if (seq == NULL) return NULL;
    if (PySequence_Fast_GET_SIZE(seq) != n) {
        Py_DECREF(seq);
        PyErr_SetString(PyExc_ValueError, "row_dict: one value per field");
        return NULL;
    }
    PyObject **items = PySequence_Fast_ITEMS(seq);
    PyObject *parts[MAX_FIELDS];
    if (n > MAX_FIELDS) {
        Py_DECREF(seq);
        PyErr_SetString(PyExc_ValueError, "row_dict: at most 64 fields");
        return NULL;
    }
    for (Py_ssize_t i = 0; i < n; i++) parts[i] = Py_NewRef(items[i]);
    Py_DECREF(seq);
    PyObject *out = NULL;
    for (Py_ssize_t i = 0; i < n; i++) { /* float fields */
        if (kinds[i] != 'f' || PyFloat_CheckExact(parts[i])) continue;
        PyObject *f = PyNumber_Float(parts[i]);
        if (f == NULL) goto done;
        Py_SETREF(parts[i], f);
    }
    for (Py_ssize_t i = 0; i < n; i++) { /* bool fields */
        if (kinds[i] != 'b' || PyBool_Check(parts[i])) continue;
        const int t = PyObject_IsTrue(parts[i]);
        if (t < 0) goto done;
        Py_SETREF(parts[i], Py_NewRef(t ? Py_True : Py_False));
    }
    for (Py_ssize_t i = 0; i < n; i++) { /* str fields */
        if (kinds[i] == 's' && !PyUnicode_Check(parts[i])) {
            PyErr_Format(PyExc_TypeError, "field %R expects a str, got %s",
                         PyTuple_GET_ITEM(names, i), Py_TYPE(parts[i])->tp_name);
            goto done;
        }
    }
    for (Py_ssize_t i = 0; i < n; i++) { /* int fields */
        if (kinds[i] != 'i' || PyLong_CheckExact(parts[i])) continue;
        PyObject *v = PyNumber_Long(parts[i]);
        if (v == NULL) goto done;
        Py_SETREF(parts[i], v);
    }
    out = PyDict_New();
    if (out == NULL) goto done;
    for (Py_ssize_t i = 0; i < n; i++) {
        if (PyDict_SetItem(out, PyTuple_GET_ITEM(names, i), parts[i]) < 0) {
            Py_CLEAR(out);
            goto done;
        }
    }
done:
    for (Py_ssize_t i = 0; i < n; i++) Py_DECREF(parts[i]);
    return out;
}

/* Appender(builder, stats, chunk_size, maybe_finalize, index_type, dumps): the run log's
   message appends (coordland/log/mcap_append.py MessageAppender.append is the reference, and
   the fallback), with the bookkeeping on mcap's objects done per batch instead of per message.
   Each append writes the Message record (opcode, length, channel id, sequence 0, log time,
   publish time = log time, the data) into a pending buffer of its own and keeps (channel, log
   time, offset); sync() moves the pending records, in order, into the chunk builder's buffer
   and does what MessageAppender.append would have done per message, in the same order: the
   file statistics (message start and end times, per-channel counts in their order of first
   appearance, message count), the chunk builder's times and message count, and each channel's
   message index (made on first use, in that order), each offset its record's position in the
   builder's buffer. Whoever reads or writes the chunk builder calls sync() first:
   ChunkWriter's chunk finalisation (so flush and finish), RunLogWriter._register (a channel or
   schema record enters the chunk). As MessageAppender, an append that takes the builder's
   buffer past chunk_size finishes the chunk (sync, then maybe_finalize, Writer's own check).
   append_row(channel, log_time, encoder, values): RowEncoder.encode (row_dict above, then
   dumps) followed by append. */

typedef struct {
    uint16_t channel;
    long long log_time;
    Py_ssize_t offset; /* in the pending buffer */
} Pending;

typedef struct {
    PyObject_HEAD
    PyObject *builder, *stats, *finalize, *index_type, *dumps;
    Py_ssize_t chunk_size;
    char *buf;
    Py_ssize_t len, cap;
    Pending *items;
    Py_ssize_t n, n_cap;
    Py_ssize_t base; /* the builder buffer's size when the pending records started; -1 unknown */
    long long max_log_time;
} Appender;

static PyObject *s_record_writer, *s_buffer, *s_tell, *s_write, *s_message_count,
    *s_message_start_time, *s_message_end_time, *s_channel_message_counts, *s_num_messages,
    *s_message_indices, *s_records, *s_channel_id, *s_names, *s_kinds;

static int intern_names(void)
{
    struct { PyObject **slot; const char *text; } names[] = {
        {&s_record_writer, "record_writer"}, {&s_buffer, "_buffer"}, {&s_tell, "tell"},
        {&s_write, "write"}, {&s_message_count, "message_count"},
        {&s_message_start_time, "message_start_time"},
        {&s_message_end_time, "message_end_time"},
        {&s_channel_message_counts, "channel_message_counts"},
        {&s_num_messages, "num_messages"}, {&s_message_indices, "message_indices"},
        {&s_records, "records"}, {&s_channel_id, "channel_id"}, {&s_names, "names"},
        {&s_kinds, "_kinds"},
    };
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        *names[i].slot = PyUnicode_InternFromString(names[i].text);
        if (*names[i].slot == NULL) return -1;
    }
    return 0;
}

static int Appender_init(Appender *A, PyObject *args, PyObject *kwds)
{
    PyObject *builder, *stats, *finalize, *index_type, *dumps;
    Py_ssize_t chunk_size;
    if (kwds != NULL && PyDict_GET_SIZE(kwds)) {
        PyErr_SetString(PyExc_TypeError, "Appender takes positional arguments only");
        return -1;
    }
    if (!PyArg_ParseTuple(args, "OOnOOO", &builder, &stats, &chunk_size, &finalize, &index_type,
                          &dumps))
        return -1;
    if (A->n) {
        PyErr_SetString(PyExc_ValueError, "Appender: records are pending");
        return -1;
    }
    Py_XSETREF(A->builder, Py_NewRef(builder));
    Py_XSETREF(A->stats, Py_NewRef(stats));
    Py_XSETREF(A->finalize, Py_NewRef(finalize));
    Py_XSETREF(A->index_type, Py_NewRef(index_type));
    Py_XSETREF(A->dumps, Py_NewRef(dumps));
    A->chunk_size = chunk_size;
    A->base = -1;
    A->max_log_time = -1;
    return 0;
}

static void Appender_dealloc(Appender *A)
{
    Py_XDECREF(A->builder);
    Py_XDECREF(A->stats);
    Py_XDECREF(A->finalize);
    Py_XDECREF(A->index_type);
    Py_XDECREF(A->dumps);
    PyMem_Free(A->buf);
    PyMem_Free(A->items);
    Py_TYPE(A)->tp_free((PyObject *)A);
}

/* the chunk builder's current record buffer (RecordBuilder.end replaces it with a new one) */
static PyObject *builder_buffer(Appender *A)
{
    PyObject *rw = PyObject_GetAttr(A->builder, s_record_writer);
    if (rw == NULL) return NULL;
    PyObject *buffer = PyObject_GetAttr(rw, s_buffer);
    Py_DECREF(rw);
    return buffer;
}

static int get_ll(PyObject *obj, PyObject *name, long long *out)
{
    PyObject *v = PyObject_GetAttr(obj, name);
    if (v == NULL) return -1;
    *out = PyLong_AsLongLong(v);
    Py_DECREF(v);
    return (*out == -1 && PyErr_Occurred()) ? -1 : 0;
}

static int set_ll(PyObject *obj, PyObject *name, long long value)
{
    PyObject *v = PyLong_FromLongLong(value);
    if (v == NULL) return -1;
    const int rc = PyObject_SetAttr(obj, name, v);
    Py_DECREF(v);
    return rc;
}

#define MAX_SYNC_CHANNELS 256

/* move the pending records into the chunk builder, as MessageAppender.append would have */
static int appender_sync(Appender *A)
{
    A->base = -1;
    if (A->n == 0) return 0;
    int rc = -1;
    PyObject *buffer = NULL, *view = NULL, *r = NULL, *counts = NULL, *indices = NULL;
    PyObject *lists[MAX_SYNC_CHANNELS];
    uint16_t seen[MAX_SYNC_CHANNELS];
    long long per[MAX_SYNC_CHANNELS];
    int n_seen = 0;
    buffer = builder_buffer(A);
    if (buffer == NULL) goto done;
    r = PyObject_CallMethodNoArgs(buffer, s_tell);
    if (r == NULL) goto done;
    const Py_ssize_t t0 = PyLong_AsSsize_t(r);
    Py_CLEAR(r);
    if (t0 == -1 && PyErr_Occurred()) goto done;
    view = PyMemoryView_FromMemory(A->buf, A->len, PyBUF_READ);
    if (view == NULL) goto done;
    r = PyObject_CallMethodOneArg(buffer, s_write, view);
    if (r == NULL) goto done;
    Py_CLEAR(r);
    /* Writer.add_message's file statistics */
    long long sc, ss, se, bn, bs, be;
    if (get_ll(A->stats, s_message_count, &sc) < 0 ||
        get_ll(A->stats, s_message_start_time, &ss) < 0 ||
        get_ll(A->stats, s_message_end_time, &se) < 0 ||
        get_ll(A->builder, s_num_messages, &bn) < 0 ||
        get_ll(A->builder, s_message_start_time, &bs) < 0 ||
        get_ll(A->builder, s_message_end_time, &be) < 0)
        goto done;
    counts = PyObject_GetAttr(A->stats, s_channel_message_counts);
    indices = PyObject_GetAttr(A->builder, s_message_indices);
    if (counts == NULL || indices == NULL) goto done;
    if (!PyDict_Check(indices)) {
        PyErr_SetString(PyExc_TypeError, "Appender: message_indices is not a dict");
        goto done;
    }
    for (Py_ssize_t k = 0; k < A->n; k++) {
        const Pending *p = &A->items[k];
        const long long t = p->log_time;
        if (sc == 0 || t < ss) ss = t;
        if (t > se) se = t;
        sc++;
        if (bn == 0 || t < bs) bs = t;
        if (t > be) be = t;
        bn++;
        int j = 0;
        while (j < n_seen && seen[j] != p->channel) j++;
        if (j == n_seen) { /* first message of this channel in this batch */
            if (n_seen == MAX_SYNC_CHANNELS) {
                PyErr_SetString(PyExc_ValueError, "Appender: too many channels in one batch");
                goto done;
            }
            PyObject *key = PyLong_FromLong(p->channel);
            if (key == NULL) goto done;
            /* channel_message_counts[channel] (a defaultdict(int): a new key is made here, in
               this order, as the first += would) */
            PyObject *c = PyObject_GetItem(counts, key);
            if (c == NULL) { Py_DECREF(key); goto done; }
            Py_DECREF(c);
            PyObject *index = PyDict_GetItemWithError(indices, key);
            if (index == NULL) {
                if (PyErr_Occurred()) { Py_DECREF(key); goto done; }
                PyObject *records = PyList_New(0), *kw = NULL, *empty = NULL;
                if (records != NULL) kw = Py_BuildValue("{sOsO}", "channel_id", key, "records", records);
                if (kw != NULL) empty = PyTuple_New(0);
                if (empty != NULL) index = PyObject_Call(A->index_type, empty, kw);
                Py_XDECREF(records);
                Py_XDECREF(kw);
                Py_XDECREF(empty);
                if (index == NULL || PyDict_SetItem(indices, key, index) < 0) {
                    Py_XDECREF(index);
                    Py_DECREF(key);
                    goto done;
                }
                Py_DECREF(index); /* the dict holds it */
            }
            Py_DECREF(key);
            PyObject *records = PyObject_GetAttr(index, s_records);
            if (records == NULL) goto done;
            if (!PyList_Check(records)) {
                Py_DECREF(records);
                PyErr_SetString(PyExc_TypeError, "Appender: MessageIndex.records is not a list");
                goto done;
            }
            seen[j] = p->channel;
            lists[j] = records; /* a new reference, released below */
            per[j] = 0;
            n_seen++;
        }
        per[j]++;
        PyObject *pair = Py_BuildValue("(Ln)", t, t0 + p->offset);
        if (pair == NULL) goto done;
        const int bad = PyList_Append(lists[j], pair);
        Py_DECREF(pair);
        if (bad) goto done;
    }
    for (int j = 0; j < n_seen; j++) {
        PyObject *key = PyLong_FromLong(seen[j]);
        if (key == NULL) goto done;
        PyObject *c = PyObject_GetItem(counts, key);
        PyObject *add = c == NULL ? NULL : PyLong_FromLongLong(per[j]);
        PyObject *sum = add == NULL ? NULL : PyNumber_Add(c, add);
        const int bad = sum == NULL || PyObject_SetItem(counts, key, sum) < 0;
        Py_XDECREF(c);
        Py_XDECREF(add);
        Py_XDECREF(sum);
        Py_DECREF(key);
        if (bad) goto done;
    }
    if (set_ll(A->stats, s_message_start_time, ss) < 0 ||
        set_ll(A->stats, s_message_end_time, se) < 0 ||
        set_ll(A->stats, s_message_count, sc) < 0 ||
        set_ll(A->builder, s_message_start_time, bs) < 0 ||
        set_ll(A->builder, s_message_end_time, be) < 0 ||
        set_ll(A->builder, s_num_messages, bn) < 0)
        goto done;
    rc = 0;
done:
    for (int j = 0; j < n_seen; j++) Py_DECREF(lists[j]);
    if (view != NULL) {
        PyObject *rel = PyObject_CallMethod(view, "release", NULL);
        Py_XDECREF(rel);
        if (rel == NULL && rc == 0) rc = -1;
        Py_DECREF(view);
    }
    Py_XDECREF(buffer);
    Py_XDECREF(r);
    Py_XDECREF(counts);
    Py_XDECREF(indices);
    A->n = 0; /* what was pending is in the builder, or the file is broken either way */
    A->len = 0;
    return rc;
}

static int appender_put(Appender *A, unsigned long channel, long long log_time,
                        const char *data, Py_ssize_t size)
{
    if (log_time > A->max_log_time) A->max_log_time = log_time;
    if (A->base < 0) {
        PyObject *buffer = builder_buffer(A);
        if (buffer == NULL) return -1;
        PyObject *r = PyObject_CallMethodNoArgs(buffer, s_tell);
        Py_DECREF(buffer);
        if (r == NULL) return -1;
        A->base = PyLong_AsSsize_t(r);
        Py_DECREF(r);
        if (A->base == -1 && PyErr_Occurred()) return -1;
    }
    const Py_ssize_t need = A->len + 31 + size;
    if (need > A->cap) {
        Py_ssize_t cap = A->cap ? A->cap : (Py_ssize_t)1 << 16;
        while (cap < need) cap *= 2;
        char *buf = PyMem_Realloc(A->buf, (size_t)cap);
        if (buf == NULL) { PyErr_NoMemory(); return -1; }
        A->buf = buf;
        A->cap = cap;
    }
    if (A->n == A->n_cap) {
        const Py_ssize_t cap = A->n_cap ? 2 * A->n_cap : 1024;
        Pending *items = PyMem_Realloc(A->items, (size_t)cap * sizeof(Pending));
        if (items == NULL) { PyErr_NoMemory(); return -1; }
        A->items = items;
        A->n_cap = cap;
    }
    A->items[A->n].channel = (uint16_t)channel;
    A->items[A->n].log_time = log_time;
    A->items[A->n].offset = A->len;
    A->n++;
    /* struct "<BQHIQQ": opcode 0x05, record length, channel id, sequence, log and publish time */
    unsigned char *h = (unsigned char *)A->buf + A->len;
    const uint64_t length = 2 + 4 + 8 + 8 + (uint64_t)size, t = (uint64_t)log_time;
    h[0] = 0x05;
    for (int i = 0; i < 8; i++) h[1 + i] = (unsigned char)(length >> (8 * i));
    h[9] = (unsigned char)channel;
    h[10] = (unsigned char)(channel >> 8);
    h[11] = h[12] = h[13] = h[14] = 0;
    for (int i = 0; i < 8; i++) h[15 + i] = h[23 + i] = (unsigned char)(t >> (8 * i));
    memcpy(A->buf + A->len + 31, data, (size_t)size);
    A->len = need;
    if (A->base + A->len > A->chunk_size) { /* Writer.__maybe_finalize_chunk */
        if (appender_sync(A) < 0) return -1;
        PyObject *r = PyObject_CallNoArgs(A->finalize);
        if (r == NULL) return -1;
        Py_DECREF(r);
    }
    return 0;
}

static int parse_head(PyObject *const *args, unsigned long *channel, long long *log_time)
{
    *channel = PyLong_AsUnsignedLong(args[0]);
    if (*channel == (unsigned long)-1 && PyErr_Occurred()) return -1;
    if (*channel > 0xFFFF) {
        PyErr_SetString(PyExc_OverflowError, "Appender: channel id must fit in 16 bits");
        return -1;
    }
    *log_time = PyLong_AsLongLong(args[1]);
    if (*log_time == -1 && PyErr_Occurred()) return -1;
    if (*log_time < 0) {
        PyErr_SetString(PyExc_OverflowError, "Appender: log time must be >= 0");
        return -1;
    }
    return 0;
}

static PyObject *Appender_append(Appender *A, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 3) {
        PyErr_SetString(PyExc_TypeError, "append(channel_id, log_time_ns, data)");
        return NULL;
    }
    unsigned long channel;
    long long log_time;
    if (parse_head(args, &channel, &log_time) < 0) return NULL;
    Py_buffer view;
    if (PyObject_GetBuffer(args[2], &view, PyBUF_SIMPLE) < 0) return NULL;
    const int rc = appender_put(A, channel, log_time, view.buf, view.len);
    PyBuffer_Release(&view);
    if (rc < 0) return NULL;
    Py_RETURN_NONE;
}

static PyObject *Appender_append_row(Appender *A, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 4) {
        PyErr_SetString(PyExc_TypeError, "append_row(channel_id, log_time_ns, encoder, values)");
        return NULL;
    }
    unsigned long channel;
    long long log_time;
    if (parse_head(args, &channel, &log_time) < 0) return NULL;
    PyObject *names = PyObject_GetAttr(args[2], s_names);
    if (names == NULL) return NULL;
    PyObject *kinds = PyObject_GetAttr(args[2], s_kinds);
    if (kinds == NULL) { Py_DECREF(names); return NULL; }
    PyObject *out = NULL, *dict = NULL, *data = NULL;
    const Py_ssize_t n_values = PyObject_Length(args[3]);
    if (n_values < 0) goto done;
    if (!PyTuple_Check(names) || n_values != PyTuple_GET_SIZE(names)) {
        /* RowEncoder.encode's message */
        if (!PyTuple_Check(names)) {
            PyErr_SetString(PyExc_TypeError, "append_row: encoder.names is not a tuple");
            goto done;
        }
        PyObject *sep = PyUnicode_FromString(", ");
        PyObject *joined = sep == NULL ? NULL : PyUnicode_Join(sep, names);
        if (joined != NULL)
            PyErr_Format(PyExc_ValueError, "expected %zd values (%U), got %zd",
                         PyTuple_GET_SIZE(names), joined, n_values);
        Py_XDECREF(sep);
        Py_XDECREF(joined);
        goto done;
    }
    PyObject *rd_args[3] = {names, kinds, args[3]};
    dict = row_dict(NULL, rd_args, 3);
    if (dict == NULL) goto done;
    data = PyObject_CallOneArg(A->dumps, dict);
    if (data == NULL) goto done;
    if (!PyBytes_Check(data)) {
        PyErr_SetString(PyExc_TypeError, "append_row: dumps did not return bytes");
        goto done;
    }
    if (appender_put(A, channel, log_time, PyBytes_AS_STRING(data), PyBytes_GET_SIZE(data)) < 0)
        goto done;
    out = Py_NewRef(Py_None);
done:
    Py_DECREF(names);
    Py_DECREF(kinds);
    Py_XDECREF(dict);
    Py_XDECREF(data);
    return out;
}

static PyObject *Appender_sync(Appender *A, PyObject *unused)
{
    (void)unused;
    if (appender_sync(A) < 0) return NULL;
    Py_RETURN_NONE;
}

static PyObject *Appender_get_max(Appender *A, void *closure)
{
    (void)closure;
    return PyLong_FromLongLong(A->max_log_time);
}

static PyObject *Appender_get_pending(Appender *A, void *closure)
{
    (void)closure;
    return PyLong_FromSsize_t(A->n);
}

static PyMethodDef Appender_methods[] = {
    {"append", (PyCFunction)(void (*)(void))Appender_append, METH_FASTCALL,
     "append(channel_id, log_time_ns, data): MessageAppender.append"},
    {"append_row", (PyCFunction)(void (*)(void))Appender_append_row, METH_FASTCALL,
     "append_row(channel_id, log_time_ns, encoder, values): append of encoder.encode(values)"},
    {"sync", (PyCFunction)Appender_sync, METH_NOARGS,
     "sync(): the pending records into the chunk builder (before anything else touches it)"},
    {NULL, NULL, 0, NULL},
};

static PyGetSetDef Appender_getset[] = {
    {"max_log_time_ns", (getter)Appender_get_max, NULL, "the latest log time appended", NULL},
    {"pending", (getter)Appender_get_pending, NULL, "records not yet in the chunk builder",
     NULL},
    {NULL, NULL, NULL, NULL, NULL},
};

static PyTypeObject AppenderType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "coordland._loop.Appender",
    .tp_doc = "The run log's message appends, the chunk builder's bookkeeping per batch",
    .tp_basicsize = sizeof(Appender),
    .tp_itemsize = 0,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Appender_init,
    .tp_dealloc = (destructor)Appender_dealloc,
    .tp_methods = Appender_methods,
    .tp_getset = Appender_getset,
};

/* ErrorMap(map, new_command, alpha_filter, damper, integral, kq_deg_per_dps, damper_limit_deg,
   ki_deg_per_ft, integral_limit_deg, alpha_tau_s, lift, alpha0_deg, lift_gain, lift_tau_s,
   lift_limit_deg):
   ErrorMapController.step
   (controllers/error_map.py) after its first step and off the wheels, for a controller whose
   map is the pure callable ``map`` and which blends nothing in (_extra is the base's). The
   gains are the Augmentation's (exact floats, checked by the caller); the flags say which
   loops fly. .step(ctrl, obs) reads the Observation and its References, reads and writes the
   controller's alpha_ref_deg, qbar_ref_psf and integral_deg, fills ctrl._tel in place with the same keys in
   the same order, and returns new_command(elevator, tvc, None, None): the Python step's
   operations in its order (max/min as Python's: the first argument unless the second compares
   past it), so the same bits (of a NaN result, the payload and sign may differ: the compiler
   may swap a sum's operands; a NaN is null in the log either way). Anything it does not take (an Observation field, a reference
   or a stored value that is not an exact float, a map result that is not a pair of exact
   floats) returns NotImplemented before anything is written, and the Python step runs. */
typedef struct {
    PyObject_HEAD
    PyObject *map, *new_command;
    int alpha_filter, damper, integral, lift;
    double kq, damper_limit, ki, integral_limit, alpha_tau, alpha0, lift_gain, lift_tau,
        lift_limit;
} ErrorMap;

static PyObject *s_refs, *s_dt_s, *s_alpha_deg, *s_gamma_deg, *s_hdot_fps, *s_q_dps,
    *s_alpha_d_deg, *s_gamma_d_deg, *s_hdot_d_fps, *s_alpha_ref_deg, *s_integral_deg,
    *s_trim_elevator_deg, *s_tel, *t_on_ground, *t_e_alpha, *t_e_gamma, *t_e_hdot, *t_u_tvc,
    *t_u_elev, *t_integral, *t_damper, *t_alpha_d, *t_trim, *s_qbar_psf, *s_qbar_ref_psf,
    *t_lift;

static int intern_error_map_names(void)
{
    struct { PyObject **slot; const char *text; } names[] = {
        {&s_refs, "refs"}, {&s_dt_s, "dt_s"}, {&s_alpha_deg, "alpha_deg"},
        {&s_gamma_deg, "gamma_deg"}, {&s_hdot_fps, "hdot_fps"}, {&s_q_dps, "q_dps"},
        {&s_alpha_d_deg, "alpha_d_deg"}, {&s_gamma_d_deg, "gamma_d_deg"},
        {&s_hdot_d_fps, "hdot_d_fps"}, {&s_alpha_ref_deg, "alpha_ref_deg"},
        {&s_integral_deg, "integral_deg"}, {&s_trim_elevator_deg, "trim_elevator_deg"},
        {&s_tel, "_tel"}, {&t_on_ground, "on_ground"}, {&t_e_alpha, "e_alpha_deg"},
        {&t_e_gamma, "e_gamma_deg"}, {&t_e_hdot, "e_hdot_fps"}, {&t_u_tvc, "u_tvc_deg"},
        {&t_u_elev, "u_elevator_deg"}, {&t_integral, "integral_deg"},
        {&t_damper, "damper_deg"}, {&t_alpha_d, "alpha_d_deg"},
        {&t_trim, "trim_elevator_deg"}, {&s_qbar_psf, "qbar_psf"},
        {&s_qbar_ref_psf, "qbar_ref_psf"}, {&t_lift, "lift_alpha_deg"},
    };
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) {
        *names[i].slot = PyUnicode_InternFromString(names[i].text);
        if (*names[i].slot == NULL) return -1;
    }
    return 0;
}

static int ErrorMap_init(ErrorMap *E, PyObject *args, PyObject *kwds)
{
    PyObject *map, *new_command;
    int af, dm, ig, lf;
    double kq, dl, ki, il, tau, a0, lg, lt, ll;
    if (kwds != NULL && PyDict_GET_SIZE(kwds)) {
        PyErr_SetString(PyExc_TypeError, "ErrorMap takes positional arguments only");
        return -1;
    }
    if (!PyArg_ParseTuple(args, "OOpppdddddpdddd", &map, &new_command, &af, &dm, &ig, &kq, &dl,
                          &ki, &il, &tau, &lf, &a0, &lg, &lt, &ll))
        return -1;
    Py_XSETREF(E->map, Py_NewRef(map));
    Py_XSETREF(E->new_command, Py_NewRef(new_command));
    E->alpha_filter = af;
    E->damper = dm;
    E->integral = ig;
    E->kq = kq;
    E->damper_limit = dl;
    E->ki = ki;
    E->integral_limit = il;
    E->alpha_tau = tau;
    E->lift = lf;
    E->alpha0 = a0;
    E->lift_gain = lg;
    E->lift_tau = lt;
    E->lift_limit = ll;
    return 0;
}

static void ErrorMap_dealloc(ErrorMap *E)
{
    Py_XDECREF(E->map);
    Py_XDECREF(E->new_command);
    Py_TYPE(E)->tp_free((PyObject *)E);
}

/* attribute ``name`` of ``obj`` as a double, if it is an exact float; 1 taken, 0 not, -1 error */
static int exact_float(PyObject *obj, PyObject *name, double *out, PyObject **keep)
{
    PyObject *v = PyObject_GetAttr(obj, name);
    if (v == NULL) return -1;
    if (!PyFloat_CheckExact(v)) {
        Py_DECREF(v);
        return 0;
    }
    *out = PyFloat_AS_DOUBLE(v);
    if (keep != NULL) *keep = v;
    else Py_DECREF(v);
    return 1;
}

/* a filter state attribute ``name`` of ``obj``: None (not started yet) gives ``start``, an exact
   float its value; 1 taken, 0 not (anything else), -1 error */
static int state_float(PyObject *obj, PyObject *name, double start, double *out)
{
    PyObject *v = PyObject_GetAttr(obj, name);
    if (v == NULL) return -1;
    int taken = 1;
    if (v == Py_None) *out = start;
    else if (PyFloat_CheckExact(v)) *out = PyFloat_AS_DOUBLE(v);
    else taken = 0;
    Py_DECREF(v);
    return taken;
}

/* Python's max(-lim, min(lim, v)) on floats: min(a, b) is b if b < a else a; max(a, b) is b
   if b > a else a */
static inline double bound(double lim, double v)
{
    const double m = v < lim ? v : lim;
    const double neg = -lim;
    return m > neg ? m : neg;
}

static PyObject *ErrorMap_step(ErrorMap *E, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 2) {
        PyErr_SetString(PyExc_TypeError, "step(controller, observation)");
        return NULL;
    }
    PyObject *ctrl = args[0], *obs = args[1];
    PyObject *refs = NULL, *trim = NULL, *tel = NULL, *u = NULL, *result = NULL;
    PyObject *o_alpha_d = NULL, *o_integral = NULL, *o_damper = NULL, *o_e[3] = {NULL, NULL, NULL};
    PyObject *o_elev = NULL, *args3[3], *o_alpha_ref = NULL, *o_qref = NULL, *o_lift = NULL;
    double dt, alpha, gamma, hdot, q = 0.0, ad, gd, hd, a_ref = 0.0, integral, trim_v;
    double qbar = 0.0, q_ref = 0.0;
    int taken;
#define TAKE(obj, name, out, keep)                                                             \
    do {                                                                                       \
        taken = exact_float((obj), (name), (out), (keep));                                     \
        if (taken < 0) goto done;                                                              \
        if (taken == 0) goto not_taken;                                                        \
    } while (0)
    refs = PyObject_GetAttr(obs, s_refs);
    if (refs == NULL) goto done;
    TAKE(obs, s_dt_s, &dt, NULL);
    TAKE(obs, s_alpha_deg, &alpha, NULL);
    TAKE(obs, s_gamma_deg, &gamma, NULL);
    TAKE(obs, s_hdot_fps, &hdot, NULL);
    if (E->damper) TAKE(obs, s_q_dps, &q, NULL);
    if (E->lift) TAKE(obs, s_qbar_psf, &qbar, NULL);
    TAKE(refs, s_alpha_d_deg, &ad, (E->alpha_filter || E->lift) ? NULL : &o_alpha_d);
    TAKE(refs, s_gamma_d_deg, &gd, NULL);
    TAKE(refs, s_hdot_d_fps, &hd, NULL);
    TAKE(ctrl, s_trim_elevator_deg, &trim_v, &trim);
    TAKE(ctrl, s_integral_deg, &integral, &o_integral);
    if (E->alpha_filter) {
        taken = state_float(ctrl, s_alpha_ref_deg, ad, &a_ref);
        if (taken < 0) goto done;
        if (taken == 0) goto not_taken;
    }
    const double qb = 1.0 > qbar ? 1.0 : qbar; /* max(obs.qbar_psf, 1.0) */
    if (E->lift) {
        taken = state_float(ctrl, s_qbar_ref_psf, qb, &q_ref);
        if (taken < 0) goto done;
        if (taken == 0) goto not_taken;
    }
    tel = PyObject_GetAttr(ctrl, s_tel);
    if (tel == NULL) goto done;
    if (!PyDict_CheckExact(tel)) goto not_taken;
    double alpha_d = ad;
    if (E->alpha_filter) {
        alpha_d = a_ref + (alpha - a_ref) * dt / (E->alpha_tau + dt);
        o_alpha_ref = PyFloat_FromDouble(alpha_d);
        if (o_alpha_ref == NULL) goto done;
    }
    double lift = 0.0;
    if (E->lift) { /* hold the lift through a change of dynamic pressure (a horizontal gust) */
        q_ref = q_ref + (qb - q_ref) * dt / (E->lift_tau + dt);
        lift = bound(E->lift_limit, E->lift_gain * (ad - E->alpha0) * (q_ref / qb - 1.0));
        alpha_d += lift;
        o_qref = PyFloat_FromDouble(q_ref);
        if (o_qref == NULL) goto done;
    }
    o_lift = PyFloat_FromDouble(lift);
    if (o_lift == NULL) goto done;
    if (E->lift) o_alpha_d = PyFloat_FromDouble(alpha_d);
    else if (E->alpha_filter) o_alpha_d = Py_NewRef(o_alpha_ref);
    if (o_alpha_d == NULL) goto done;
    const double e[3] = {alpha - alpha_d, gamma - gd, hdot - hd};
    for (int i = 0; i < 3; i++) {
        o_e[i] = PyFloat_FromDouble(e[i]);
        if (o_e[i] == NULL) goto done;
        args3[i] = o_e[i];
    }
    u = PyObject_Vectorcall(E->map, args3, 3, NULL);
    if (u == NULL) goto done;
    if (!PyTuple_CheckExact(u) || PyTuple_GET_SIZE(u) != 2 ||
        !PyFloat_CheckExact(PyTuple_GET_ITEM(u, 0)) || !PyFloat_CheckExact(PyTuple_GET_ITEM(u, 1)))
        goto not_taken; /* nothing written yet: the Python step runs (the map is pure) */
    /* from here on, the Python step's writes */
    if (E->alpha_filter && PyObject_SetAttr(ctrl, s_alpha_ref_deg, o_alpha_ref) < 0) goto done;
    if (E->lift && PyObject_SetAttr(ctrl, s_qbar_ref_psf, o_qref) < 0) goto done;
    double damper = 0.0;
    if (E->damper) damper = bound(E->damper_limit, E->kq * q);
    o_damper = PyFloat_FromDouble(damper);
    if (o_damper == NULL) goto done;
    if (E->integral) {
        integral = bound(E->integral_limit, integral + E->ki * e[2] * dt);
        Py_SETREF(o_integral, PyFloat_FromDouble(integral));
        if (o_integral == NULL || PyObject_SetAttr(ctrl, s_integral_deg, o_integral) < 0)
            goto done;
    }
    PyObject *tvc = PyTuple_GET_ITEM(u, 0), *u1 = PyTuple_GET_ITEM(u, 1);
    o_elev = PyFloat_FromDouble(trim_v + PyFloat_AS_DOUBLE(u1) + damper + integral);
    if (o_elev == NULL) goto done;
    if (PyDict_SetItem(tel, t_on_ground, Py_False) < 0 ||
        PyDict_SetItem(tel, t_e_alpha, o_e[0]) < 0 || PyDict_SetItem(tel, t_e_gamma, o_e[1]) < 0 ||
        PyDict_SetItem(tel, t_e_hdot, o_e[2]) < 0 || PyDict_SetItem(tel, t_u_tvc, tvc) < 0 ||
        PyDict_SetItem(tel, t_u_elev, u1) < 0 || PyDict_SetItem(tel, t_integral, o_integral) < 0 ||
        PyDict_SetItem(tel, t_damper, o_damper) < 0 ||
        PyDict_SetItem(tel, t_alpha_d, o_alpha_d) < 0 ||
        PyDict_SetItem(tel, t_lift, o_lift) < 0 ||
        PyDict_SetItem(tel, t_trim, trim) < 0)
        goto done;
    PyObject *cargs[4] = {o_elev, tvc, Py_None, Py_None};
    result = PyObject_Vectorcall(E->new_command, cargs, 4, NULL);
    goto done;
not_taken:
    result = Py_NewRef(Py_NotImplemented);
done:
#undef TAKE
    Py_XDECREF(refs);
    Py_XDECREF(trim);
    Py_XDECREF(tel);
    Py_XDECREF(u);
    Py_XDECREF(o_alpha_d);
    Py_XDECREF(o_alpha_ref);
    Py_XDECREF(o_qref);
    Py_XDECREF(o_lift);
    Py_XDECREF(o_integral);
    Py_XDECREF(o_damper);
    Py_XDECREF(o_elev);
    for (int i = 0; i < 3; i++) Py_XDECREF(o_e[i]);
    return result;
}

static PyMethodDef ErrorMap_methods[] = {
    {"step", (PyCFunction)(void (*)(void))ErrorMap_step, METH_FASTCALL,
     "step(controller, observation) -> PitchCommand, or NotImplemented (the Python step)"},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject ErrorMapType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "coordland._loop.ErrorMap",
    .tp_doc = "ErrorMapController.step after the first step, off the wheels",
    .tp_basicsize = sizeof(ErrorMap),
    .tp_itemsize = 0,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)ErrorMap_init,
    .tp_dealloc = (destructor)ErrorMap_dealloc,
    .tp_methods = ErrorMap_methods,
};

/* pack_index(pairs) -> bytes: the (log time, offset) pairs of a message index as consecutive
   little-endian uint64, what struct.pack(f"<{2 * len(pairs)}Q", *[x for p in pairs for x in
   p]) gives (ChunkWriter's chunk finalisation, coordland/log/mcap_append.py); a pair that is
   not two ints in 0 .. 2**64 - 1 raises as struct would (struct.error there, OverflowError,
   TypeError or ValueError here). */
static PyObject *pack_index(PyObject *self, PyObject *arg)
{
    (void)self;
    if (!PyList_Check(arg)) {
        PyErr_SetString(PyExc_TypeError, "pack_index(list of (int, int) pairs)");
        return NULL;
    }
    const Py_ssize_t n = PyList_GET_SIZE(arg);
    PyObject *out = PyBytes_FromStringAndSize(NULL, 16 * n);
    if (out == NULL) return NULL;
    unsigned char *w = (unsigned char *)PyBytes_AS_STRING(out);
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *p = PyList_GET_ITEM(arg, i);
        if (!PyTuple_Check(p) || PyTuple_GET_SIZE(p) != 2) {
            Py_DECREF(out);
            PyErr_SetString(PyExc_ValueError, "pack_index: every entry is a (log time, offset) pair");
            return NULL;
        }
        for (int k = 0; k < 2; k++) {
            PyObject *v = PyTuple_GET_ITEM(p, k);
            if (!PyLong_Check(v)) {
                Py_DECREF(out);
                PyErr_SetString(PyExc_TypeError, "pack_index: an entry is not an int");
                return NULL;
            }
            const unsigned long long x = PyLong_AsUnsignedLongLong(v);
            if (x == (unsigned long long)-1 && PyErr_Occurred()) {
                Py_DECREF(out);
                return NULL;
            }
            for (int b = 0; b < 8; b++) *w++ = (unsigned char)(x >> (8 * b));
        }
    }
    return out;
}


/* pose(name, raw, consts) -> runner._pose's tuple (name, east_m, north_m, up_m, phi_rad,
   theta_rad, psi_rad), consts = (ref_lat_deg, ref_lon_deg, elevation_ft, earth_radius_m,
   ft_to_m, i_lat, i_lon, i_h_sl, i_phi, i_theta, i_psi): geo.north_east_m and math.radians
   (x * (pi / 180)) with the same operations in the same order, libm's cos as math.cos
   (tests/unit/test_loop_kernel.py). */
static PyObject *pose(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 3 || !PyList_CheckExact(args[1]) || !PyTuple_CheckExact(args[2]) ||
        PyTuple_GET_SIZE(args[2]) != 11) {
        PyErr_SetString(PyExc_TypeError, "pose(name, raw list, 11 constants)");
        return NULL;
    }
    PyObject *raw = args[1], *consts = args[2];
    double c[5];
    Py_ssize_t ix[6];
    for (int i = 0; i < 5; i++) {
        c[i] = PyFloat_AsDouble(PyTuple_GET_ITEM(consts, i));
        if (c[i] == -1.0 && PyErr_Occurred()) return NULL;
    }
    for (int i = 0; i < 6; i++) {
        ix[i] = PyLong_AsSsize_t(PyTuple_GET_ITEM(consts, 5 + i));
        if (ix[i] == -1 && PyErr_Occurred()) return NULL;
        if (ix[i] < 0 || ix[i] >= PyList_GET_SIZE(raw) ||
            !PyFloat_Check(PyList_GET_ITEM(raw, ix[i]))) {
            PyErr_SetString(PyExc_TypeError, "pose(): raw must be a list of floats");
            return NULL;
        }
    }
    static const double deg_to_rad = 3.14159265358979323846 / 180.0; /* math.radians */
    const double ref_lat = c[0], ref_lon = c[1], elevation = c[2], radius = c[3], ft = c[4];
    const double north = ((raw_at(raw, ix[0]) - ref_lat) * deg_to_rad) * radius;
    const double east = (((raw_at(raw, ix[1]) - ref_lon) * deg_to_rad) * radius) *
                        cos(ref_lat * deg_to_rad);
    const double up = (raw_at(raw, ix[2]) - elevation) * ft;
    return Py_BuildValue("(Odddddd)", args[0], east, north, up, raw_at(raw, ix[3]) * deg_to_rad,
                         raw_at(raw, ix[4]) * deg_to_rad, raw_at(raw, ix[5]) * deg_to_rad);
}

static PyMethodDef module_methods[] = {
    {"row_dict", (PyCFunction)(void (*)(void))row_dict, METH_FASTCALL,
     "row_dict(names, kinds, values) -> RowEncoder.encode's dict of the values"},
    {"pack_index", (PyCFunction)pack_index, METH_O,
     "pack_index(pairs) -> bytes: a message index's pairs as little-endian uint64"},
    {"pose", (PyCFunction)(void (*)(void))pose, METH_FASTCALL,
     "pose(name, raw, consts) -> runner._pose's /tf pose"},
    {"step_fdms", (PyCFunction)(void (*)(void))step_fdms, METH_FASTCALL,
     "step_fdms(runs, wows, watch, alive, pos, end) -> None or (pos, kind) at an event"},
    {NULL, NULL, 0, NULL},
};

static PyMethodDef Step_methods[] = {
    {"read", (PyCFunction)Step_read, METH_NOARGS, "read() -> (raw, ok)"},
    {"observe", (PyCFunction)(void (*)(void))Step_observe, METH_FASTCALL,
     "observe(raw, guidance, flare_hdot) -> (References, Observation)"},
    {"state_row", (PyCFunction)(void (*)(void))Step_state_row, METH_FASTCALL,
     "state_row(raw, refs, h_ref, t_s) -> the /V/state values"},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject StepType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "coordland._loop.Step",
    .tp_doc = "The runner's per-vehicle state read, checks, references, observation, state row",
    .tp_basicsize = sizeof(Step),
    .tp_itemsize = 0,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Step_init,
    .tp_dealloc = (destructor)Step_dealloc,
    .tp_methods = Step_methods,
};


/* Tail(flight, step, throttle, telemetry, message, state, command, topic, schema_name,
        schema, name, dt_s, i_qbar, i_thrust, i_tvc): the usual rest of a vehicle's controller step in
   runner._control_step once the controller has returned ``cmd``, for a flight whose compiled
   allocation step (controllers/allocation/_wls.c) is in place. ``run(cmd, t_s, raw, refs,
   h_ref)`` is, in the same order and with the same objects:

       _finite_command(cmd)                 (elevator and tvc finite floats, dcm None or one)
       _apply(f, cmd, raw, t_s, dt_s)       (the allocation step's apply, its row as
                                             f.command; then, where a thrust is commanded now
                                             or was at the last step, throttle(thrust) and
                                             f.thrust_commanded: _apply calls the throttle
                                             first, but the two write different JSBSim
                                             properties and nothing runs in between, so the
                                             order leaves the same state, and the apply may
                                             still decline before anything is written)
       telemetry = telemetry()
       if telemetry is not None: message(topic, t_s, {"t_s": t_s, **telemetry}, schema_name,
                                         schema)
       state(name, t_s, step.state_row(raw, refs, h_ref, t_s))
       command(name, t_s, f.command)

   and returns True. Where the command is not that case (a deflection None, a non-finite value,
   no allocation step, or one that declines the inputs: nothing done then either), it does nothing and returns False, and the
   caller runs the Python path, the reference (tests/sim/test_compiled_loop.py). */
typedef struct {
    PyObject_HEAD
    PyObject *flight, *step, *throttle, *telemetry, *message, *state, *command, *topic,
        *schema_name, *schema, *name, *dt;
    Py_ssize_t i_qbar, i_thrust, i_tvc;
} Tail;

/* the object fields, in Tail_init's order */
#define TAIL_FIELDS(T)                                                                    \
    {&(T)->flight, &(T)->step, &(T)->throttle, &(T)->telemetry, &(T)->message, &(T)->state, \
     &(T)->command, &(T)->topic, &(T)->schema_name, &(T)->schema, &(T)->name, &(T)->dt}


static PyObject *s_allocation_step, *s_thrust_commanded, *s_command, *s_elevator_deg,
    *s_tvc_deg, *s_dcm, *s_thrust_lbs, *s_apply, *s_t_s;

static int intern_tail_names(void)
{
    struct {
        PyObject **slot;
        const char *text;
    } names[] = {
        {&s_allocation_step, "allocation_step"}, {&s_thrust_commanded, "thrust_commanded"},
        {&s_command, "command"}, {&s_elevator_deg, "elevator_deg"}, {&s_tvc_deg, "tvc_deg"},
        {&s_dcm, "dcm"}, {&s_thrust_lbs, "thrust_lbs"}, {&s_apply, "apply"}, {&s_t_s, "t_s"},
    };
    for (size_t i = 0; i < sizeof(names) / sizeof(names[0]); i++) {
        *names[i].slot = PyUnicode_InternFromString(names[i].text);
        if (*names[i].slot == NULL) return -1;
    }
    return 0;
}

static int Tail_init(Tail *T, PyObject *args, PyObject *kwds)
{
    if (kwds != NULL && PyDict_GET_SIZE(kwds) > 0) {
        PyErr_SetString(PyExc_TypeError, "Tail() takes positional arguments only");
        return -1;
    }
    PyObject *flight, *step, *throttle, *telemetry, *message, *state, *command, *topic,
        *schema_name, *schema, *name, *dt;
    Py_ssize_t i_qbar, i_thrust, i_tvc;
    if (!PyArg_ParseTuple(args, "OO!OOOOOOOOOO!nnn", &flight, &StepType, &step, &throttle,
                          &telemetry, &message, &state, &command, &topic, &schema_name, &schema,
                          &name, &PyFloat_Type, &dt, &i_qbar, &i_thrust, &i_tvc))
        return -1;
    const Py_ssize_t n_raw = PyTuple_GET_SIZE(((Step *)step)->getters) + 1;
    if (i_qbar < 0 || i_qbar >= n_raw || i_thrust < 0 || i_thrust >= n_raw || i_tvc < 0 ||
        i_tvc >= n_raw) {
        PyErr_SetString(PyExc_ValueError, "Tail: an index is outside the state");
        return -1;
    }
    PyObject **fields[] = TAIL_FIELDS(T);
    PyObject *values[] = {flight, step, throttle, telemetry, message, state, command, topic, schema_name,
                          schema, name, dt};
    for (size_t i = 0; i < sizeof(values) / sizeof(values[0]); i++)
        Py_XSETREF(*fields[i], Py_NewRef(values[i]));
    T->i_qbar = i_qbar;
    T->i_thrust = i_thrust;
    T->i_tvc = i_tvc;
    return 0;
}

/* The Tail holds its flight and the flight holds its Tail (Flight.tail): the collector must
   see that cycle (tp_traverse, tp_clear), or every run's flights, with their vehicles and
   FDMs, would stay alive in a process that flies many runs (a tuning worker) */
static int Tail_traverse(Tail *T, visitproc visit, void *arg)
{
    PyObject **fields[] = TAIL_FIELDS(T);
    for (size_t i = 0; i < sizeof(fields) / sizeof(fields[0]); i++) Py_VISIT(*fields[i]);
    return 0;
}

static int Tail_clear(Tail *T)
{
    PyObject **fields[] = TAIL_FIELDS(T);
    for (size_t i = 0; i < sizeof(fields) / sizeof(fields[0]); i++) Py_CLEAR(*fields[i]);
    return 0;
}

static void Tail_dealloc(Tail *T)
{
    PyObject_GC_UnTrack(T);
    Tail_clear(T);
    Py_TYPE(T)->tp_free((PyObject *)T);
}

/* a finite exact float (the usual command value) */
static inline int finite_float(PyObject *v)
{
    return PyFloat_CheckExact(v) && isfinite(PyFloat_AS_DOUBLE(v));
}

static PyObject *call_log(PyObject *method, PyObject *const *args, size_t n)
{
    PyObject *r = PyObject_Vectorcall(method, args, n, NULL);
    if (r == NULL) return NULL;
    Py_DECREF(r);
    return Py_None;
}

static PyObject *Tail_run(Tail *T, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 5) {
        PyErr_Format(PyExc_TypeError, "run() takes 5 arguments (%zd given)", nargs);
        return NULL;
    }
    if (T->step == NULL) Py_RETURN_FALSE; /* never initialised, or cleared: the Python path */
    PyObject *cmd = args[0], *t_s = args[1], *raw = args[2], *refs = args[3], *h_ref = args[4];
    Step *S = (Step *)T->step;
    if (check_raw(S, raw) < 0) return NULL;
    PyObject *e = NULL, *tv = NULL, *dcm = NULL, *thrust = NULL, *alloc = NULL, *row = NULL;
    PyObject *result = Py_False;
    if ((e = PyObject_GetAttr(cmd, s_elevator_deg)) == NULL ||
        (tv = PyObject_GetAttr(cmd, s_tvc_deg)) == NULL ||
        (dcm = PyObject_GetAttr(cmd, s_dcm)) == NULL ||
        (thrust = PyObject_GetAttr(cmd, s_thrust_lbs)) == NULL)
        goto fail;
    if (!finite_float(e) || !finite_float(tv) || !(dcm == Py_None || finite_float(dcm)) ||
        !(thrust == Py_None || finite_float(thrust)))
        goto done; /* the Python path: its checks, its messages */
    PyObject *commanded = PyObject_GetAttr(T->flight, s_thrust_commanded);
    if (commanded == NULL) goto fail;
    Py_DECREF(commanded);
    if (commanded != Py_False && commanded != Py_True) goto done;
    if ((alloc = PyObject_GetAttr(T->flight, s_allocation_step)) == NULL) goto fail;
    if (alloc == Py_None) goto done;
    {
        PyObject *a[9] = {alloc, t_s, PyList_GET_ITEM(raw, T->i_qbar),
                          PyList_GET_ITEM(raw, T->i_thrust), PyList_GET_ITEM(raw, T->i_tvc), e,
                          tv, dcm, T->dt};
        row = PyObject_VectorcallMethod(s_apply, a, 9 | PY_VECTORCALL_ARGUMENTS_OFFSET, NULL);
    }
    if (row == NULL) goto fail;
    if (row == Py_None) goto done; /* declined, with nothing written: the Python path */
    result = Py_True;              /* from here on, the step is this one's */
    if (thrust != Py_None || commanded == Py_True) { /* u = [F, M]: the engines (Eq. 16) */
        PyObject *r = PyObject_CallOneArg(T->throttle, thrust);
        if (r == NULL) goto fail;
        Py_DECREF(r);
        if (PyObject_SetAttr(T->flight, s_thrust_commanded,
                             thrust != Py_None ? Py_True : Py_False) < 0)
            goto fail;
    }
    if (PyObject_SetAttr(T->flight, s_command, row) < 0) goto fail;
    PyObject *tel = PyObject_CallNoArgs(T->telemetry);
    if (tel == NULL) goto fail;
    if (tel != Py_None) {
        PyObject *payload = PyDict_New();
        if (payload == NULL || PyDict_SetItem(payload, s_t_s, t_s) < 0 ||
            PyDict_Update(payload, tel) < 0) {
            Py_XDECREF(payload);
            Py_DECREF(tel);
            goto fail;
        }
        PyObject *m[5] = {T->topic, t_s, payload, T->schema_name, T->schema};
        PyObject *r = call_log(T->message, m, 5);
        Py_DECREF(payload);
        if (r == NULL) {
            Py_DECREF(tel);
            goto fail;
        }
    }
    Py_DECREF(tel);
    {
        PyObject *ra[4] = {raw, refs, h_ref, t_s};
        PyObject *state_row = Step_state_row(S, ra, 4);
        if (state_row == NULL) goto fail;
        PyObject *st[3] = {T->name, t_s, state_row};
        PyObject *r = call_log(T->state, st, 3);
        Py_DECREF(state_row);
        if (r == NULL) goto fail;
    }
    {
        PyObject *c[3] = {T->name, t_s, row};
        if (call_log(T->command, c, 3) == NULL) goto fail;
    }
done:
    Py_XDECREF(e);
    Py_XDECREF(tv);
    Py_XDECREF(dcm);
    Py_XDECREF(thrust);
    Py_XDECREF(alloc);
    Py_XDECREF(row);
    return Py_NewRef(result);
fail:
    Py_XDECREF(e);
    Py_XDECREF(tv);
    Py_XDECREF(dcm);
    Py_XDECREF(thrust);
    Py_XDECREF(alloc);
    Py_XDECREF(row);
    return NULL;
}

static PyMethodDef Tail_methods[] = {
    {"run", (PyCFunction)(void (*)(void))Tail_run, METH_FASTCALL,
     "run(cmd, t_s, raw, refs, h_ref) -> True (done) or False (the Python path's case)"},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject TailType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "coordland._loop.Tail",
    .tp_doc = "The usual rest of a vehicle's controller step after the controller returned",
    .tp_basicsize = sizeof(Tail),
    .tp_itemsize = 0,
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_HAVE_GC,
    .tp_traverse = (traverseproc)Tail_traverse,
    .tp_clear = (inquiry)Tail_clear,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Tail_init,
    .tp_dealloc = (destructor)Tail_dealloc,
    .tp_methods = Tail_methods,
};

static struct PyModuleDef loop_module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "_loop",
    .m_doc = "Compiled per-vehicle work of the runner's controller step (coordland/_loop.c)",
    .m_size = -1,
    .m_methods = module_methods,
};

PyMODINIT_FUNC PyInit__loop(void)
{
    if (intern_names() < 0 || intern_error_map_names() < 0 || intern_tail_names() < 0 || PyType_Ready(&StepType) < 0 || PyType_Ready(&ThrottleType) < 0 ||
        PyType_Ready(&MakerType) < 0 || PyType_Ready(&AppenderType) < 0 ||
        PyType_Ready(&ErrorMapType) < 0 || PyType_Ready(&TailType) < 0)
        return NULL;
    PyObject *mod = PyModule_Create(&loop_module);
    if (mod == NULL) return NULL;
    if (PyModule_AddIntConstant(mod, "KERNEL_VERSION", KERNEL_VERSION) < 0 ||
        PyModule_AddIntConstant(mod, "K_RAW", K_RAW) < 0 ||
        PyModule_AddIntConstant(mod, "K_RAW_SCALED", K_RAW_SCALED) < 0 ||
        PyModule_AddIntConstant(mod, "K_RAW_BOOL", K_RAW_BOOL) < 0 ||
        PyModule_AddIntConstant(mod, "K_DT", K_DT) < 0 ||
        PyModule_AddIntConstant(mod, "K_REFS", K_REFS) < 0 ||
        PyModule_AddIntConstant(mod, "K_T", K_T) < 0 ||
        PyModule_AddIntConstant(mod, "K_HREF", K_HREF) < 0 ||
        PyModule_AddIntConstant(mod, "K_REF_FIELD", K_REF_FIELD) < 0 ||
        PyModule_AddObjectRef(mod, "Step", (PyObject *)&StepType) < 0 ||
        PyModule_AddObjectRef(mod, "Throttle", (PyObject *)&ThrottleType) < 0 ||
        PyModule_AddObjectRef(mod, "Maker", (PyObject *)&MakerType) < 0 ||
        PyModule_AddObjectRef(mod, "Appender", (PyObject *)&AppenderType) < 0 ||
        PyModule_AddObjectRef(mod, "ErrorMap", (PyObject *)&ErrorMapType) < 0 ||
        PyModule_AddObjectRef(mod, "Tail", (PyObject *)&TailType) < 0) {
        Py_DECREF(mod);
        return NULL;
    }
    return mod;
}
