/* Compiled forward pass of one sample of the rough network (controllers/rmnc/network.py,
   RoughNet.forward_one), for the 40 Hz loop (issue 11).

   From RoughNet's folded arrays: a (2H, 3) = [W_U; W_L] / input_scale, b (2H,) = [b_U; b_L],
   w2 (n_out, H) = W2 * output_scale (times 1/2 for "average"), b2 (n_out,) = b2 * output_scale,
   and for "weighted" beta (H,):

       net = a x + b                       (each row a[j,0] x0 + a[j,1] x1 + a[j,2] x2 + b[j])
       f = tanh(net)  or  sigmoid(net) = (1 + tanh(net / 2)) / 2
       o_j = f_U + f_L                      ("average"; the 1/2 is in w2)
       o_j = beta max(f_U, f_L) + (1 - beta) min(f_U, f_L)      ("weighted")
       y_k = sum_j w2[k, j] o_j + b2[k]     (j in order)

   Deterministic: fixed order, no threads, no fast-math, no FMA contraction (setup.py flags).
   It differs from the numpy and torch forward passes only in rounding (their matrix products
   may sum in another order or fuse, and tanh is the C library's):
   tests/unit/test_rough_kernel.py bounds the differences. No numpy C API. */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define KERNEL_VERSION 1
#define N_IN 3
#define MAX_OUT 8

typedef struct {
    PyObject_HEAD
    int n_hidden, n_out, use_tanh, weighted;
    double lo[N_IN], hi[N_IN]; /* input box (-inf, inf unless given) */
    double *a, *b, *w2, *b2, *beta, *o;
} Net;

static inline double act(const Net *N, double z)
{
    return N->use_tanh ? tanh(z) : 0.5 * (1.0 + tanh(0.5 * z));
}

static PyObject *Net_one(Net *N, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != N_IN) {
        PyErr_Format(PyExc_TypeError, "one() takes %d arguments (%zd given)", N_IN, nargs);
        return NULL;
    }
    double x[N_IN];
    for (int i = 0; i < N_IN; i++) {
        double v = PyFloat_AsDouble(args[i]);
        if (v == -1.0 && PyErr_Occurred()) return NULL;
        if (v < N->lo[i]) v = N->lo[i]; /* as min(max(v, lo), hi); NaN passes through */
        if (v > N->hi[i]) v = N->hi[i];
        x[i] = v;
    }
    const int H = N->n_hidden;
    for (int j = 0; j < H; j++) {
        const double *au = N->a + 3 * j, *al = N->a + 3 * (H + j);
        const double fu = act(N, au[0] * x[0] + au[1] * x[1] + au[2] * x[2] + N->b[j]);
        const double fl = act(N, al[0] * x[0] + al[1] * x[1] + al[2] * x[2] + N->b[H + j]);
        if (N->weighted) {
            const double hi = fu > fl ? fu : fl, lo = fu > fl ? fl : fu;
            N->o[j] = N->beta[j] * hi + (1.0 - N->beta[j]) * lo;
        } else {
            N->o[j] = fu + fl;
        }
    }
    PyObject *t = PyTuple_New(N->n_out);
    if (t == NULL) return NULL;
    for (int k = 0; k < N->n_out; k++) {
        const double *w = N->w2 + (Py_ssize_t)k * H;
        double y = 0.0;
        for (int j = 0; j < H; j++) y += w[j] * N->o[j];
        PyObject *v = PyFloat_FromDouble(y + N->b2[k]);
        if (v == NULL) {
            Py_DECREF(t);
            return NULL;
        }
        PyTuple_SET_ITEM(t, k, v);
    }
    return t;
}

static void Net_dealloc(Net *N)
{
    free(N->a); free(N->b); free(N->w2); free(N->b2); free(N->beta); free(N->o);
    Py_TYPE(N)->tp_free((PyObject *)N);
}

static double *take(Py_buffer *buf, Py_ssize_t count, const char *what)
{
    if (buf->len != count * (Py_ssize_t)sizeof(double)) {
        PyErr_Format(PyExc_ValueError, "Net: %s has %zd bytes, expected %zd", what, buf->len,
                     count * (Py_ssize_t)sizeof(double));
        return NULL;
    }
    double *p = malloc(count > 0 ? (size_t)count * sizeof(double) : 1);
    if (p == NULL) {
        PyErr_NoMemory();
        return NULL;
    }
    memcpy(p, buf->buf, (size_t)buf->len);
    return p;
}

/* Net(n_hidden, n_out, use_tanh, weighted, a, b, w2, b2, beta[, lo, hi]): float64 buffers
   (beta empty unless weighted); lo, hi (3 each): the box one() clips its inputs to first. */
static int Net_init(Net *N, PyObject *args, PyObject *kwds)
{
    int H, n_out, use_tanh, weighted;
    Py_buffer bufs[7];
    memset(bufs, 0, sizeof bufs);
    if (kwds != NULL && PyDict_GET_SIZE(kwds) > 0) {
        PyErr_SetString(PyExc_TypeError, "Net() takes positional arguments only");
        return -1;
    }
    if (!PyArg_ParseTuple(args, "iippy*y*y*y*y*|y*y*", &H, &n_out, &use_tanh, &weighted,
                          &bufs[0], &bufs[1], &bufs[2], &bufs[3], &bufs[4], &bufs[5], &bufs[6]))
        return -1;
    int rc = -1;
    if (N->a != NULL) {
        PyErr_SetString(PyExc_TypeError, "Net: already initialised");
        goto done;
    }
    if (H < 1 || n_out < 1 || n_out > MAX_OUT) {
        PyErr_SetString(PyExc_ValueError, "Net: bad sizes");
        goto done;
    }
    N->n_hidden = H;
    N->n_out = n_out;
    N->use_tanh = use_tanh;
    N->weighted = weighted;
    if (!(N->a = take(&bufs[0], 2 * N_IN * H, "a"))) goto done;
    if (!(N->b = take(&bufs[1], 2 * H, "b"))) goto done;
    if (!(N->w2 = take(&bufs[2], n_out * H, "w2"))) goto done;
    if (!(N->b2 = take(&bufs[3], n_out, "b2"))) goto done;
    if (!(N->beta = take(&bufs[4], weighted ? H : 0, "beta"))) goto done;
    for (int i = 0; i < N_IN; i++) {
        N->lo[i] = -INFINITY;
        N->hi[i] = INFINITY;
    }
    if ((bufs[5].obj != NULL) != (bufs[6].obj != NULL) ||
        (bufs[5].obj != NULL && (bufs[5].len != N_IN * (Py_ssize_t)sizeof(double) ||
                                 bufs[6].len != bufs[5].len))) {
        PyErr_SetString(PyExc_ValueError, "Net: lo and hi need 3 float64 each");
        goto done;
    }
    if (bufs[5].obj != NULL) {
        memcpy(N->lo, bufs[5].buf, sizeof N->lo);
        memcpy(N->hi, bufs[6].buf, sizeof N->hi);
    }
    if (!(N->o = malloc(sizeof(double) * (size_t)H))) {
        PyErr_NoMemory();
        goto done;
    }
    rc = 0;
done:
    for (int i = 0; i < 7; i++)
        if (bufs[i].obj != NULL) PyBuffer_Release(&bufs[i]);
    return rc;
}

static PyMethodDef Net_methods[] = {
    {"one", (PyCFunction)(void (*)(void))Net_one, METH_FASTCALL,
     "one(e_alpha_deg, e_gamma_deg, e_hdot_fps) -> (delta_T_deg, delta_e_deg)"},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject NetType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "coordland.controllers.rmnc._rough.Net",
    .tp_doc = "One-sample forward pass of a rough network from RoughNet's folded arrays",
    .tp_basicsize = sizeof(Net),
    .tp_itemsize = 0,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Net_init,
    .tp_dealloc = (destructor)Net_dealloc,
    .tp_methods = Net_methods,
};

static struct PyModuleDef rough_module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "_rough",
    .m_doc = "Compiled rough-network forward pass (controllers/rmnc/_rough.c)",
    .m_size = -1,
};

PyMODINIT_FUNC PyInit__rough(void)
{
    if (PyType_Ready(&NetType) < 0) return NULL;
    PyObject *mod = PyModule_Create(&rough_module);
    if (mod == NULL) return NULL;
    if (PyModule_AddIntConstant(mod, "KERNEL_VERSION", KERNEL_VERSION) < 0 ||
        PyModule_AddObjectRef(mod, "Net", (PyObject *)&NetType) < 0) {
        Py_DECREF(mod);
        return NULL;
    }
    return mod;
}
