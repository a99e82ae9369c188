/* The coordination layer's per-update bookkeeping in C (issue 11): what
   coordland.coordination.Coordinator.step does after the touchdown predictions (the broadcast,
   the delivery with its seeded drops, the consensus, altitude-rate and speed arithmetic, the
   Guidance records) and the values of runner.log_guidance's /V/coordination rows. The flare law
   stays Python: the predictions (Coordinator._touchdown_predictions) come in as a list, and the
   latch calls the coordinator's own _latch. Each is the Python it replaces done with the same
   operations in the same order (Python's max/min argument order, no FMA contraction), so the
   same objects and bits: tests/unit/test_coordination_kernel.py compares the two on random
   teams, graphs, delays, drops and flares, and the reference missions' logs are the check.

   Core(coordinator, shared_type, guidance_type)
     reads the coordinator's configuration once (its config is a frozen dataclass); its state
     (xi_ft, _sent, _latest, lost, _hdot_cmd, flare_targets) is read from the coordinator at
     every update and changed in place as the Python does, so the two paths can alternate.
   .update(t_s, h_ft, vc_kts, x_m, ground_speed_fps, td, coordinated, gear_h_ft, along_speed_fps,
           flaring) -> list of Guidance, or NotImplemented (nothing done) where an input is
     not the usual (a list of exact floats of the team's size, xi_ft set): the Python runs.

   row(t_s, xi, guidance, lost_i, index, nan) -> the /V/coordination row's values
     (runner.log_guidance): index maps a neighbour's name to its position in lost_i.

   inputs(flights, indices, flying, nan, half): the runner's input lists of an update (see
     below). */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <structmember.h>

#define KERNEL_VERSION 2
#define MAX_N 32

static int slot_offset(PyObject *type, const char *cname, Py_ssize_t *offset)
{
    PyObject *name = PyUnicode_FromString(cname);
    if (name == NULL) return -1;
    PyObject *descr = PyDict_GetItemWithError(((PyTypeObject *)type)->tp_dict, name);
    Py_DECREF(name);
    if (descr == NULL) {
        if (!PyErr_Occurred())
            PyErr_Format(PyExc_TypeError, "Core: %R has no slot %s", type, cname);
        return -1;
    }
    if (!Py_IS_TYPE(descr, &PyMemberDescr_Type) ||
        ((PyMemberDescrObject *)descr)->d_member->type != T_OBJECT_EX ||
        (((PyMemberDescrObject *)descr)->d_member->flags & READONLY)) {
        PyErr_Format(PyExc_TypeError, "Core: %R.%s is not a writable object slot", type, cname);
        return -1;
    }
    *offset = ((PyMemberDescrObject *)descr)->d_member->offset;
    return 0;
}

static inline PyObject *get_slot(PyObject *obj, Py_ssize_t offset)
{
    return *(PyObject **)((char *)obj + offset);
}

static inline void set_slot(PyObject *obj, Py_ssize_t offset, PyObject *value)
{
    PyObject **slot = (PyObject **)((char *)obj + offset);
    Py_XSETREF(*slot, value);
}

/* Python's min(a, b) and max(a, b) of two floats: the first unless the second compares less
   (greater), so NaN and signed zeros come out as Python's do */
static inline double py_min(double a, double b) { return b < a ? b : a; }
static inline double py_max(double a, double b) { return b > a ? b : a; }

/* Shared's fields in its order */
enum { S_T, S_XI, S_VC, S_X, S_TD, S_LATCHED, N_S };
/* Guidance's fields in its order */
enum { G_H, G_HDOT, G_SPEED, G_ON_GS, G_RECEIVED, G_DROPPED, G_FLARE, N_G };

static const char *shared_names[N_S] = {"t_s", "xi_ft", "vc_kts", "x_m", "t_td_s", "td_latched"};
static const char *guidance_names[N_G] = {"h_cmd_ft", "hdot_cmd_fps", "speed_cmd_kts",
                                          "on_glideslope", "received", "dropped", "flare"};

typedef struct {
    PyObject_HEAD
    PyObject *coordinator, *shared_type, *guidance_type, *rngs /* list of lists */;
    Py_ssize_t n, delay;
    Py_ssize_t s_off[N_S], g_off[N_G];
    /* per receiver i, its neighbours j with a_ij and name_j (Coordinator._nbrs) */
    Py_ssize_t n_nbrs[MAX_N], nbr_j[MAX_N][MAX_N];
    double nbr_a[MAX_N][MAX_N];
    PyObject *nbr_name[MAX_N][MAX_N];
    double slot_m[MAX_N];
    double dt_s, p_drop, max_xi_rate, kappa, tch, tan_gs, k_h, max_climb, max_descent,
        max_accel, freeze_below, approach, k_x, k_v, max_delta;
} Core;

static PyObject *s_xi_ft, *s_sent, *s_latest, *s_lost, *s_hdot_cmd, *s_flare_targets,
    *s_latch, *s_random, *s_append, *s_raw, *s_status;

/* the coordinator holds its Core and the Core its coordinator: a cycle the garbage collector
   must see (tp_traverse, tp_clear), or every run's coordinator would stay alive */
static int Core_traverse(Core *C, visitproc visit, void *arg)
{
    Py_VISIT(C->coordinator);
    Py_VISIT(C->shared_type);
    Py_VISIT(C->guidance_type);
    Py_VISIT(C->rngs);
    for (Py_ssize_t i = 0; i < C->n && i < MAX_N; i++)
        for (Py_ssize_t k = 0; k < C->n_nbrs[i]; k++) Py_VISIT(C->nbr_name[i][k]);
    return 0;
}

static int Core_clear(Core *C)
{
    for (Py_ssize_t i = 0; i < C->n && i < MAX_N; i++) {
        for (Py_ssize_t k = 0; k < C->n_nbrs[i]; k++) Py_CLEAR(C->nbr_name[i][k]);
        C->n_nbrs[i] = 0;
    }
    C->n = 0;
    Py_CLEAR(C->coordinator);
    Py_CLEAR(C->shared_type);
    Py_CLEAR(C->guidance_type);
    Py_CLEAR(C->rngs);
    return 0;
}

static int get_double(PyObject *obj, const char *name, double *out)
{
    PyObject *v = PyObject_GetAttrString(obj, name);
    if (v == NULL) return -1;
    if (!PyFloat_CheckExact(v)) {
        PyErr_Format(PyExc_TypeError, "Core: %s is not a float", name);
        Py_DECREF(v);
        return -1;
    }
    *out = PyFloat_AS_DOUBLE(v);
    Py_DECREF(v);
    return 0;
}

static int Core_init(Core *C, PyObject *args, PyObject *kwds)
{
    PyObject *coord, *shared_type, *guidance_type;
    if (kwds != NULL && PyDict_GET_SIZE(kwds) > 0) {
        PyErr_SetString(PyExc_TypeError, "Core() takes positional arguments only");
        return -1;
    }
    if (!PyArg_ParseTuple(args, "OO!O!", &coord, &PyType_Type, &shared_type, &PyType_Type,
                          &guidance_type))
        return -1;
    Core_clear(C); /* a second __init__ starts afresh */
    for (int k = 0; k < N_S; k++)
        if (slot_offset(shared_type, shared_names[k], &C->s_off[k]) < 0) return -1;
    for (int k = 0; k < N_G; k++)
        if (slot_offset(guidance_type, guidance_names[k], &C->g_off[k]) < 0) return -1;
    int ok = -1;
    PyObject *cfg = NULL, *names = NULL, *nbrs = NULL, *slot = NULL, *rngs = NULL, *delay = NULL;
    if ((cfg = PyObject_GetAttrString(coord, "config")) == NULL) goto done;
    if ((names = PyObject_GetAttrString(coord, "names")) == NULL) goto done;
    if ((nbrs = PyObject_GetAttrString(coord, "_nbrs")) == NULL) goto done;
    if ((slot = PyObject_GetAttrString(coord, "_slot_m")) == NULL) goto done;
    if ((rngs = PyObject_GetAttrString(coord, "_rng")) == NULL) goto done;
    if ((delay = PyObject_GetAttrString(coord, "delay_steps")) == NULL) goto done;
    C->n = PyObject_Length(names);
    if (C->n < 0) goto done;
    if (C->n > MAX_N || !PyList_Check(nbrs) || PyList_GET_SIZE(nbrs) != C->n ||
        !PyList_Check(slot) || PyList_GET_SIZE(slot) != C->n || !PyList_Check(rngs) ||
        PyList_GET_SIZE(rngs) != C->n) {
        PyErr_SetString(PyExc_ValueError, "Core: a team of at most 32 with its lists");
        goto done;
    }
    C->delay = PyLong_AsSsize_t(delay);
    if (C->delay < 0) {
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "Core: delay_steps < 0");
        goto done;
    }
    for (Py_ssize_t i = 0; i < C->n; i++) {
        PyObject *s = PyList_GET_ITEM(slot, i), *row = PyList_GET_ITEM(nbrs, i);
        if (!PyFloat_CheckExact(s) || !PyList_Check(row)) {
            PyErr_SetString(PyExc_TypeError, "Core: _slot_m floats, _nbrs lists");
            goto done;
        }
        C->slot_m[i] = PyFloat_AS_DOUBLE(s);
        const Py_ssize_t m = PyList_GET_SIZE(row);
        if (m > C->n) {
            PyErr_SetString(PyExc_ValueError, "Core: more neighbours than vehicles");
            goto done;
        }
        for (Py_ssize_t k = 0; k < m; k++) {
            PyObject *e = PyList_GET_ITEM(row, k);
            if (!PyTuple_Check(e) || PyTuple_GET_SIZE(e) != 3 ||
                !PyFloat_CheckExact(PyTuple_GET_ITEM(e, 1))) {
                PyErr_SetString(PyExc_TypeError, "Core: _nbrs entries (j, a_ij, name_j)");
                goto done;
            }
            Py_ssize_t j = PyLong_AsSsize_t(PyTuple_GET_ITEM(e, 0));
            if (j < 0 || j >= C->n) {
                if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "Core: bad j");
                goto done;
            }
            C->nbr_j[i][k] = j;
            C->nbr_a[i][k] = PyFloat_AS_DOUBLE(PyTuple_GET_ITEM(e, 1));
            C->nbr_name[i][k] = Py_NewRef(PyTuple_GET_ITEM(e, 2));
            C->n_nbrs[i] = k + 1; /* what Core_clear releases */
        }
    }
    if (get_double(coord, "dt_s", &C->dt_s) < 0 || get_double(coord, "_tan_gs", &C->tan_gs) < 0 ||
        get_double(cfg, "drop_probability", &C->p_drop) < 0 ||
        get_double(cfg, "max_xi_rate_fps", &C->max_xi_rate) < 0 ||
        get_double(cfg, "kappa_per_s", &C->kappa) < 0 || get_double(cfg, "tch_ft", &C->tch) < 0 ||
        get_double(cfg, "k_h_per_s", &C->k_h) < 0 ||
        get_double(cfg, "max_climb_fps", &C->max_climb) < 0 ||
        get_double(cfg, "max_descent_fps", &C->max_descent) < 0 ||
        get_double(cfg, "max_hdot_accel_fps2", &C->max_accel) < 0 ||
        get_double(cfg, "freeze_below_ft", &C->freeze_below) < 0 ||
        get_double(cfg, "approach_speed_kts", &C->approach) < 0 ||
        get_double(cfg, "k_x_kts_per_m", &C->k_x) < 0 || get_double(cfg, "k_v", &C->k_v) < 0 ||
        get_double(cfg, "max_speed_delta_kts", &C->max_delta) < 0)
        goto done;
    Py_XSETREF(C->coordinator, Py_NewRef(coord));
    Py_XSETREF(C->shared_type, Py_NewRef(shared_type));
    Py_XSETREF(C->guidance_type, Py_NewRef(guidance_type));
    Py_XSETREF(C->rngs, Py_NewRef(rngs));
    ok = 0;
done:
    Py_XDECREF(cfg);
    Py_XDECREF(names);
    Py_XDECREF(nbrs);
    Py_XDECREF(slot);
    Py_XDECREF(rngs);
    Py_XDECREF(delay);
    return ok;
}

static void Core_dealloc(Core *C)
{
    PyObject_GC_UnTrack(C);
    Core_clear(C);
    Py_TYPE(C)->tp_free((PyObject *)C);
}

/* a list of n exact floats, into out */
static int float_list(PyObject *obj, Py_ssize_t n, double *out)
{
    if (!PyList_CheckExact(obj) || PyList_GET_SIZE(obj) != n) return 0;
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *v = PyList_GET_ITEM(obj, i);
        if (!PyFloat_CheckExact(v)) return 0;
        out[i] = PyFloat_AS_DOUBLE(v);
    }
    return 1;
}

static PyObject *new_instance(PyObject *type)
{
    PyTypeObject *tp = (PyTypeObject *)type;
    return tp->tp_alloc(tp, 0);
}

static PyObject *Core_update(Core *C, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 10) {
        PyErr_SetString(PyExc_TypeError, "update: 10 arguments");
        return NULL;
    }
    if (C->coordinator == NULL) Py_RETURN_NOTIMPLEMENTED; /* not initialised, or cleared */
    PyObject *t_obj = args[0], *td_list = args[5], *gear = args[7], *along = args[8],
             *flaring = args[9];
    Py_ssize_t n = C->n;
    double h[MAX_N], vc[MAX_N], x[MAX_N], vt[MAX_N], td[MAX_N], xi[MAX_N], hc[MAX_N];
    int coordinated = PyObject_IsTrue(args[6]);
    if (coordinated < 0) return NULL;
    if (!PyFloat_CheckExact(t_obj) || !float_list(args[1], n, h) || !float_list(args[2], n, vc) ||
        !float_list(args[3], n, x) || !float_list(args[4], n, vt) || !float_list(td_list, n, td))
        Py_RETURN_NOTIMPLEMENTED;
    PyObject *coord = C->coordinator, *result = NULL, *new_xi = NULL;
    PyObject *xi_list = NULL, *sent = NULL, *latest_all = NULL, *lost = NULL, *hc_list = NULL,
             *targets = NULL;
    PyObject *dropped[MAX_N] = {NULL};
    if ((xi_list = PyObject_GetAttr(coord, s_xi_ft)) == NULL) goto done;
    if ((sent = PyObject_GetAttr(coord, s_sent)) == NULL) goto done;
    if ((latest_all = PyObject_GetAttr(coord, s_latest)) == NULL) goto done;
    if ((lost = PyObject_GetAttr(coord, s_lost)) == NULL) goto done;
    if ((hc_list = PyObject_GetAttr(coord, s_hdot_cmd)) == NULL) goto done;
    if ((targets = PyObject_GetAttr(coord, s_flare_targets)) == NULL) goto done;
    if (!float_list(xi_list, n, xi) || !float_list(hc_list, n, hc) || !PyList_Check(sent) ||
        PyList_GET_SIZE(sent) != n || !PyList_Check(latest_all) ||
        PyList_GET_SIZE(latest_all) != n || !PyList_Check(lost) || PyList_GET_SIZE(lost) != n ||
        !PyList_Check(targets) || PyList_GET_SIZE(targets) != n) {
        result = Py_NewRef(Py_NotImplemented);
        goto done;
    }
    for (Py_ssize_t i = 0; i < n; i++)
        if (!PyList_Check(PyList_GET_ITEM(latest_all, i)) ||
            PyList_GET_SIZE(PyList_GET_ITEM(latest_all, i)) != n ||
            !PyList_Check(PyList_GET_ITEM(lost, i)) || PyList_GET_SIZE(PyList_GET_ITEM(lost, i)) != n) {
            result = Py_NewRef(Py_NotImplemented);
            goto done;
        }
    /* broadcast, then deliver what is due (sent delay_steps ago) unless dropped */
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *msg = new_instance(C->shared_type);
        if (msg == NULL) goto done;
        /* the very objects of the Python's Shared(t_s, xi[i], vc_kts[i], x_m[i], td[i], latched) */
        PyObject *vals[N_S] = {Py_NewRef(t_obj), Py_NewRef(PyList_GET_ITEM(xi_list, i)),
                               Py_NewRef(PyList_GET_ITEM(args[2], i)),
                               Py_NewRef(PyList_GET_ITEM(args[3], i)),
                               Py_NewRef(PyList_GET_ITEM(td_list, i)),
                               PyBool_FromLong(PyList_GET_ITEM(targets, i) != Py_None)};
        for (int k = 0; k < N_S; k++) set_slot(msg, C->s_off[k], vals[k]);
        PyObject *r = PyObject_CallMethodOneArg(PyList_GET_ITEM(sent, i), s_append, msg);
        Py_DECREF(msg);
        if (r == NULL) goto done;
        Py_DECREF(r);
    }
    for (Py_ssize_t i = 0; i < n; i++)
        if ((dropped[i] = PyList_New(0)) == NULL) goto done;
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *latest = PyList_GET_ITEM(latest_all, i);
        for (Py_ssize_t k = 0; k < C->n_nbrs[i]; k++) {
            Py_ssize_t j = C->nbr_j[i][k];
            PyObject *queue = PyList_GET_ITEM(sent, j);
            Py_ssize_t len = PyObject_Length(queue);
            if (len < 0) goto done;
            if (len <= C->delay) continue;
            if (C->p_drop > 0.0) {
                PyObject *rng = PyList_GET_ITEM(PyList_GET_ITEM(C->rngs, i), j);
                PyObject *u = PyObject_CallMethodNoArgs(rng, s_random);
                if (u == NULL) goto done;
                double uv = PyFloat_AsDouble(u);
                Py_DECREF(u);
                if (uv == -1.0 && PyErr_Occurred()) goto done;
                if (uv < C->p_drop) {
                    if (PyList_Append(dropped[i], C->nbr_name[i][k]) < 0) goto done;
                    PyObject *row = PyList_GET_ITEM(lost, i);
                    PyObject *one = PyLong_FromLong(1);
                    if (one == NULL) goto done;
                    PyObject *inc = PyNumber_InPlaceAdd(PyList_GET_ITEM(row, j), one);
                    Py_DECREF(one);
                    if (inc == NULL) goto done;
                    PyList_SetItem(row, j, inc);
                    continue;
                }
            }
            PyObject *due = PySequence_GetItem(queue, 0);
            if (due == NULL) goto done;
            PyList_SetItem(latest, j, due);
        }
    }
    if ((result = PyList_New(n)) == NULL) goto done;
    if ((new_xi = PyList_GetSlice(xi_list, 0, n)) == NULL) goto done;
    double step = C->max_accel * C->dt_s;
    for (Py_ssize_t i = 0; i < n; i++) {
        double d_xi = 0.0, d_x = 0.0, d_v = 0.0;
        PyObject *latest = PyList_GET_ITEM(latest_all, i);
        double own = x[i] - C->slot_m[i];
        for (Py_ssize_t k = 0; k < C->n_nbrs[i]; k++) {
            Py_ssize_t j = C->nbr_j[i][k];
            PyObject *msg = PyList_GET_ITEM(latest, j);
            if (msg == Py_None) continue;
            double m_xi = PyFloat_AsDouble(get_slot(msg, C->s_off[S_XI]));
            double m_x = PyFloat_AsDouble(get_slot(msg, C->s_off[S_X]));
            double m_vc = PyFloat_AsDouble(get_slot(msg, C->s_off[S_VC]));
            if (PyErr_Occurred()) goto fail;
            double a = C->nbr_a[i][k];
            d_xi += a * (m_xi - xi[i]);
            d_x += a * ((m_x - C->slot_m[j]) - own);
            d_v += a * (m_vc - vc[i]);
        }
        double xi_rate = py_max(-C->max_xi_rate, py_min(C->max_xi_rate, C->kappa * d_xi));
        PyObject *nx = PyFloat_FromDouble(xi[i] + xi_rate * C->dt_s);
        if (nx == NULL) goto fail;
        PyList_SetItem(new_xi, i, nx);
        double h_gs = C->tch - x[i] * C->tan_gs / 0.3048;
        int on_gs = h_gs <= xi[i];
        double h_cmd, ff;
        if (on_gs) {
            h_cmd = h_gs;
            ff = -vt[i] * C->tan_gs; /* vt[]: ground_speed_fps, along the lane */
        } else {
            h_cmd = xi[i];
            ff = xi_rate;
        }
        double hdot = ff + C->k_h * (h_cmd - h[i]);
        hdot = py_max(-C->max_descent, py_min(C->max_climb, hdot));
        hdot = py_max(hc[i] - step, py_min(hc[i] + step, hdot));
        PyObject *hdot_obj = PyFloat_FromDouble(hdot);
        if (hdot_obj == NULL) goto fail;
        PyList_SetItem(hc_list, i, Py_NewRef(hdot_obj));
        double speed;
        if (h[i] < C->freeze_below)
            speed = C->approach;
        else {
            double delta = C->k_x * d_x + C->k_v * d_v;
            delta = py_max(-C->max_delta, py_min(C->max_delta, delta));
            speed = C->approach + delta;
        }
        PyObject *received = PyDict_New();
        if (received == NULL) {
            Py_DECREF(hdot_obj);
            goto fail;
        }
        for (Py_ssize_t k = 0; k < C->n_nbrs[i]; k++)
            if (PyDict_SetItem(received, C->nbr_name[i][k],
                               PyList_GET_ITEM(latest, C->nbr_j[i][k])) < 0) {
                Py_DECREF(hdot_obj);
                Py_DECREF(received);
                goto fail;
            }
        if (coordinated && PyList_GET_ITEM(targets, i) == Py_None && isfinite(td[i])) {
            int fl = PyObject_IsTrue(flaring);
            if (fl > 0) {
                PyObject *item = PySequence_GetItem(flaring, i);
                fl = item == NULL ? -1 : PyObject_IsTrue(item);
                Py_XDECREF(item);
            }
            if (fl > 0) {
                PyObject *g_i = PySequence_GetItem(gear, i), *a_i = PySequence_GetItem(along, i);
                PyObject *idx = PyLong_FromSsize_t(i);
                PyObject *target = NULL;
                if (g_i != NULL && a_i != NULL && idx != NULL) {
                    PyObject *largs[5] = {idx, t_obj, PyList_GET_ITEM(td_list, i), g_i, a_i};
                    PyObject *meth = PyObject_GetAttr(coord, s_latch);
                    if (meth != NULL) {
                        target = PyObject_Vectorcall(meth, largs, 5, NULL);
                        Py_DECREF(meth);
                    }
                }
                Py_XDECREF(g_i);
                Py_XDECREF(a_i);
                Py_XDECREF(idx);
                if (target == NULL || PyList_SetItem(targets, i, target) < 0) fl = -1;
            }
            if (fl < 0) {
                Py_DECREF(hdot_obj);
                Py_DECREF(received);
                goto fail;
            }
        }
        PyObject *g = new_instance(C->guidance_type);
        PyObject *drop_t = PyList_AsTuple(dropped[i]);
        PyObject *vals[N_G] = {PyFloat_FromDouble(h_cmd), hdot_obj, PyFloat_FromDouble(speed),
                               PyBool_FromLong(on_gs), received, drop_t,
                               Py_NewRef(PyList_GET_ITEM(targets, i))};
        if (on_gs == 0) Py_SETREF(vals[G_H], Py_NewRef(PyList_GET_ITEM(xi_list, i)));
        if (g == NULL || drop_t == NULL || vals[G_H] == NULL || vals[G_SPEED] == NULL) {
            Py_XDECREF(g);
            for (int k = 0; k < N_G; k++) Py_XDECREF(vals[k]);
            goto fail;
        }
        for (int k = 0; k < N_G; k++) set_slot(g, C->g_off[k], vals[k]);
        PyList_SET_ITEM(result, i, g);
    }
    if (PyObject_SetAttr(coord, s_xi_ft, new_xi) < 0) goto fail;
    goto done;
fail:
    Py_CLEAR(result);
done:
    for (Py_ssize_t i = 0; i < n; i++) Py_XDECREF(dropped[i]);
    Py_XDECREF(new_xi);
    Py_XDECREF(xi_list);
    Py_XDECREF(sent);
    Py_XDECREF(latest_all);
    Py_XDECREF(lost);
    Py_XDECREF(hc_list);
    Py_XDECREF(targets);
    return result;
}

/* row(t_s, xi, guidance, lost_i, index, nan): runner.log_guidance's values */
static PyObject *Core_row(Core *C, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 6) {
        PyErr_SetString(PyExc_TypeError, "row: 6 arguments");
        return NULL;
    }
    PyObject *g = args[2], *lost_i = args[3], *index = args[4], *nan = args[5];
    if (C->guidance_type == NULL) {
        PyErr_SetString(PyExc_ValueError, "row: the Core is not initialised");
        return NULL;
    }
    if (!PyObject_TypeCheck(g, (PyTypeObject *)C->guidance_type) || !PyList_Check(lost_i) ||
        !PyDict_Check(index)) {
        PyErr_SetString(PyExc_TypeError, "row: (t_s, xi, Guidance, list, dict, nan)");
        return NULL;
    }
    PyObject *received = get_slot(g, C->g_off[G_RECEIVED]);
    PyObject *dropped = get_slot(g, C->g_off[G_DROPPED]);
    if (received == NULL || !PyDict_Check(received) || dropped == NULL) {
        PyErr_SetString(PyExc_TypeError, "row: a Guidance with its received dict");
        return NULL;
    }
    Py_ssize_t m = PyDict_GET_SIZE(received);
    PyObject *values = PyList_New(6 + 6 * m);
    if (values == NULL) return NULL;
    PyObject *head[6] = {args[0], args[1], get_slot(g, C->g_off[G_H]),
                         get_slot(g, C->g_off[G_HDOT]), get_slot(g, C->g_off[G_SPEED]),
                         get_slot(g, C->g_off[G_ON_GS])};
    for (int k = 0; k < 6; k++) {
        if (head[k] == NULL) {
            PyErr_SetString(PyExc_AttributeError, "row: a Guidance field is unset");
            Py_DECREF(values);
            return NULL;
        }
        PyList_SET_ITEM(values, k, Py_NewRef(head[k]));
    }
    Py_ssize_t pos = 0, at = 6;
    PyObject *nb, *msg;
    while (PyDict_Next(received, &pos, &nb, &msg)) {
        int in = PySequence_Contains(dropped, nb);
        PyObject *idx = PyDict_GetItemWithError(index, nb);
        if (in < 0 || idx == NULL) {
            if (!PyErr_Occurred()) PyErr_SetObject(PyExc_KeyError, nb);
            Py_DECREF(values);
            return NULL;
        }
        Py_ssize_t j = PyLong_AsSsize_t(idx);
        if (j < 0 || j >= PyList_GET_SIZE(lost_i)) {
            if (!PyErr_Occurred()) PyErr_SetString(PyExc_IndexError, "row: index");
            Py_DECREF(values);
            return NULL;
        }
        PyList_SET_ITEM(values, at, PyBool_FromLong(in));
        PyList_SET_ITEM(values, at + 1, Py_NewRef(PyList_GET_ITEM(lost_i, j)));
        if (msg == Py_None) {
            for (int k = 2; k < 6; k++) PyList_SET_ITEM(values, at + k, Py_NewRef(nan));
        } else {
            const int fields[4] = {S_T, S_XI, S_VC, S_X};
            for (int k = 0; k < 4; k++) {
                PyObject *v = get_slot(msg, C->s_off[fields[k]]);
                if (v == NULL) {
                    PyErr_SetString(PyExc_AttributeError, "row: a Shared field is unset");
                    Py_DECREF(values);
                    return NULL;
                }
                PyList_SET_ITEM(values, at + 2 + k, Py_NewRef(v));
            }
        }
        at += 6;
    }
    return values;
}

/* inputs(flights, indices, flying, nan, half) -> the seven lists of Coordinator.step's inputs
   that runner._coordination_inputs builds from each flight's raw state (its reference):
   raw[i] for the first four and the sixth index, raw[gear] or nan where the flight's status is
   not ``flying``, raw[flare] > half; the very objects of the raw lists. */
static PyObject *inputs(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != 5 || !PyList_Check(args[0]) || !PyTuple_Check(args[1]) ||
        PyTuple_GET_SIZE(args[1]) != 7) {
        PyErr_SetString(PyExc_TypeError, "inputs(flights, 7 indices, flying, nan, half)");
        return NULL;
    }
    PyObject *flights = args[0], *flying = args[2], *nan = args[3], *half = args[4];
    Py_ssize_t n = PyList_GET_SIZE(flights), idx[7];
    for (int k = 0; k < 7; k++) {
        idx[k] = PyLong_AsSsize_t(PyTuple_GET_ITEM(args[1], k));
        if (idx[k] < 0) {
            if (!PyErr_Occurred()) PyErr_SetString(PyExc_IndexError, "inputs: index < 0");
            return NULL;
        }
    }
    PyObject *cols[7] = {NULL};
    PyObject *out = NULL;
    for (int k = 0; k < 7; k++)
        if ((cols[k] = PyList_New(n)) == NULL) goto done;
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *f = PyList_GET_ITEM(flights, i);
        PyObject *raw = PyObject_GetAttr(f, s_raw);
        if (raw == NULL) goto done;
        PyObject *status = PyObject_GetAttr(f, s_status);
        int fl = status == NULL ? -1 : PyObject_RichCompareBool(status, flying, Py_EQ);
        Py_XDECREF(status);
        if (fl < 0 || !PyList_Check(raw)) {
            if (fl >= 0) PyErr_SetString(PyExc_TypeError, "inputs: a flight's raw is a list");
            Py_DECREF(raw);
            goto done;
        }
        for (int k = 0; k < 7; k++) {
            if (idx[k] >= PyList_GET_SIZE(raw)) {
                PyErr_SetString(PyExc_IndexError, "inputs: index past the raw state");
                Py_DECREF(raw);
                goto done;
            }
        }
        PyList_SET_ITEM(cols[0], i, Py_NewRef(PyList_GET_ITEM(raw, idx[0])));
        PyList_SET_ITEM(cols[1], i, Py_NewRef(PyList_GET_ITEM(raw, idx[1])));
        PyList_SET_ITEM(cols[2], i, Py_NewRef(PyList_GET_ITEM(raw, idx[2])));
        PyList_SET_ITEM(cols[3], i, Py_NewRef(PyList_GET_ITEM(raw, idx[3])));
        PyList_SET_ITEM(cols[4], i, Py_NewRef(fl ? PyList_GET_ITEM(raw, idx[4]) : nan));
        PyList_SET_ITEM(cols[5], i, Py_NewRef(PyList_GET_ITEM(raw, idx[5])));
        PyObject *above = PyObject_RichCompare(PyList_GET_ITEM(raw, idx[6]), half, Py_GT);
        Py_DECREF(raw);
        if (above == NULL) goto done;
        PyList_SET_ITEM(cols[6], i, above);
    }
    out = PyTuple_New(7);
    if (out == NULL) goto done;
    for (int k = 0; k < 7; k++) {
        PyTuple_SET_ITEM(out, k, cols[k]);
        cols[k] = NULL;
    }
done:
    for (int k = 0; k < 7; k++) Py_XDECREF(cols[k]);
    return out;
}

static PyMethodDef module_methods[] = {
    {"inputs", (PyCFunction)(void (*)(void))inputs, METH_FASTCALL,
     "Coordinator.step's input lists from the flights' raw states"},
    {NULL, NULL, 0, NULL},
};

static PyMethodDef Core_methods[] = {
    {"update", (PyCFunction)(void (*)(void))Core_update, METH_FASTCALL,
     "Coordinator.step after the touchdown predictions"},
    {"row", (PyCFunction)(void (*)(void))Core_row, METH_FASTCALL,
     "runner.log_guidance's values"},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject CoreType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "coordland._coordination.Core",
    .tp_doc = "The coordination layer's per-update bookkeeping (coordland/coordination.py)",
    .tp_basicsize = sizeof(Core),
    .tp_itemsize = 0,
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_HAVE_GC,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Core_init,
    .tp_dealloc = (destructor)Core_dealloc,
    .tp_traverse = (traverseproc)Core_traverse,
    .tp_clear = (inquiry)Core_clear,
    .tp_methods = Core_methods,
};

static struct PyModuleDef coordination_module = {
    PyModuleDef_HEAD_INIT, "coordland._coordination",
    "The coordination layer's per-update bookkeeping in C (coordland/coordination.py)", -1,
    module_methods,
};

PyMODINIT_FUNC PyInit__coordination(void)
{
    if (PyType_Ready(&CoreType) < 0) return NULL;
#define INTERN(var, text) \
    if ((var = PyUnicode_InternFromString(text)) == NULL) return NULL;
    INTERN(s_xi_ft, "xi_ft")
    INTERN(s_sent, "_sent")
    INTERN(s_latest, "_latest")
    INTERN(s_lost, "lost")
    INTERN(s_hdot_cmd, "_hdot_cmd")
    INTERN(s_flare_targets, "flare_targets")
    INTERN(s_latch, "_latch")
    INTERN(s_random, "random")
    INTERN(s_append, "append")
    INTERN(s_raw, "raw")
    INTERN(s_status, "status")
#undef INTERN
    PyObject *m = PyModule_Create(&coordination_module);
    if (m == NULL) return NULL;
    if (PyModule_AddIntConstant(m, "KERNEL_VERSION", KERNEL_VERSION) < 0 ||
        PyModule_AddObjectRef(m, "Core", (PyObject *)&CoreType) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
