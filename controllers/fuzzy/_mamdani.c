/* Compiled Mamdani inference for controllers/fuzzy/engine.py (issue 11).

   The same inference as MamdaniEngine's numpy path, from the arrays that engine precomputes:
   input gain and clip, Gaussian memberships exp(-(x - c)^2 * k), rule strength AND (min or
   product) of two memberships, per (output, set) slot the maximum over the rules concluding it,
   implication (min or product) with the output sets' membership grids, aggregation by maximum
   over the sets, centroid over the same grid, times sign * output gain.

   Every step is the same IEEE operation as in numpy except two: exp is the C library's (numpy
   may use its own SIMD exp), and the two centroid sums reproduce numpy's pairwise summation
   (numpy/_core/src/umath/loops_utils.h.src, pairwise_sum) rather than calling it. The result is
   deterministic (fixed order, no threads, no fast-math, no FMA contraction: setup flags), and
   tests/unit/test_fuzzy_kernel.py bounds its difference to the numpy path.

   No numpy C API: arrays come in as buffers (bytes or numpy arrays), so building this needs
   only the Python headers. */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

/* Bumped when the constructor's arguments change; engine.py refuses a build of another version. */
#define KERNEL_VERSION 1
#define N_IN 3
#define MAX_SETS 64 /* output sets per output (the spec has 7 to 9) */

typedef struct {
    PyObject_HEAD
    int and_min, impl_min;
    int n_mu;       /* memberships: N_IN * n_lab */
    int n_lab;      /* sets per input */
    int n_rules;
    int n_out;
    int n_slots;    /* n_out * n_sets (padded set count, as the numpy path) */
    int n_sets;
    Py_ssize_t res; /* centroid nodes per output */
    double gin[N_IN], lo[N_IN], hi[N_IN];
    double *c, *k;              /* (N_IN, n_lab) */
    int *r_first, *r_second;    /* per rule: indices into mu */
    int *r_slot;                /* per rule: its output slot j * n_sets + s */
    int *sets_per_out;          /* (n_out,) real sets (the rest are padding) */
    double *m;                  /* (n_out, n_sets, res) membership grids */
    double *mblock;             /* (n_out, n_blocks, sets_per_out[j]) largest m per block */
    Py_ssize_t n_blocks;
    double *y;                  /* (n_out, res) centroid nodes */
    double *sign;               /* (n_out,) sign * output gain */
    double *mu, *act, *agg;     /* work buffers */
    PyObject *error;            /* exception class raised for non-finite input */
    PyObject *names;            /* tuple of the input names, for the message */
} Kernel;

/* numpy's pairwise sum (unroll 8, block 128), and the same over the products a[i] * b[i]. */
#define PW_BLOCKSIZE 128

static double pairwise_sum(const double *a, Py_ssize_t n)
{
    if (n < 8) {
        double res = 0.0;
        for (Py_ssize_t i = 0; i < n; i++) res += a[i];
        return res;
    }
    if (n <= PW_BLOCKSIZE) {
        double r[8];
        Py_ssize_t i;
        for (int j = 0; j < 8; j++) r[j] = a[j];
        for (i = 8; i < n - (n % 8); i += 8)
            for (int j = 0; j < 8; j++) r[j] += a[i + j];
        double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for (; i < n; i++) res += a[i];
        return res;
    }
    Py_ssize_t n2 = n / 2;
    n2 -= n2 % 8;
    return pairwise_sum(a, n2) + pairwise_sum(a + n2, n - n2);
}

static double pairwise_sum_prod(const double *a, const double *b, Py_ssize_t n)
{
    if (n < 8) {
        double res = 0.0;
        for (Py_ssize_t i = 0; i < n; i++) res += a[i] * b[i];
        return res;
    }
    if (n <= PW_BLOCKSIZE) {
        double r[8];
        Py_ssize_t i;
        for (int j = 0; j < 8; j++) r[j] = a[j] * b[j];
        for (i = 8; i < n - (n % 8); i += 8)
            for (int j = 0; j < 8; j++) r[j] += a[i + j] * b[i + j];
        double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for (; i < n; i++) res += a[i] * b[i];
        return res;
    }
    Py_ssize_t n2 = n / 2;
    n2 -= n2 % 8;
    return pairwise_sum_prod(a, b, n2) + pairwise_sum_prod(a + n2, b + n2, n - n2);
}

static inline double dmin(double a, double b) { return a < b ? a : b; }
static inline double dmax(double a, double b) { return a > b ? a : b; }

/* Aggregation agg[q] = max over the sets s of impl(a[s], m[s][q]), q < R, exactly (the same
   values as the maximum over every set): per block of BLOCK nodes, each set's contribution is
   bounded by impl(a[s], mblock[s][block]) (mblock: the set's largest membership in the block;
   min and product are monotone, also in rounding, so the bound holds). The set of the largest
   bound goes first; every other set is skipped where its bound is <= the smallest aggregated
   value of the block so far, for then its maximum with agg would change nothing. Every value
   is >= +0. Measured on the shipped spec: about 1.15 of the 9 sets are applied per block. */
#define BLOCK 32

/* agg[q] = max(agg[q], impl(as, ms[q])) (or the plain contribution if first) over [q0, q1);
   returns the smallest new agg in the range. With SSE2 (every x86-64) two nodes per
   instruction: _mm_min_pd(x, y) is exactly x < y ? x : y and _mm_max_pd(x, y) x > y ? x : y
   (Intel SDM), the scalar dmin and dmax, so both branches give the same bits. */
static inline double apply_set(int impl_min, int first, double as, const double *ms,
                               Py_ssize_t q0, Py_ssize_t q1, double *agg)
{
    double low = INFINITY;
    Py_ssize_t q = q0;
#ifdef __SSE2__
    const __m128d va = _mm_set1_pd(as);
    __m128d l0 = _mm_set1_pd(INFINITY), l1 = l0;
    for (; q + 4 <= q1; q += 4) {
        __m128d m0 = _mm_loadu_pd(ms + q), m1 = _mm_loadu_pd(ms + q + 2);
        __m128d v0 = impl_min ? _mm_min_pd(va, m0) : _mm_mul_pd(va, m0);
        __m128d v1 = impl_min ? _mm_min_pd(va, m1) : _mm_mul_pd(va, m1);
        if (!first) {
            v0 = _mm_max_pd(_mm_loadu_pd(agg + q), v0);
            v1 = _mm_max_pd(_mm_loadu_pd(agg + q + 2), v1);
        }
        _mm_storeu_pd(agg + q, v0);
        _mm_storeu_pd(agg + q + 2, v1);
        l0 = _mm_min_pd(l0, v0);
        l1 = _mm_min_pd(l1, v1);
    }
    double lanes[2];
    _mm_storeu_pd(lanes, _mm_min_pd(l0, l1));
    low = dmin(lanes[0], lanes[1]);
#endif
    for (; q < q1; q++) {
        double v = impl_min ? dmin(as, ms[q]) : as * ms[q];
        if (!first) v = dmax(agg[q], v);
        agg[q] = v;
        low = dmin(low, v);
    }
    return low;
}

static void aggregate(int impl_min, const double *a, const double *m, const double *mblock,
                      int ns, Py_ssize_t R, Py_ssize_t n_blocks, double *agg)
{
    double ub[MAX_SETS];
    for (Py_ssize_t blk = 0; blk < n_blocks; blk++) {
        const Py_ssize_t q0 = blk * BLOCK, q1 = q0 + BLOCK < R ? q0 + BLOCK : R;
        const double *mb = mblock + blk * ns;
        int best = 0;
        double top = -1.0;
        for (int s = 0; s < ns; s++) {
            const double u = impl_min ? dmin(a[s], mb[s]) : a[s] * mb[s];
            ub[s] = u;
            if (u > top) {
                top = u;
                best = s;
            }
        }
        if (top <= 0.0) {
            for (Py_ssize_t q = q0; q < q1; q++) agg[q] = 0.0;
            continue;
        }
        double low = apply_set(impl_min, 1, a[best], m + (Py_ssize_t)best * R, q0, q1, agg);
        for (int s = 0; s < ns; s++) {
            if (s != best && ub[s] > low)
                low = apply_set(impl_min, 0, a[s], m + (Py_ssize_t)s * R, q0, q1, agg);
        }
    }
}

/* The inference for one clipped-and-scaled input triple; writes n_out outputs. */
static void infer(Kernel *K, const double xs[N_IN], double *out)
{
    const int n_lab = K->n_lab;
    double *mu = K->mu, *act = K->act, *agg = K->agg;
    const Py_ssize_t R = K->res;
    for (int i = 0; i < N_IN; i++) {
        for (int l = 0; l < n_lab; l++) {
            double d = xs[i] - K->c[i * n_lab + l];
            mu[i * n_lab + l] = exp(-(d * d) * K->k[i * n_lab + l]);
        }
    }
    for (int s = 0; s < K->n_slots; s++) act[s] = 0.0;
    for (int r = 0; r < K->n_rules; r++) {
        double a = mu[K->r_first[r]], b = mu[K->r_second[r]];
        double w = K->and_min ? dmin(a, b) : a * b;
        double *slot = act + K->r_slot[r];
        *slot = dmax(*slot, w);
    }
    for (int j = 0; j < K->n_out; j++) {
        const double *aj = act + (Py_ssize_t)j * K->n_sets;
        const double *mj = K->m + (Py_ssize_t)j * K->n_sets * R;
        const double *bj = K->mblock + (Py_ssize_t)j * K->n_sets * K->n_blocks;
        const int ns = K->sets_per_out[j];
        aggregate(K->impl_min, aj, mj, bj, ns, R, K->n_blocks, agg);
        const double den = pairwise_sum(agg, R);
        const double num = pairwise_sum_prod(agg, K->y + (Py_ssize_t)j * R, R);
        out[j] = (den > 0.0 ? num / den : 0.0) * K->sign[j];
    }
}

static inline double clip_in(const Kernel *K, int i, double x)
{
    double v = x * K->gin[i];
    if (v < K->lo[i]) v = K->lo[i];
    if (v > K->hi[i]) v = K->hi[i];
    return v;
}

/* Kernel.one(e_alpha_deg, e_gamma_deg, e_hdot_fps) -> tuple of n_out floats */
static PyObject *Kernel_one(Kernel *K, PyObject *const *args, Py_ssize_t nargs)
{
    if (nargs != N_IN) {
        PyErr_Format(PyExc_TypeError, "one() takes %d arguments (%zd given)", N_IN, nargs);
        return NULL;
    }
    double xs[N_IN], out[8];
    for (int i = 0; i < N_IN; i++) {
        double x = PyFloat_AsDouble(args[i]);
        if (x == -1.0 && PyErr_Occurred()) return NULL;
        if (!isfinite(x)) {
            PyObject *text = PyObject_Str(args[i]);
            if (text == NULL) return NULL;
            PyErr_Format(K->error, "fuzzy engine input: %U is not finite (%U)",
                         PyTuple_GET_ITEM(K->names, i), text);
            Py_DECREF(text);
            return NULL;
        }
        xs[i] = clip_in(K, i, x);
    }
    infer(K, xs, out);
    PyObject *t = PyTuple_New(K->n_out);
    if (t == NULL) return NULL;
    for (int j = 0; j < K->n_out; j++) {
        PyObject *v = PyFloat_FromDouble(out[j]);
        if (v == NULL) {
            Py_DECREF(t);
            return NULL;
        }
        PyTuple_SET_ITEM(t, j, v);
    }
    return t;
}

/* Kernel.batch(x, out): x a C-contiguous float64 buffer (n, 3), out a writable one (n, n_out).
   The caller has checked that x is finite. */
static PyObject *Kernel_batch(Kernel *K, PyObject *args)
{
    Py_buffer xb, ob;
    if (!PyArg_ParseTuple(args, "y*w*", &xb, &ob)) return NULL;
    PyObject *ret = NULL;
    Py_ssize_t n = xb.len / (Py_ssize_t)(N_IN * sizeof(double));
    if (xb.len != n * (Py_ssize_t)(N_IN * sizeof(double)) ||
        ob.len != n * (Py_ssize_t)(K->n_out * sizeof(double))) {
        PyErr_SetString(PyExc_ValueError, "batch(): buffer sizes do not match (n, 3) and (n, n_out)");
        goto done;
    }
    const double *x = (const double *)xb.buf;
    double *o = (double *)ob.buf;
    for (Py_ssize_t r = 0; r < n; r++) {
        double xs[N_IN];
        for (int i = 0; i < N_IN; i++) xs[i] = clip_in(K, i, x[r * N_IN + i]);
        infer(K, xs, o + r * K->n_out);
    }
    ret = Py_NewRef(Py_None);
done:
    PyBuffer_Release(&xb);
    PyBuffer_Release(&ob);
    return ret;
}

static void Kernel_dealloc(Kernel *K)
{
    free(K->c); free(K->k); free(K->r_first); free(K->r_second); free(K->r_slot);
    free(K->sets_per_out); free(K->m); free(K->mblock); free(K->y); free(K->sign);
    free(K->mu); free(K->act); free(K->agg);
    Py_XDECREF(K->error);
    Py_XDECREF(K->names);
    Py_TYPE(K)->tp_free((PyObject *)K);
}

/* Copy a buffer of exactly `count` items of `size` bytes into fresh memory. */
static void *take(Py_buffer *b, Py_ssize_t count, size_t size, const char *what)
{
    if (b->len != count * (Py_ssize_t)size) {
        PyErr_Format(PyExc_ValueError, "Kernel: %s has %zd bytes, expected %zd", what, b->len,
                     count * (Py_ssize_t)size);
        return NULL;
    }
    void *p = malloc(count > 0 ? (size_t)count * size : 1);
    if (p == NULL) {
        PyErr_NoMemory();
        return NULL;
    }
    memcpy(p, b->buf, (size_t)b->len);
    return p;
}

/* Kernel(and_min, impl_min, n_lab, n_sets, res, gin, lo, hi, c, k, r_first, r_second, r_slot,
          sets_per_out, sign, m, y, error, names); float arrays float64, index arrays int32
   (native byte order). */
static int Kernel_init(Kernel *K, PyObject *args, PyObject *kwds)
{
    int and_min, impl_min, n_lab, n_sets;
    Py_ssize_t res;
    Py_buffer b[12];
    PyObject *error, *names;
    if (kwds != NULL && PyDict_GET_SIZE(kwds) > 0) {
        PyErr_SetString(PyExc_TypeError, "Kernel() takes positional arguments only");
        return -1;
    }
    if (!PyArg_ParseTuple(args, "ppiiny*y*y*y*y*y*y*y*y*y*y*y*OO!", &and_min, &impl_min, &n_lab,
                          &n_sets, &res, &b[0], &b[1], &b[2], &b[3], &b[4], &b[5], &b[6], &b[7],
                          &b[8], &b[9], &b[10], &b[11], &error, &PyTuple_Type, &names))
        return -1;
    int rc = -1;
    Py_ssize_t n_rules = b[5].len / (Py_ssize_t)sizeof(int);
    Py_ssize_t n_out = b[8].len / (Py_ssize_t)sizeof(int);
    if (K->c != NULL) {
        PyErr_SetString(PyExc_TypeError, "Kernel: already initialised");
        goto done;
    }
    if (n_lab < 1 || n_sets < 1 || res < 1 || n_out < 1 || n_out > 8 ||
        PyTuple_GET_SIZE(names) != N_IN) {
        PyErr_SetString(PyExc_ValueError, "Kernel: bad sizes");
        goto done;
    }
    K->and_min = and_min;
    K->impl_min = impl_min;
    K->n_lab = n_lab;
    K->n_mu = N_IN * n_lab;
    K->n_sets = n_sets;
    K->n_out = (int)n_out;
    K->n_slots = (int)n_out * n_sets;
    K->n_rules = (int)n_rules;
    K->res = res;
    if (b[0].len != N_IN * (Py_ssize_t)sizeof(double) || b[1].len != b[0].len ||
        b[2].len != b[0].len) {
        PyErr_SetString(PyExc_ValueError, "Kernel: gin, lo, hi need 3 float64 each");
        goto done;
    }
    memcpy(K->gin, b[0].buf, sizeof K->gin);
    memcpy(K->lo, b[1].buf, sizeof K->lo);
    memcpy(K->hi, b[2].buf, sizeof K->hi);
    if (!(K->c = take(&b[3], K->n_mu, sizeof(double), "c"))) goto done;
    if (!(K->k = take(&b[4], K->n_mu, sizeof(double), "k"))) goto done;
    if (!(K->r_first = take(&b[5], n_rules, sizeof(int), "r_first"))) goto done;
    if (!(K->r_second = take(&b[6], n_rules, sizeof(int), "r_second"))) goto done;
    if (!(K->r_slot = take(&b[7], n_rules, sizeof(int), "r_slot"))) goto done;
    if (!(K->sets_per_out = take(&b[8], n_out, sizeof(int), "sets_per_out"))) goto done;
    if (!(K->sign = take(&b[9], n_out, sizeof(double), "sign"))) goto done;
    if (!(K->m = take(&b[10], n_out * n_sets * res, sizeof(double), "m"))) goto done;
    if (!(K->y = take(&b[11], n_out * res, sizeof(double), "y"))) goto done;
    for (Py_ssize_t r = 0; r < n_rules; r++) {
        if (K->r_first[r] < 0 || K->r_first[r] >= K->n_mu || K->r_second[r] < 0 ||
            K->r_second[r] >= K->n_mu || K->r_slot[r] < 0 || K->r_slot[r] >= K->n_slots) {
            PyErr_SetString(PyExc_ValueError, "Kernel: rule index out of range");
            goto done;
        }
    }
    for (Py_ssize_t j = 0; j < n_out; j++) {
        if (K->sets_per_out[j] < 0 || K->sets_per_out[j] > n_sets) {
            PyErr_SetString(PyExc_ValueError, "Kernel: sets_per_out out of range");
            goto done;
        }
    }
    if (n_sets > MAX_SETS) {
        PyErr_Format(PyExc_ValueError, "Kernel: at most %d output sets", MAX_SETS);
        goto done;
    }
    K->n_blocks = (res + BLOCK - 1) / BLOCK;
    K->mblock = malloc(sizeof(double) * (size_t)(n_out * n_sets * K->n_blocks));
    if (!K->mblock) {
        PyErr_NoMemory();
        goto done;
    }
    for (Py_ssize_t j = 0; j < n_out; j++) {
        const int ns = K->sets_per_out[j];
        double *mbj = K->mblock + j * n_sets * K->n_blocks;
        for (int s = 0; s < ns; s++) {
            const double *row = K->m + (j * n_sets + s) * res;
            for (Py_ssize_t blk = 0; blk < K->n_blocks; blk++) {
                const Py_ssize_t q1 = (blk + 1) * BLOCK < res ? (blk + 1) * BLOCK : res;
                double mx = row[blk * BLOCK];
                for (Py_ssize_t q = blk * BLOCK + 1; q < q1; q++) mx = dmax(mx, row[q]);
                mbj[blk * ns + s] = mx;
            }
        }
    }
    K->mu = malloc(sizeof(double) * (size_t)K->n_mu);
    K->act = malloc(sizeof(double) * (size_t)K->n_slots);
    K->agg = malloc(sizeof(double) * (size_t)res);
    if (!K->mu || !K->act || !K->agg) {
        PyErr_NoMemory();
        goto done;
    }
    Py_INCREF(error);
    Py_INCREF(names);
    K->error = error;
    K->names = names;
    rc = 0;
done:
    for (int i = 0; i < 12; i++) PyBuffer_Release(&b[i]);
    return rc;
}

static PyMethodDef Kernel_methods[] = {
    {"one", (PyCFunction)(void (*)(void))Kernel_one, METH_FASTCALL,
     "one(e_alpha_deg, e_gamma_deg, e_hdot_fps) -> (delta_t_deg, delta_e_deg)"},
    {"batch", (PyCFunction)Kernel_batch, METH_VARARGS,
     "batch(x, out): rows of x (n, 3) float64 into out (n, n_out) float64"},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject KernelType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "coordland.controllers.fuzzy._mamdani.Kernel",
    .tp_doc = "Mamdani inference from MamdaniEngine's precomputed arrays (see engine.py)",
    .tp_basicsize = sizeof(Kernel),
    .tp_itemsize = 0,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Kernel_init,
    .tp_dealloc = (destructor)Kernel_dealloc,
    .tp_methods = Kernel_methods,
};

static struct PyModuleDef mamdani_module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "_mamdani",
    .m_doc = "Compiled Mamdani inference (controllers/fuzzy/_mamdani.c)",
    .m_size = -1,
};

PyMODINIT_FUNC PyInit__mamdani(void)
{
    if (PyType_Ready(&KernelType) < 0) return NULL;
    PyObject *mod = PyModule_Create(&mamdani_module);
    if (mod == NULL) return NULL;
    if (PyModule_AddIntConstant(mod, "KERNEL_VERSION", KERNEL_VERSION) < 0 ||
        PyModule_AddObjectRef(mod, "Kernel", (PyObject *)&KernelType) < 0) {
        Py_DECREF(mod);
        return NULL;
    }
    return mod;
}
