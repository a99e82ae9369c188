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

#define KERNEL_VERSION 2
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

/* --- the online learner's normal equations (controllers/rmnc/mimetic.py, normal_equations) ---

   ne_features(n_h, n_i, n_o, m, use_tanh, weighted, fu, fl, xt, sig_dw, sig_db, beta, w2, b2,
               yt, z, e) -> loss
   From the activations fu, fl (H, m) of the upper and lower parts (numpy computes them, its
   SIMD tanh is faster than the C library's), the inputs xt (n_i, m), the per-parameter factors
   and the targets yt (n_o, m), writes the feature matrix z (rows, m) whose product z z' gives
   J'J, the residuals e = yt - y (n_o, m), and returns e'e. Rows of z: W_L (j, l), D_W (j, l),
   b_L (j), D_b (j), [b_beta (j)], h (j), 1 -- as numpy's normal_equations builds them. */
static PyObject *ne_features(PyObject *self, PyObject *args)
{
    (void)self;
    int H, n_i, n_o, use_tanh, weighted;
    Py_ssize_t m;
    Py_buffer b[11];
    memset(b, 0, sizeof b);
    if (!PyArg_ParseTuple(args, "iiinppy*y*y*y*y*y*y*y*y*w*w*", &H, &n_i, &n_o, &m, &use_tanh,
                          &weighted, &b[0], &b[1], &b[2], &b[3], &b[4], &b[5], &b[6], &b[7],
                          &b[8], &b[9], &b[10]))
        return NULL;
    PyObject *ret = NULL;
    const Py_ssize_t hi_n = (Py_ssize_t)H * n_i;
    const Py_ssize_t n_hid = 2 * hi_n + (weighted ? 3 : 2) * (Py_ssize_t)H;
    const Py_ssize_t rows = n_hid + H + 1;
    const Py_ssize_t D = (Py_ssize_t)sizeof(double);
    if (H < 1 || n_i < 1 || n_o < 1 || m < 0 || b[0].len != H * m * D || b[1].len != H * m * D ||
        b[2].len != n_i * m * D || b[3].len != hi_n * D || b[4].len != H * D ||
        b[5].len != (weighted ? H : 0) * D || b[6].len != n_o * H * D || b[7].len != n_o * D ||
        b[8].len != n_o * m * D || b[9].len != rows * m * D || b[10].len != n_o * m * D) {
        PyErr_SetString(PyExc_ValueError, "ne_features: buffer sizes do not match the layout");
        goto done;
    }
    const double *fu = b[0].buf, *fl = b[1].buf, *xt = b[2].buf, *sig_dw = b[3].buf,
                 *sig_db = b[4].buf, *beta = b[5].buf, *w2 = b[6].buf, *b2 = b[7].buf,
                 *yt = b[8].buf;
    double *z = b[9].buf, *e = b[10].buf;
    double *zh = z + n_hid * m;
    for (Py_ssize_t i = 0; i < m; i++) z[(rows - 1) * m + i] = 1.0;
    for (int j = 0; j < H; j++) {
        const double *fuj = fu + (Py_ssize_t)j * m, *flj = fl + (Py_ssize_t)j * m;
        const double bj = weighted ? beta[j] : 0.5;
        for (Py_ssize_t i = 0; i < m; i++) {
            const double a = fuj[i], c = flj[i];
            const double du = use_tanh ? 1.0 - a * a : a * (1.0 - a);
            const double dl = use_tanh ? 1.0 - c * c : c * (1.0 - c);
            double h, gu, gl;
            if (!weighted) {
                h = 0.5 * (a + c);
                gu = 0.5 * du;
                gl = 0.5 * dl;
            } else {
                const int up = a >= c;
                const double hi = up ? a : c, lo = up ? c : a;
                h = bj * hi + (1.0 - bj) * lo;
                const double cu = up ? bj : 1.0 - bj;
                gu = cu * du;
                gl = (1.0 - cu) * dl;
                z[(2 * hi_n + 2 * H + j) * m + i] = (hi - lo) * (bj * (1.0 - bj));
            }
            const double gs = gu + gl;
            for (int l = 0; l < n_i; l++) {
                const double x = xt[(Py_ssize_t)l * m + i];
                z[((Py_ssize_t)j * n_i + l) * m + i] = gs * x;
                z[(hi_n + (Py_ssize_t)j * n_i + l) * m + i] = (gu * sig_dw[j * n_i + l]) * x;
            }
            z[(2 * hi_n + j) * m + i] = gs;
            z[(2 * hi_n + H + j) * m + i] = gu * sig_db[j];
            zh[(Py_ssize_t)j * m + i] = h;
        }
    }
    double loss = 0.0;
    for (int k = 0; k < n_o; k++) {
        for (Py_ssize_t i = 0; i < m; i++) {
            double y = 0.0;
            for (int j = 0; j < H; j++) y += w2[k * H + j] * zh[(Py_ssize_t)j * m + i];
            const double r = yt[k * m + i] - (y + b2[k]);
            e[k * m + i] = r;
            loss += r * r;
        }
    }
    ret = PyFloat_FromDouble(loss);
done:
    for (int i = 0; i < 11; i++)
        if (b[i].obj != NULL) PyBuffer_Release(&b[i]);
    return ret;
}

/* ne_assemble(n_hid, n_h, n_o, nj, w2, g, q, jtj, jte): J'J (P, P) and J'e (P,) from
   g = z z' (rows, rows) and q = z e' (rows, n_o), P = n_hid + n_o * (n_h + 1); nj (int32,
   n_hid) the neuron of each hidden row. Parameter order: hidden rows, W2 (k, j), b2 (k). */
static PyObject *ne_assemble(PyObject *self, PyObject *args)
{
    (void)self;
    int n_hid, H, n_o;
    Py_buffer b[6];
    memset(b, 0, sizeof b);
    if (!PyArg_ParseTuple(args, "iiiy*y*y*y*w*w*", &n_hid, &H, &n_o, &b[0], &b[1], &b[2], &b[3],
                          &b[4], &b[5]))
        return NULL;
    PyObject *ret = NULL;
    const Py_ssize_t R = (Py_ssize_t)n_hid + H + 1, P = (Py_ssize_t)n_hid + (Py_ssize_t)n_o * (H + 1);
    const Py_ssize_t D = (Py_ssize_t)sizeof(double);
    if (n_hid < 1 || H < 1 || n_o < 1 || b[0].len != n_hid * (Py_ssize_t)sizeof(int) ||
        b[1].len != n_o * H * D || b[2].len != R * R * D || b[3].len != R * n_o * D ||
        b[4].len != P * P * D || b[5].len != P * D) {
        PyErr_SetString(PyExc_ValueError, "ne_assemble: buffer sizes do not match the layout");
        goto done;
    }
    const int *nj = b[0].buf;
    const double *w2 = b[1].buf, *g = b[2].buf, *q = b[3].buf;
    double *jtj = b[4].buf, *jte = b[5].buf;
    for (int p = 0; p < n_hid; p++) {
        if (nj[p] < 0 || nj[p] >= H) {
            PyErr_SetString(PyExc_ValueError, "ne_assemble: neuron index out of range");
            goto done;
        }
    }
    memset(jtj, 0, (size_t)(P * P) * sizeof(double));
    /* output k's parameters: W2[k, 0..H-1] at n_hid + k H + j, b2[k] at n_hid + n_o H + k;
       in g the matching rows are n_hid + j (h_j) and n_hid + H (the ones) */
#define OUT_IDX(k, t) ((t) < H ? (Py_ssize_t)n_hid + (Py_ssize_t)(k) * H + (t) \
                               : (Py_ssize_t)n_hid + (Py_ssize_t)n_o * H + (k))
    for (int p = 0; p < n_hid; p++) {
        double acc = 0.0;
        for (int k = 0; k < n_o; k++) acc += w2[k * H + nj[p]] * q[p * n_o + k];
        jte[p] = acc;
        for (int r = 0; r < n_hid; r++) {
            double c = 0.0;
            for (int k = 0; k < n_o; k++) c += w2[k * H + nj[p]] * w2[k * H + nj[r]];
            jtj[p * P + r] = c * g[p * R + r];
        }
        for (int k = 0; k < n_o; k++) {
            const double wk = w2[k * H + nj[p]];
            for (int t = 0; t <= H; t++) {
                const double v = wk * g[p * R + n_hid + t];
                jtj[p * P + OUT_IDX(k, t)] = v;
                jtj[OUT_IDX(k, t) * P + p] = v;
            }
        }
    }
    for (int k = 0; k < n_o; k++) {
        for (int t = 0; t <= H; t++) {
            jte[OUT_IDX(k, t)] = q[(n_hid + t) * n_o + k];
            for (int u = 0; u <= H; u++)
                jtj[OUT_IDX(k, t) * P + OUT_IDX(k, u)] = g[(n_hid + t) * R + n_hid + u];
        }
    }
#undef OUT_IDX
    ret = Py_NewRef(Py_None);
done:
    for (int i = 0; i < 6; i++)
        if (b[i].obj != NULL) PyBuffer_Release(&b[i]);
    return ret;
}

static PyMethodDef module_methods[] = {
    {"ne_features", ne_features, METH_VARARGS, "features of the learner's normal equations"},
    {"ne_assemble", ne_assemble, METH_VARARGS, "J'J and J'e from the features' products"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef rough_module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "_rough",
    .m_doc = "Compiled rough-network forward pass (controllers/rmnc/_rough.c)",
    .m_size = -1,
    .m_methods = module_methods,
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
