/* The background run log's call queue (coordland/log/background.py, issue 11): the stepping
   process's side of BackgroundLogWriter in C, and the writer process's replay of it.

   CallQueue(batch_calls, next_send_s, due, intern_type, dumps)
     Has the per-message methods of RunLogWriter (state, command, touchdown, fix, pose, scene,
     event, message, message_encoded, message_row; positional or by keyword, event's vehicle
     defaulting to None). Each call is serialised at once into one growing buffer: an opcode,
     then every argument as a tagged value (below). After a call whose t_s is at or past
     ``next_send_s``, or when ``batch_calls`` calls are queued, it calls ``due(t_s)``, which
     takes the buffer (``take()``) and writes it down the pipe. Nothing per call is kept as a
     Python object, and nothing is pickled, except values of other types (below).
   Replayer(methods, loads)
     ``replay(data)`` decodes what take() returned and calls ``methods[opcode](*args)`` for
     each call, in order, with the same values type for type (a float stays a float, a tuple a
     tuple, a bool a bool), so the writer process makes the very calls the pickle path replays
     and writes the same file. The first exception a method raises stops the replay and is
     raised. The two sides' tables (strings, interned objects, schemas) live in the queue and
     the replayer across batches, so a Replayer reads one CallQueue's batches in order.

   Values: float (exact type) 'f' + 8 bytes; True 'T', False 'F', None 'N'; int (exact, fits
   int64) 'i' + 8 bytes; str (exact) the first time 'S' + u32 length + UTF-8 (given the next
   table id), then 's' + u32 id; tuple 't', list 'l' + u32 count + items; dict 'd' + u32 count
   + key, value pairs (insertion order); bytes 'y' + u32 length + data; an instance of
   ``intern_type`` (the RowEncoder) 'O' + u32 id + u32 length + its pickle the first time, then
   'o' + u32 id (the replayer keeps the unpickled object); anything else (a float or str
   subclass, a dataclass, a big int, a str with lone surrogates) 'P' + u32 length + its pickle
   (``dumps``). The schema argument of message, message_encoded and message_row is 'c' when it
   is the object last given for the same topic: the writer reads a schema only when it
   registers the topic, so the replayer passes the object it decoded for that topic then.
   Native byte order (the writer process is a fork of the stepping one). */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stdint.h>
#include <string.h>

#define KERNEL_VERSION 1
#define MAX_DEPTH 32
#define MAX_STRINGS 65536

/* opcodes: index into OPS and into the replayer's methods tuple */
enum { OP_STATE, OP_COMMAND, OP_TOUCHDOWN, OP_FIX, OP_POSE, OP_SCENE, OP_EVENT, OP_MESSAGE,
       OP_MESSAGE_ENCODED, OP_MESSAGE_ROW, N_OPS };

typedef struct {
    const char *name;
    int nargs;      /* parameters after self */
    int t_index;    /* the parameter that is t_s */
    int optional;   /* trailing parameters defaulting to None */
    int schema;     /* the schema parameter's index (the topic is parameter 0), or -1 */
    const char *params[7];
} Op;

static const Op OPS[N_OPS] = {
    {"state", 3, 1, 0, -1, {"vehicle", "t_s", "values"}},
    {"command", 3, 1, 0, -1, {"vehicle", "t_s", "values"}},
    {"touchdown", 3, 1, 0, -1, {"vehicle", "t_s", "values"}},
    {"fix", 5, 1, 0, -1, {"vehicle", "t_s", "lat_deg", "lon_deg", "alt_m"}},
    {"pose", 2, 0, 0, -1, {"t_s", "poses"}},
    {"scene", 2, 0, 0, -1, {"t_s", "runways"}},
    {"event", 4, 0, 1, -1, {"t_s", "level", "text", "vehicle"}},
    {"message", 5, 1, 0, 4, {"topic", "t_s", "payload", "schema_name", "schema"}},
    {"message_encoded", 5, 1, 0, 4, {"topic", "t_s", "data", "schema_name", "schema"}},
    {"message_row", 6, 1, 0, 5,
     {"topic", "t_s", "encoder", "values", "schema_name", "schema"}},
};

/* ---------------------------------------------------------------------------------------- */
/* the queue (stepping process)                                                              */

typedef struct {
    PyObject_HEAD
    char *buf;
    Py_ssize_t len, cap;
    Py_ssize_t calls, batch_calls;
    double next_send_s;
    PyObject *due;         /* callable(t_s), or None */
    PyObject *intern_type; /* its instances are interned by identity */
    PyObject *dumps;       /* pickle.dumps (with its protocol) */
    PyObject *strings;     /* str -> id */
    PyObject *string_list; /* the same strings, by id (to take back a failed call's) */
    PyObject *objects;     /* id(obj) -> id; the objects are kept alive in kept */
    PyObject *kept;
    PyObject *schemas;     /* topic -> the schema object last sent for it */
} CallQueue;

static int grow(CallQueue *Q, Py_ssize_t need)
{
    if (Q->len + need <= Q->cap) return 0;
    Py_ssize_t cap = Q->cap ? Q->cap : 1 << 16;
    while (cap < Q->len + need) cap *= 2;
    char *buf = PyMem_Realloc(Q->buf, cap);
    if (buf == NULL) {
        PyErr_NoMemory();
        return -1;
    }
    Q->buf = buf;
    Q->cap = cap;
    return 0;
}

static inline int put_byte(CallQueue *Q, char c)
{
    if (grow(Q, 1) < 0) return -1;
    Q->buf[Q->len++] = c;
    return 0;
}

static inline int put_tag_u32(CallQueue *Q, char tag, uint32_t n)
{
    if (grow(Q, 5) < 0) return -1;
    Q->buf[Q->len] = tag;
    memcpy(Q->buf + Q->len + 1, &n, 4);
    Q->len += 5;
    return 0;
}

static int put_blob(CallQueue *Q, const char *data, Py_ssize_t n)
{
    if (n > (Py_ssize_t)UINT32_MAX) {
        PyErr_SetString(PyExc_OverflowError, "CallQueue: a value of over 4 GiB");
        return -1;
    }
    uint32_t n32 = (uint32_t)n;
    if (grow(Q, 4 + n) < 0) return -1;
    memcpy(Q->buf + Q->len, &n32, 4);
    memcpy(Q->buf + Q->len + 4, data, n);
    Q->len += 4 + n;
    return 0;
}

static int put_pickle(CallQueue *Q, PyObject *v)
{
    PyObject *data = PyObject_CallOneArg(Q->dumps, v);
    if (data == NULL) return -1;
    if (!PyBytes_Check(data)) {
        Py_DECREF(data);
        PyErr_SetString(PyExc_TypeError, "CallQueue: dumps() must return bytes");
        return -1;
    }
    int rc = put_blob(Q, PyBytes_AS_STRING(data), PyBytes_GET_SIZE(data));
    Py_DECREF(data);
    return rc;
}

static int put_str(CallQueue *Q, PyObject *v)
{
    PyObject *id = PyDict_GetItemWithError(Q->strings, v);
    if (id != NULL) return put_tag_u32(Q, 's', (uint32_t)PyLong_AsUnsignedLong(id));
    if (PyErr_Occurred()) return -1;
    Py_ssize_t n;
    const char *utf8 = PyUnicode_AsUTF8AndSize(v, &n);
    Py_ssize_t count = PyDict_GET_SIZE(Q->strings);
    if (utf8 == NULL || count >= MAX_STRINGS) { /* lone surrogates, or a full table */
        PyErr_Clear();
        if (put_byte(Q, 'P') < 0) return -1;
        return put_pickle(Q, v);
    }
    PyObject *new_id = PyLong_FromSsize_t(count);
    if (new_id == NULL) return -1;
    int rc = PyDict_SetItem(Q->strings, v, new_id);
    Py_DECREF(new_id);
    if (rc < 0) return -1;
    if (PyList_Append(Q->string_list, v) < 0) {
        PyDict_DelItem(Q->strings, v);
        return -1;
    }
    if (put_byte(Q, 'S') < 0) return -1;
    return put_blob(Q, utf8, n);
}

static int put_interned(CallQueue *Q, PyObject *v)
{
    PyObject *key = PyLong_FromVoidPtr(v);
    if (key == NULL) return -1;
    PyObject *id = PyDict_GetItemWithError(Q->objects, key);
    if (id != NULL) {
        Py_DECREF(key);
        return put_tag_u32(Q, 'o', (uint32_t)PyLong_AsUnsignedLong(id));
    }
    if (PyErr_Occurred()) {
        Py_DECREF(key);
        return -1;
    }
    Py_ssize_t count = PyList_GET_SIZE(Q->kept);
    PyObject *new_id = PyLong_FromSsize_t(count);
    if (new_id == NULL || PyDict_SetItem(Q->objects, key, new_id) < 0 ||
        PyList_Append(Q->kept, v) < 0) { /* kept alive: its address stays its own */
        Py_XDECREF(new_id);
        Py_DECREF(key);
        return -1;
    }
    Py_DECREF(new_id);
    Py_DECREF(key);
    if (put_tag_u32(Q, 'O', (uint32_t)count) < 0) return -1;
    return put_pickle(Q, v);
}

static int put_value(CallQueue *Q, PyObject *v, int depth);

static int put_items(CallQueue *Q, char tag, PyObject *seq, int depth)
{
    const int is_list = PyList_CheckExact(seq);
    const Py_ssize_t n = is_list ? PyList_GET_SIZE(seq) : PyTuple_GET_SIZE(seq);
    if (n > (Py_ssize_t)UINT32_MAX) {
        PyErr_SetString(PyExc_OverflowError, "CallQueue: a sequence of over 2**32 items");
        return -1;
    }
    if (put_tag_u32(Q, tag, (uint32_t)n) < 0) return -1;
    for (Py_ssize_t i = 0; i < n; i++) {
        if (is_list && PyList_GET_SIZE(seq) != n) {
            PyErr_SetString(PyExc_RuntimeError, "CallQueue: a list changed size while queued");
            return -1;
        }
        PyObject *item = is_list ? PyList_GET_ITEM(seq, i) : PyTuple_GET_ITEM(seq, i);
        Py_INCREF(item);
        int rc = put_value(Q, item, depth + 1);
        Py_DECREF(item);
        if (rc < 0) return -1;
    }
    return 0;
}

static int put_value(CallQueue *Q, PyObject *v, int depth)
{
    if (PyFloat_CheckExact(v)) {
        const double x = PyFloat_AS_DOUBLE(v);
        if (grow(Q, 9) < 0) return -1;
        Q->buf[Q->len] = 'f';
        memcpy(Q->buf + Q->len + 1, &x, 8);
        Q->len += 9;
        return 0;
    }
    if (v == Py_True) return put_byte(Q, 'T');
    if (v == Py_False) return put_byte(Q, 'F');
    if (v == Py_None) return put_byte(Q, 'N');
    if (depth >= MAX_DEPTH) goto pickled;
    if (PyUnicode_CheckExact(v)) return put_str(Q, v);
    if (PyTuple_CheckExact(v)) return put_items(Q, 't', v, depth);
    if (PyList_CheckExact(v)) return put_items(Q, 'l', v, depth);
    if (PyLong_CheckExact(v)) {
        int overflow = 0;
        const long long x = PyLong_AsLongLongAndOverflow(v, &overflow);
        if (x == -1 && PyErr_Occurred()) return -1;
        if (overflow) goto pickled;
        const int64_t x64 = (int64_t)x;
        if (grow(Q, 9) < 0) return -1;
        Q->buf[Q->len] = 'i';
        memcpy(Q->buf + Q->len + 1, &x64, 8);
        Q->len += 9;
        return 0;
    }
    if (PyDict_CheckExact(v)) {
        const Py_ssize_t n = PyDict_GET_SIZE(v);
        if (put_tag_u32(Q, 'd', (uint32_t)n) < 0) return -1;
        Py_ssize_t pos = 0, seen = 0;
        PyObject *key, *value;
        while (PyDict_Next(v, &pos, &key, &value)) {
            if (++seen > n || PyDict_GET_SIZE(v) != n) break;
            Py_INCREF(key);
            Py_INCREF(value);
            int rc = put_value(Q, key, depth + 1);
            if (rc == 0) rc = put_value(Q, value, depth + 1);
            Py_DECREF(key);
            Py_DECREF(value);
            if (rc < 0) return -1;
        }
        if (seen != n || PyDict_GET_SIZE(v) != n) {
            PyErr_SetString(PyExc_RuntimeError, "CallQueue: a dict changed size while queued");
            return -1;
        }
        return 0;
    }
    if (PyBytes_CheckExact(v)) {
        if (put_byte(Q, 'y') < 0) return -1;
        return put_blob(Q, PyBytes_AS_STRING(v), PyBytes_GET_SIZE(v));
    }
    if (Q->intern_type != Py_None && (PyObject *)Py_TYPE(v) == Q->intern_type)
        return put_interned(Q, v);
pickled:
    if (put_byte(Q, 'P') < 0) return -1;
    return put_pickle(Q, v);
}

/* the schema argument: 'c' when it is the object last sent for this topic */
static int put_schema(CallQueue *Q, PyObject *topic, PyObject *schema)
{
    if (!PyUnicode_CheckExact(topic)) return put_value(Q, schema, 0);
    PyObject *last = PyDict_GetItemWithError(Q->schemas, topic);
    if (last == schema) return put_byte(Q, 'c');
    if (last == NULL && PyErr_Occurred()) return -1;
    if (PyDict_SetItem(Q->schemas, topic, schema) < 0) return -1;
    return put_value(Q, schema, 0);
}

static PyObject *queue_call(CallQueue *Q, int op, PyObject *const *args, Py_ssize_t nargs,
                            PyObject *kwnames)
{
    const Op *o = &OPS[op];
    PyObject *params[7] = {NULL};
    if (nargs > o->nargs) {
        PyErr_Format(PyExc_TypeError, "%s() takes %d arguments (%zd given)", o->name, o->nargs,
                     nargs);
        return NULL;
    }
    for (Py_ssize_t i = 0; i < nargs; i++) params[i] = args[i];
    if (kwnames != NULL) {
        for (Py_ssize_t k = 0; k < PyTuple_GET_SIZE(kwnames); k++) {
            PyObject *name = PyTuple_GET_ITEM(kwnames, k);
            int found = -1;
            for (int j = 0; j < o->nargs; j++) {
                if (PyUnicode_CompareWithASCIIString(name, o->params[j]) == 0) {
                    found = j;
                    break;
                }
            }
            if (found < 0) {
                PyErr_Format(PyExc_TypeError, "%s() got an unexpected keyword argument %R",
                             o->name, name);
                return NULL;
            }
            if (params[found] != NULL) {
                PyErr_Format(PyExc_TypeError, "%s() got multiple values for argument %R",
                             o->name, name);
                return NULL;
            }
            params[found] = args[nargs + k];
        }
    }
    for (int j = 0; j < o->nargs; j++) {
        if (params[j] != NULL) continue;
        if (j >= o->nargs - o->optional) {
            params[j] = Py_None;
            continue;
        }
        PyErr_Format(PyExc_TypeError, "%s() missing required argument '%s'", o->name,
                     o->params[j]);
        return NULL;
    }
    PyObject *t_obj = params[o->t_index];
    const double t_s = PyFloat_CheckExact(t_obj) ? PyFloat_AS_DOUBLE(t_obj)
                                                 : PyFloat_AsDouble(t_obj);
    if (t_s == -1.0 && PyErr_Occurred()) return NULL;
    const Py_ssize_t mark = Q->len;
    const Py_ssize_t n_strings = PyList_GET_SIZE(Q->string_list);
    const Py_ssize_t n_kept = PyList_GET_SIZE(Q->kept);
    PyObject *schema_topic = NULL, *schema_before = NULL;
    if (o->schema >= 0 && PyUnicode_CheckExact(params[0])) {
        schema_before = PyDict_GetItemWithError(Q->schemas, params[0]);
        if (schema_before == NULL && PyErr_Occurred()) return NULL;
        schema_topic = params[0];
        Py_XINCREF(schema_before);
    }
    if (put_byte(Q, (char)op) < 0) goto fail;
    for (int j = 0; j < o->nargs; j++) {
        int rc = j == o->schema ? put_schema(Q, params[0], params[j])
                                : put_value(Q, params[j], 0);
        if (rc < 0) goto fail;
    }
    Py_XDECREF(schema_before);
    Q->calls++;
    if ((t_s >= Q->next_send_s || Q->calls >= Q->batch_calls) && Q->due != Py_None) {
        PyObject *r = PyObject_CallOneArg(Q->due, t_obj);
        if (r == NULL) return NULL;
        Py_DECREF(r);
    }
    Py_RETURN_NONE;
fail: /* a call is queued whole or not at all: the tables forget what it added */
    Q->len = mark;
    {
        PyObject *et, *ev, *tb;
        PyErr_Fetch(&et, &ev, &tb);
        for (Py_ssize_t i = PyList_GET_SIZE(Q->string_list) - 1; i >= n_strings; i--)
            if (PyDict_DelItem(Q->strings, PyList_GET_ITEM(Q->string_list, i)) < 0)
                PyErr_Clear();
        PyList_SetSlice(Q->string_list, n_strings, PY_SSIZE_T_MAX, NULL);
        for (Py_ssize_t i = PyList_GET_SIZE(Q->kept) - 1; i >= n_kept; i--) {
            PyObject *key = PyLong_FromVoidPtr(PyList_GET_ITEM(Q->kept, i));
            if (key == NULL || PyDict_DelItem(Q->objects, key) < 0) PyErr_Clear();
            Py_XDECREF(key);
        }
        PyList_SetSlice(Q->kept, n_kept, PY_SSIZE_T_MAX, NULL);
        if (schema_topic != NULL) {
            if ((schema_before != NULL ? PyDict_SetItem(Q->schemas, schema_topic, schema_before)
                                       : PyDict_DelItem(Q->schemas, schema_topic)) < 0)
                PyErr_Clear();
            Py_XDECREF(schema_before);
        }
        PyErr_Restore(et, ev, tb);
    }
    return NULL;
}

#define QUEUE_METHOD(fn, op)                                                                   \
    static PyObject *fn(CallQueue *Q, PyObject *const *args, Py_ssize_t nargs,                \
                        PyObject *kwnames)                                                     \
    {                                                                                          \
        return queue_call(Q, op, args, nargs, kwnames);                                        \
    }
QUEUE_METHOD(Q_state, OP_STATE)
QUEUE_METHOD(Q_command, OP_COMMAND)
QUEUE_METHOD(Q_touchdown, OP_TOUCHDOWN)
QUEUE_METHOD(Q_fix, OP_FIX)
QUEUE_METHOD(Q_pose, OP_POSE)
QUEUE_METHOD(Q_scene, OP_SCENE)
QUEUE_METHOD(Q_event, OP_EVENT)
QUEUE_METHOD(Q_message, OP_MESSAGE)
QUEUE_METHOD(Q_message_encoded, OP_MESSAGE_ENCODED)
QUEUE_METHOD(Q_message_row, OP_MESSAGE_ROW)

static PyObject *Q_take(CallQueue *Q, PyObject *unused)
{
    PyObject *out = PyBytes_FromStringAndSize(Q->buf, Q->len);
    if (out == NULL) return NULL;
    Q->len = 0;
    Q->calls = 0;
    return out;
}

static int CallQueue_init(CallQueue *Q, PyObject *args, PyObject *kwds)
{
    Py_ssize_t batch_calls;
    double next_send_s;
    PyObject *due, *intern_type, *dumps;
    if (!PyArg_ParseTuple(args, "ndOOO:CallQueue", &batch_calls, &next_send_s, &due,
                          &intern_type, &dumps))
        return -1;
    if (!PyCallable_Check(dumps) || (due != Py_None && !PyCallable_Check(due))) {
        PyErr_SetString(PyExc_TypeError, "CallQueue: due and dumps must be callable");
        return -1;
    }
    Q->batch_calls = batch_calls > 0 ? batch_calls : 1;
    Q->next_send_s = next_send_s;
    Py_XSETREF(Q->due, Py_NewRef(due));
    Py_XSETREF(Q->intern_type, Py_NewRef(intern_type));
    Py_XSETREF(Q->dumps, Py_NewRef(dumps));
    Py_XSETREF(Q->strings, PyDict_New());
    Py_XSETREF(Q->string_list, PyList_New(0));
    Py_XSETREF(Q->objects, PyDict_New());
    Py_XSETREF(Q->kept, PyList_New(0));
    Py_XSETREF(Q->schemas, PyDict_New());
    if (Q->strings == NULL || Q->string_list == NULL || Q->objects == NULL || Q->kept == NULL || Q->schemas == NULL)
        return -1;
    Q->len = 0;
    Q->calls = 0;
    return 0;
}

static void CallQueue_dealloc(CallQueue *Q)
{
    PyMem_Free(Q->buf);
    Py_XDECREF(Q->due);
    Py_XDECREF(Q->intern_type);
    Py_XDECREF(Q->dumps);
    Py_XDECREF(Q->strings);
    Py_XDECREF(Q->string_list);
    Py_XDECREF(Q->objects);
    Py_XDECREF(Q->kept);
    Py_XDECREF(Q->schemas);
    Py_TYPE(Q)->tp_free((PyObject *)Q);
}

static PyObject *Q_get_next(CallQueue *Q, void *closure)
{
    return PyFloat_FromDouble(Q->next_send_s);
}

static int Q_set_next(CallQueue *Q, PyObject *value, void *closure)
{
    if (value == NULL) {
        PyErr_SetString(PyExc_AttributeError, "next_send_s cannot be deleted");
        return -1;
    }
    const double x = PyFloat_AsDouble(value);
    if (x == -1.0 && PyErr_Occurred()) return -1;
    Q->next_send_s = x;
    return 0;
}

static PyObject *Q_get_due(CallQueue *Q, void *closure) { return Py_NewRef(Q->due); }

static int Q_set_due(CallQueue *Q, PyObject *value, void *closure)
{
    if (value == NULL || (value != Py_None && !PyCallable_Check(value))) {
        PyErr_SetString(PyExc_TypeError, "due must be a callable or None");
        return -1;
    }
    Py_XSETREF(Q->due, Py_NewRef(value));
    return 0;
}

static PyObject *Q_get_calls(CallQueue *Q, void *closure)
{
    return PyLong_FromSsize_t(Q->calls);
}

static PyObject *Q_get_bytes(CallQueue *Q, void *closure) { return PyLong_FromSsize_t(Q->len); }

#define QM(name, fn, doc)                                                                      \
    {name, (PyCFunction)(void (*)(void))fn, METH_FASTCALL | METH_KEYWORDS, doc}
static PyMethodDef CallQueue_methods[] = {
    QM("state", Q_state, "state(vehicle, t_s, values): queued"),
    QM("command", Q_command, "command(vehicle, t_s, values): queued"),
    QM("touchdown", Q_touchdown, "touchdown(vehicle, t_s, values): queued"),
    QM("fix", Q_fix, "fix(vehicle, t_s, lat_deg, lon_deg, alt_m): queued"),
    QM("pose", Q_pose, "pose(t_s, poses): queued"),
    QM("scene", Q_scene, "scene(t_s, runways): queued"),
    QM("event", Q_event, "event(t_s, level, text, vehicle=None): queued"),
    QM("message", Q_message, "message(topic, t_s, payload, schema_name, schema): queued"),
    QM("message_encoded", Q_message_encoded,
       "message_encoded(topic, t_s, data, schema_name, schema): queued"),
    QM("message_row", Q_message_row,
       "message_row(topic, t_s, encoder, values, schema_name, schema): queued"),
    {"take", (PyCFunction)Q_take, METH_NOARGS, "take() -> bytes: the queued calls, emptied"},
    {NULL, NULL, 0, NULL},
};

static PyGetSetDef CallQueue_getset[] = {
    {"next_send_s", (getter)Q_get_next, (setter)Q_set_next, "due() after a call at this t_s",
     NULL},
    {"due", (getter)Q_get_due, (setter)Q_set_due, "called with t_s when a batch is due", NULL},
    {"calls", (getter)Q_get_calls, NULL, "calls queued since the last take()", NULL},
    {"nbytes", (getter)Q_get_bytes, NULL, "bytes queued since the last take()", NULL},
    {NULL, NULL, NULL, NULL, NULL},
};

static PyTypeObject CallQueueType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "coordland.log._calls.CallQueue",
    .tp_doc = "The background run log's calls, serialised as they are made",
    .tp_basicsize = sizeof(CallQueue),
    .tp_itemsize = 0,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)CallQueue_init,
    .tp_dealloc = (destructor)CallQueue_dealloc,
    .tp_methods = CallQueue_methods,
    .tp_getset = CallQueue_getset,
};

/* ---------------------------------------------------------------------------------------- */
/* the replayer (writer process)                                                             */

typedef struct {
    PyObject_HEAD
    PyObject *methods; /* tuple, in opcode order */
    PyObject *loads;
    PyObject *strings; /* list, by id */
    PyObject *objects; /* list, by id */
    PyObject *schemas; /* topic -> the schema decoded for it */
} Replayer;

typedef struct {
    const char *p, *end;
} Reader;

static int corrupt(void)
{
    PyErr_SetString(PyExc_ValueError, "Replayer: a malformed batch of calls");
    return -1;
}

static inline int get_u32(Reader *r, uint32_t *out)
{
    if (r->end - r->p < 4) return corrupt();
    memcpy(out, r->p, 4);
    r->p += 4;
    return 0;
}

static PyObject *get_pickle(Replayer *R, Reader *r)
{
    uint32_t n;
    if (get_u32(r, &n) < 0) return NULL;
    if ((uint32_t)(r->end - r->p) < n) return corrupt(), NULL;
    PyObject *data = PyBytes_FromStringAndSize(r->p, n);
    r->p += n;
    if (data == NULL) return NULL;
    PyObject *v = PyObject_CallOneArg(R->loads, data);
    Py_DECREF(data);
    return v;
}

static PyObject *get_value(Replayer *R, Reader *r, int depth)
{
    if (r->p >= r->end || depth > MAX_DEPTH + 1) return corrupt(), NULL;
    const char tag = *r->p++;
    uint32_t n;
    switch (tag) {
    case 'f': {
        double x;
        if (r->end - r->p < 8) return corrupt(), NULL;
        memcpy(&x, r->p, 8);
        r->p += 8;
        return PyFloat_FromDouble(x);
    }
    case 'T':
        Py_RETURN_TRUE;
    case 'F':
        Py_RETURN_FALSE;
    case 'N':
        Py_RETURN_NONE;
    case 'i': {
        int64_t x;
        if (r->end - r->p < 8) return corrupt(), NULL;
        memcpy(&x, r->p, 8);
        r->p += 8;
        return PyLong_FromLongLong((long long)x);
    }
    case 's':
        if (get_u32(r, &n) < 0) return NULL;
        if (n >= (uint32_t)PyList_GET_SIZE(R->strings)) return corrupt(), NULL;
        return Py_NewRef(PyList_GET_ITEM(R->strings, n));
    case 'S': {
        if (get_u32(r, &n) < 0) return NULL;
        if ((uint32_t)(r->end - r->p) < n) return corrupt(), NULL;
        PyObject *s = PyUnicode_DecodeUTF8(r->p, n, "strict");
        r->p += n;
        if (s == NULL) return NULL;
        if (PyList_Append(R->strings, s) < 0) {
            Py_DECREF(s);
            return NULL;
        }
        return s;
    }
    case 't':
    case 'l': {
        if (get_u32(r, &n) < 0) return NULL;
        if ((uint32_t)(r->end - r->p) < n) return corrupt(), NULL; /* >= 1 byte an item */
        PyObject *seq = tag == 't' ? PyTuple_New(n) : PyList_New(n);
        if (seq == NULL) return NULL;
        for (uint32_t i = 0; i < n; i++) {
            PyObject *item = get_value(R, r, depth + 1);
            if (item == NULL) {
                Py_DECREF(seq);
                return NULL;
            }
            if (tag == 't')
                PyTuple_SET_ITEM(seq, i, item);
            else
                PyList_SET_ITEM(seq, i, item);
        }
        return seq;
    }
    case 'd': {
        if (get_u32(r, &n) < 0) return NULL;
        if ((uint32_t)(r->end - r->p) < n) return corrupt(), NULL;
        PyObject *d = PyDict_New();
        if (d == NULL) return NULL;
        for (uint32_t i = 0; i < n; i++) {
            PyObject *k = get_value(R, r, depth + 1);
            PyObject *v = k == NULL ? NULL : get_value(R, r, depth + 1);
            if (v == NULL || PyDict_SetItem(d, k, v) < 0) {
                Py_XDECREF(k);
                Py_XDECREF(v);
                Py_DECREF(d);
                return NULL;
            }
            Py_DECREF(k);
            Py_DECREF(v);
        }
        return d;
    }
    case 'y':
        if (get_u32(r, &n) < 0) return NULL;
        if ((uint32_t)(r->end - r->p) < n) return corrupt(), NULL;
        r->p += n;
        return PyBytes_FromStringAndSize(r->p - n, n);
    case 'o':
        if (get_u32(r, &n) < 0) return NULL;
        if (n >= (uint32_t)PyList_GET_SIZE(R->objects)) return corrupt(), NULL;
        return Py_NewRef(PyList_GET_ITEM(R->objects, n));
    case 'O': {
        if (get_u32(r, &n) < 0) return NULL;
        if (n != (uint32_t)PyList_GET_SIZE(R->objects)) return corrupt(), NULL;
        PyObject *v = get_pickle(R, r);
        if (v == NULL) return NULL;
        if (PyList_Append(R->objects, v) < 0) {
            Py_DECREF(v);
            return NULL;
        }
        return v;
    }
    case 'P':
        return get_pickle(R, r);
    }
    return corrupt(), NULL;
}

static PyObject *Replayer_replay(Replayer *R, PyObject *arg)
{
    Py_buffer view;
    if (PyObject_GetBuffer(arg, &view, PyBUF_SIMPLE) < 0) return NULL;
    Reader r = {(const char *)view.buf, (const char *)view.buf + view.len};
    PyObject *args[7];
    while (r.p < r.end) {
        const int op = (unsigned char)*r.p++;
        if (op >= N_OPS) {
            corrupt();
            goto fail;
        }
        const Op *o = &OPS[op];
        int got = 0;
        for (; got < o->nargs; got++) {
            PyObject *v;
            if (got == o->schema && r.p < r.end && *r.p == 'c') {
                r.p++;
                v = PyUnicode_CheckExact(args[0]) ? PyDict_GetItemWithError(R->schemas, args[0])
                                                  : NULL;
                if (v == NULL) {
                    if (!PyErr_Occurred()) corrupt();
                } else {
                    Py_INCREF(v);
                }
            } else {
                v = get_value(R, &r, 0);
                if (v != NULL && got == o->schema && PyUnicode_CheckExact(args[0]) &&
                    PyDict_SetItem(R->schemas, args[0], v) < 0)
                    Py_CLEAR(v);
            }
            if (v == NULL) break;
            args[got] = v;
        }
        PyObject *result = NULL;
        if (got == o->nargs)
            result = PyObject_Vectorcall(PyTuple_GET_ITEM(R->methods, op), args, got, NULL);
        for (int j = 0; j < got; j++) Py_DECREF(args[j]);
        if (result == NULL) goto fail;
        Py_DECREF(result);
    }
    PyBuffer_Release(&view);
    Py_RETURN_NONE;
fail:
    PyBuffer_Release(&view);
    return NULL;
}

static int Replayer_init(Replayer *R, PyObject *args, PyObject *kwds)
{
    PyObject *methods, *loads;
    if (!PyArg_ParseTuple(args, "O!O:Replayer", &PyTuple_Type, &methods, &loads)) return -1;
    if (PyTuple_GET_SIZE(methods) != N_OPS) {
        PyErr_Format(PyExc_TypeError, "Replayer: methods must be a tuple of %d callables",
                     N_OPS);
        return -1;
    }
    Py_XSETREF(R->methods, Py_NewRef(methods));
    Py_XSETREF(R->loads, Py_NewRef(loads));
    Py_XSETREF(R->strings, PyList_New(0));
    Py_XSETREF(R->objects, PyList_New(0));
    Py_XSETREF(R->schemas, PyDict_New());
    return R->strings == NULL || R->objects == NULL || R->schemas == NULL ? -1 : 0;
}

static void Replayer_dealloc(Replayer *R)
{
    Py_XDECREF(R->methods);
    Py_XDECREF(R->loads);
    Py_XDECREF(R->strings);
    Py_XDECREF(R->objects);
    Py_XDECREF(R->schemas);
    Py_TYPE(R)->tp_free((PyObject *)R);
}

static PyMethodDef Replayer_methods[] = {
    {"replay", (PyCFunction)Replayer_replay, METH_O,
     "replay(data): call methods[opcode](*args) for each call of a CallQueue batch"},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject ReplayerType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "coordland.log._calls.Replayer",
    .tp_doc = "A CallQueue's batches decoded and replayed on the writer's methods",
    .tp_basicsize = sizeof(Replayer),
    .tp_itemsize = 0,
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Replayer_init,
    .tp_dealloc = (destructor)Replayer_dealloc,
    .tp_methods = Replayer_methods,
};

static struct PyModuleDef calls_module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "_calls",
    .m_doc = "The background run log's call queue and its replay (coordland/log/_calls.c)",
    .m_size = -1,
};

PyMODINIT_FUNC PyInit__calls(void)
{
    if (PyType_Ready(&CallQueueType) < 0 || PyType_Ready(&ReplayerType) < 0) return NULL;
    PyObject *mod = PyModule_Create(&calls_module);
    if (mod == NULL) return NULL;
    PyObject *names = PyTuple_New(N_OPS);
    if (names == NULL) {
        Py_DECREF(mod);
        return NULL;
    }
    for (int i = 0; i < N_OPS; i++) {
        PyObject *s = PyUnicode_FromString(OPS[i].name);
        if (s == NULL) {
            Py_DECREF(names);
            Py_DECREF(mod);
            return NULL;
        }
        PyTuple_SET_ITEM(names, i, s);
    }
    if (PyModule_AddIntConstant(mod, "KERNEL_VERSION", KERNEL_VERSION) < 0 ||
        PyModule_AddObject(mod, "METHODS", names) < 0 ||
        PyModule_AddObjectRef(mod, "CallQueue", (PyObject *)&CallQueueType) < 0 ||
        PyModule_AddObjectRef(mod, "Replayer", (PyObject *)&ReplayerType) < 0) {
        Py_DECREF(mod);
        return NULL;
    }
    return mod;
}
