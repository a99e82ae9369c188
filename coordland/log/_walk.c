/* Compiled pieces of reading a run log (coordland/log/reader.py), for the metrics read of a
   tuning evaluation (issue 11): the record walk of one decompressed chunk (_scan_chunk) and
   the float table of a topic's decoded rows (_table's matrix path, float_table below).

   walk(data, offset, wanted_ids, channels, times, blobs) walks the records of ``data`` from
   ``offset``: a Message record of a wanted channel id appends its log time to times[id] and
   its payload (a bytes copy) to blobs[id]; a Message of a channel id not in ``channels`` (not
   defined yet: its definition may come from the summary) is kept the same way, its lists made
   if missing; other records are stepped over. At a Channel or Schema record it returns
   (offset after it, opcode, body start, body end) so that the caller registers it before
   walking on (its id may become wanted); at the end of the data it returns None. A record that
   runs past the end raises ValueError, as _scan_chunk does. Little-endian fields as the MCAP
   specification writes them: record = opcode u8, length u64, body; message body = channel id
   u16, sequence u32, log time u64, publish time u64, payload.
   tests/unit/test_log_walk.py checks both against the Python paths. */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <string.h>

#define KERNEL_VERSION 1
#define OP_SCHEMA 0x03
#define OP_CHANNEL 0x04
#define OP_MESSAGE 0x05
#define MESSAGE_FIXED 22 /* 2 + 4 + 8 + 8 */

static inline uint64_t le64(const unsigned char *p)
{
    uint64_t v;
    memcpy(&v, p, 8);
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    v = __builtin_bswap64(v);
#endif
    return v;
}

static inline unsigned le16(const unsigned char *p) { return (unsigned)p[0] | ((unsigned)p[1] << 8); }

/* the list d[key], made if missing (setdefault) */
static PyObject *list_of(PyObject *d, PyObject *key)
{
    PyObject *lst = PyDict_GetItemWithError(d, key);
    if (lst != NULL || PyErr_Occurred()) return lst;
    lst = PyList_New(0);
    if (lst == NULL) return NULL;
    const int rc = PyDict_SetItem(d, key, lst);
    Py_DECREF(lst);
    return rc < 0 ? NULL : lst;
}

static int keep(PyObject *times, PyObject *blobs, PyObject *key, uint64_t log_time,
                const unsigned char *payload, Py_ssize_t size, int make)
{
    PyObject *t = make ? list_of(times, key) : PyDict_GetItemWithError(times, key);
    PyObject *b = make ? list_of(blobs, key) : PyDict_GetItemWithError(blobs, key);
    if (t == NULL || b == NULL) {
        if (!PyErr_Occurred()) PyErr_SetObject(PyExc_KeyError, key);
        return -1;
    }
    PyObject *lt = PyLong_FromUnsignedLongLong(log_time);
    if (lt == NULL) return -1;
    int rc = PyList_Append(t, lt);
    Py_DECREF(lt);
    if (rc < 0) return -1;
    PyObject *data = PyBytes_FromStringAndSize((const char *)payload, size);
    if (data == NULL) return -1;
    rc = PyList_Append(b, data);
    Py_DECREF(data);
    return rc;
}

static PyObject *walk(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 6) {
        PyErr_Format(PyExc_TypeError, "walk() takes 6 arguments (%zd given)", nargs);
        return NULL;
    }
    if (!PyBytes_Check(args[0]) || !PyAnySet_Check(args[2]) || !PyDict_Check(args[3]) ||
        !PyDict_Check(args[4]) || !PyDict_Check(args[5])) {
        PyErr_SetString(PyExc_TypeError, "walk(bytes, int, set, dict, dict, dict)");
        return NULL;
    }
    const unsigned char *data = (const unsigned char *)PyBytes_AS_STRING(args[0]);
    const Py_ssize_t end = PyBytes_GET_SIZE(args[0]);
    Py_ssize_t offset = PyLong_AsSsize_t(args[1]);
    if (offset == -1 && PyErr_Occurred()) return NULL;
    PyObject *wanted = args[2], *channels = args[3], *times = args[4], *blobs = args[5];
    while (offset < end) {
        if (end - offset < 9) {
            PyErr_SetString(PyExc_ValueError, "record header runs past the end of its chunk");
            return NULL;
        }
        const unsigned opcode = data[offset];
        const uint64_t length = le64(data + offset + 1);
        const Py_ssize_t body = offset + 9;
        if (length > (uint64_t)(end - body)) {
            PyErr_SetString(PyExc_ValueError, "record runs past the end of its chunk");
            return NULL;
        }
        const Py_ssize_t next = body + (Py_ssize_t)length;
        if (opcode == OP_MESSAGE) {
            if (end - body < MESSAGE_FIXED) { /* struct.unpack_from would fail */
                PyErr_SetString(PyExc_ValueError, "message header runs past the end of its chunk");
                return NULL;
            }
            PyObject *key = PyLong_FromUnsignedLong(le16(data + body));
            if (key == NULL) return NULL;
            const uint64_t log_time = le64(data + body + 6);
            const unsigned char *payload = data + body + MESSAGE_FIXED;
            /* a record shorter than its header: the header read on into the next record, an
               empty payload (what the Python slice gives) */
            const Py_ssize_t size = next > body + MESSAGE_FIXED ? next - (body + MESSAGE_FIXED) : 0;
            int rc = PySet_Contains(wanted, key);
            if (rc == 1) {
                rc = keep(times, blobs, key, log_time, payload, size, 0);
            } else if (rc == 0) {
                rc = PyDict_Contains(channels, key);
                if (rc == 0) rc = keep(times, blobs, key, log_time, payload, size, 1);
            }
            Py_DECREF(key);
            if (rc < 0) return NULL;
        } else if (opcode == OP_CHANNEL || opcode == OP_SCHEMA) {
            return Py_BuildValue("(nInn)", next, opcode, body, next);
        }
        offset = next;
    }
    Py_RETURN_NONE;
}

/* float_table(rows, names, is_bool) -> bytes of len(rows) x len(names) float64, row-major, or
   None. For reader._table's matrix path: every row a dict whose keys are exactly ``names``, in
   order; a float field's value a float (as is), an int (its float, as float() gives, or None
   where it overflows), a bool (1.0, 0.0) or None (NaN: JSON null); a bool field's value True or
   False (1.0, 0.0). Anything else: None, and the caller takes its Python path, which converts
   or refuses as before. */
static PyObject *float_table(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    (void)self;
    if (nargs != 3 || !PyList_Check(args[0]) || !PyTuple_Check(args[1]) ||
        !PyBytes_Check(args[2]) || PyBytes_GET_SIZE(args[2]) != PyTuple_GET_SIZE(args[1])) {
        PyErr_SetString(PyExc_TypeError, "float_table(list, tuple of str, bytes mask)");
        return NULL;
    }
    PyObject *rows = args[0], *names = args[1];
    const char *is_bool = PyBytes_AS_STRING(args[2]);
    const Py_ssize_t n = PyList_GET_SIZE(rows), k = PyTuple_GET_SIZE(names);
    if (n > 0 && k > PY_SSIZE_T_MAX / (Py_ssize_t)sizeof(double) / n) return PyErr_NoMemory();
    PyObject *out = PyBytes_FromStringAndSize(NULL, n * k * (Py_ssize_t)sizeof(double));
    if (out == NULL) return NULL;
    double *m = (double *)PyBytes_AS_STRING(out);
    for (Py_ssize_t r = 0; r < n; r++) {
        PyObject *row = PyList_GET_ITEM(rows, r);
        if (!PyDict_CheckExact(row) || PyDict_GET_SIZE(row) != k) goto refuse;
        Py_ssize_t pos = 0, j = 0;
        PyObject *key, *value;
        while (PyDict_Next(row, &pos, &key, &value)) {
            PyObject *name = PyTuple_GET_ITEM(names, j);
            if (key != name) {
                if (!PyUnicode_CheckExact(key)) goto refuse;
                const int eq = PyUnicode_Compare(key, name);
                if (eq == -1 && PyErr_Occurred()) goto fail;
                if (eq != 0) goto refuse;
            }
            double x;
            if (is_bool[j]) {
                if (value == Py_True)
                    x = 1.0;
                else if (value == Py_False)
                    x = 0.0;
                else
                    goto refuse;
            } else if (PyFloat_CheckExact(value)) {
                x = PyFloat_AS_DOUBLE(value);
            } else if (value == Py_None) {
                x = Py_NAN;
            } else if (value == Py_True || value == Py_False) {
                x = value == Py_True ? 1.0 : 0.0;
            } else if (PyLong_CheckExact(value)) {
                x = PyLong_AsDouble(value);
                if (x == -1.0 && PyErr_Occurred()) {
                    PyErr_Clear();
                    goto refuse;
                }
            } else {
                goto refuse;
            }
            m[r * k + j] = x;
            j++;
        }
    }
    return out;
refuse:
    Py_DECREF(out);
    Py_RETURN_NONE;
fail:
    Py_DECREF(out);
    return NULL;
}

static PyMethodDef module_methods[] = {
    {"float_table", (PyCFunction)(void (*)(void))float_table, METH_FASTCALL,
     "float_table(rows, names, is_bool) -> float64 bytes of the rows' values, or None"},
    {"walk", (PyCFunction)(void (*)(void))walk, METH_FASTCALL,
     "walk(data, offset, wanted_ids, channels, times, blobs) -> None or (next, opcode, "
     "body, end) at a Channel or Schema record"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef walk_module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "_walk",
    .m_doc = "Compiled record walk of an MCAP chunk (coordland/log/_walk.c)",
    .m_size = -1,
    .m_methods = module_methods,
};

PyMODINIT_FUNC PyInit__walk(void)
{
    PyObject *mod = PyModule_Create(&walk_module);
    if (mod == NULL) return NULL;
    if (PyModule_AddIntConstant(mod, "KERNEL_VERSION", KERNEL_VERSION) < 0) {
        Py_DECREF(mod);
        return NULL;
    }
    return mod;
}
