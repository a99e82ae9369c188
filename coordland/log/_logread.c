/* Compiled parts of the run-log reader (coordland/log/reader.py), for the metrics read of a
   tuning evaluation (issue 11). Three functions, each with the Python reference beside it in
   the reader that tests compare it with (tests/unit/test_log_kernel.py):

   crc32(data, value=0) -> int
       zlib.crc32's value, folded with PCLMULQDQ where the CPU has it (CRC32_FOLDED is 1 then;
       otherwise the reader calls zlib.crc32 itself).

   walk(data, offset, wanted_ids, channels, times, blobs) -> int
       The record walk over one decompressed chunk (reader._walk_py): from `offset`, every
       message record of a channel in `wanted_ids` has its log time appended to times[id] and
       its payload (bytes) to blobs[id]; messages of a known channel (in `channels`) not wanted
       are skipped. It stops at, and returns the offset of, the first record it leaves to the
       Python walk: any record that is not a message, a message shorter than its fixed header,
       one of a channel not defined yet, a record running past the end (damage), or len(data).

   parse_table(blobs, keys, kinds) -> (bytearray, [list of str, ...]) or None
       The JSON payloads of one table channel straight into float64 columns, for exactly the
       shape the writer emits: compact JSON, the keys in field order (keys[i] is the text before
       value i: b'{"t_s":', b',"h_agl_ft":', ...), then "}" and nothing else; kinds[i] is 'f'
       (a JSON number, or null -> NaN), 'b' (true or false -> 1.0 or 0.0) or 's' (a string
       without escapes). The bytearray holds the non-string fields column by column (column j
       at [j * n, (j + 1) * n), n = len(blobs)). None for anything else (whitespace, another
       key order, an escape, a number of more than 19 digits or out of range, a bool where a
       number is due, ...): the reader then decodes that channel with orjson as before.

   Numbers are parsed exactly (the nearest double, ties to even) by the Eisel-Lemire algorithm
   (D. Lemire, "Number parsing at a gigabyte per second", Softw. Pract. Exp. 51 (8), 2021,
   arXiv:2101.11408, sections 5-6) with its 128-bit table of powers of five (_pow5.h); the few
   cases it leaves (a subnormal result, an inexact product) go to CPython's own correctly
   rounded PyOS_string_to_double. No numpy C API. */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "_pow5.h"

#ifndef __SIZEOF_INT128__
#error "_logread needs a 128-bit integer type (gcc or clang on a 64-bit target); the reader's Python path runs without it"
#endif

#define KERNEL_VERSION 2
#define OP_MESSAGE 0x05
#define RECORD_HEAD 9     /* opcode u8, length u64 */
#define MESSAGE_FIXED 22  /* channel id u16, sequence u32, log time u64, publish time u64 */
#define MAX_SLOTS 64      /* wanted channels cached per walk() call */

static inline uint64_t rd_u64(const unsigned char *p)
{
    uint64_t v;
    memcpy(&v, p, 8);
    return v; /* MCAP is little-endian; so is every machine this builds on (checked below) */
}

static inline uint16_t rd_u16(const unsigned char *p)
{
    uint16_t v;
    memcpy(&v, p, 2);
    return v;
}

/* ---- crc32 --------------------------------------------------------------------------------- */

/* zlib's CRC-32 (the IEEE polynomial, reflected: 0xEDB88320), which MCAP's CRCs are. Blocks of
   64 bytes are folded with carry-less multiplication (PCLMULQDQ) where the CPU has it, after
   V. Gopal, E. Ozturk et al., "Fast CRC computation for generic polynomials using PCLMULQDQ
   instruction", Intel, 2009 (the bit-reflected constants at its end); the rest byte by byte
   from a table. About 5x zlib 1.2.13's crc32_z here, the same value (tested against zlib). */

static uint32_t crc_table[256];

static void crc_table_init(void)
{
    for (uint32_t n = 0; n < 256; n++) {
        uint32_t c = n;
        for (int k = 0; k < 8; k++) c = c & 1 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        crc_table[n] = c;
    }
}

static uint32_t crc_bytes(uint32_t crc, const unsigned char *p, size_t n)
{
    while (n--) crc = crc_table[(crc ^ *p++) & 0xFF] ^ (crc >> 8);
    return crc;
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define HAVE_CLMUL_CODE 1

/* The folded CRC of len bytes (len >= 64, a multiple of 16), crc given and returned inverted
   as in the paper (the caller inverts). */
__attribute__((target("pclmul,sse4.1"))) static uint32_t crc_clmul(uint32_t crc,
                                                                    const unsigned char *buf,
                                                                    size_t len)
{
    const __m128i k1k2 = _mm_set_epi64x(0x01c6e41596, 0x0154442bd4);
    const __m128i k3k4 = _mm_set_epi64x(0x00ccaa009e, 0x01751997d0);
    const __m128i k5k0 = _mm_set_epi64x(0, 0x0163cd6124);
    const __m128i poly = _mm_set_epi64x(0x01f7011641, 0x01db710641);
    __m128i x1 = _mm_loadu_si128((const __m128i *)(buf + 0x00));
    __m128i x2 = _mm_loadu_si128((const __m128i *)(buf + 0x10));
    __m128i x3 = _mm_loadu_si128((const __m128i *)(buf + 0x20));
    __m128i x4 = _mm_loadu_si128((const __m128i *)(buf + 0x30));
    __m128i x5;
    x1 = _mm_xor_si128(x1, _mm_cvtsi32_si128((int)crc));
    buf += 64;
    len -= 64;
    for (; len >= 64; buf += 64, len -= 64) { /* four lanes of 128 bits, folded by 512 */
        __m128i x5 = _mm_clmulepi64_si128(x1, k1k2, 0x00);
        __m128i x6 = _mm_clmulepi64_si128(x2, k1k2, 0x00);
        __m128i x7 = _mm_clmulepi64_si128(x3, k1k2, 0x00);
        __m128i x8 = _mm_clmulepi64_si128(x4, k1k2, 0x00);
        x1 = _mm_clmulepi64_si128(x1, k1k2, 0x11);
        x2 = _mm_clmulepi64_si128(x2, k1k2, 0x11);
        x3 = _mm_clmulepi64_si128(x3, k1k2, 0x11);
        x4 = _mm_clmulepi64_si128(x4, k1k2, 0x11);
        x1 = _mm_xor_si128(_mm_xor_si128(x1, x5), _mm_loadu_si128((const __m128i *)(buf + 0x00)));
        x2 = _mm_xor_si128(_mm_xor_si128(x2, x6), _mm_loadu_si128((const __m128i *)(buf + 0x10)));
        x3 = _mm_xor_si128(_mm_xor_si128(x3, x7), _mm_loadu_si128((const __m128i *)(buf + 0x20)));
        x4 = _mm_xor_si128(_mm_xor_si128(x4, x8), _mm_loadu_si128((const __m128i *)(buf + 0x30)));
    }
    /* the four lanes into one, by 128 */
    x5 = _mm_clmulepi64_si128(x1, k3k4, 0x00);
    x1 = _mm_xor_si128(_mm_xor_si128(_mm_clmulepi64_si128(x1, k3k4, 0x11), x2), x5);
    x5 = _mm_clmulepi64_si128(x1, k3k4, 0x00);
    x1 = _mm_xor_si128(_mm_xor_si128(_mm_clmulepi64_si128(x1, k3k4, 0x11), x3), x5);
    x5 = _mm_clmulepi64_si128(x1, k3k4, 0x00);
    x1 = _mm_xor_si128(_mm_xor_si128(_mm_clmulepi64_si128(x1, k3k4, 0x11), x4), x5);
    for (; len >= 16; buf += 16, len -= 16) {
        x5 = _mm_clmulepi64_si128(x1, k3k4, 0x00);
        x1 = _mm_clmulepi64_si128(x1, k3k4, 0x11);
        x1 = _mm_xor_si128(_mm_xor_si128(x1, _mm_loadu_si128((const __m128i *)buf)), x5);
    }
    /* 128 bits to 64, then Barrett reduction to 32 */
    const __m128i low32 = _mm_setr_epi32(~0, 0, ~0, 0);
    x2 = _mm_clmulepi64_si128(x1, k3k4, 0x10);
    x1 = _mm_xor_si128(_mm_srli_si128(x1, 8), x2);
    x2 = _mm_srli_si128(x1, 4);
    x1 = _mm_xor_si128(_mm_clmulepi64_si128(_mm_and_si128(x1, low32), k5k0, 0x00), x2);
    x2 = _mm_clmulepi64_si128(_mm_and_si128(x1, low32), poly, 0x10);
    x2 = _mm_clmulepi64_si128(_mm_and_si128(x2, low32), poly, 0x00);
    x1 = _mm_xor_si128(x1, x2);
    return (uint32_t)_mm_extract_epi32(x1, 1);
}
#else
#define HAVE_CLMUL_CODE 0
#endif

static int use_clmul = 0; /* set at import: the code is here and the CPU has the instructions */

static PyObject *crc32(PyObject *self, PyObject *args)
{
    Py_buffer buf;
    unsigned int value = 0;
    if (!PyArg_ParseTuple(args, "y*|I", &buf, &value)) return NULL;
    const unsigned char *p = buf.buf;
    size_t n = (size_t)buf.len;
    uint32_t crc = ~(uint32_t)value;
    Py_BEGIN_ALLOW_THREADS
#if HAVE_CLMUL_CODE
    if (use_clmul && n >= 64) {
        const size_t folded = n & ~(size_t)15;
        crc = crc_clmul(crc, p, folded);
        p += folded;
        n -= folded;
    }
#endif
    crc = crc_bytes(crc, p, n);
    Py_END_ALLOW_THREADS
    PyBuffer_Release(&buf);
    return PyLong_FromUnsignedLong(~crc);
}

/* ---- walk ---------------------------------------------------------------------------------- */

enum { K_UNSEEN = 0, K_SKIP = 1, K_STOP = 2, K_SLOT = 3 /* + slot index */ };

static PyObject *walk(PyObject *self, PyObject *args)
{
    Py_buffer buf;
    Py_ssize_t offset;
    PyObject *wanted, *channels, *times, *blobs;
    if (!PyArg_ParseTuple(args, "y*nO!O!O!O!", &buf, &offset, &PySet_Type, &wanted, &PyDict_Type,
                          &channels, &PyDict_Type, &times, &PyDict_Type, &blobs))
        return NULL;
    const unsigned char *data = buf.buf;
    const Py_ssize_t end = buf.len;
    PyObject *result = NULL;
    unsigned char *kind = PyMem_Calloc(65536, 1);
    PyObject *slot_times[MAX_SLOTS], *slot_blobs[MAX_SLOTS];
    int n_slots = 0;
    if (kind == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    while (offset < end) {
        if (end - offset < RECORD_HEAD) break;
        const unsigned char *rec = data + offset;
        const uint64_t length = rd_u64(rec + 1);
        if (length > (uint64_t)(end - offset - RECORD_HEAD)) break; /* the Python walk says why */
        if (rec[0] != OP_MESSAGE || length < MESSAGE_FIXED) break;
        const uint16_t id = rd_u16(rec + RECORD_HEAD);
        int k = kind[id];
        if (k == K_UNSEEN) {
            PyObject *key = PyLong_FromLong(id);
            if (key == NULL) goto done;
            int in_wanted = PySet_Contains(wanted, key);
            int in_channels = in_wanted == 1 ? 1 : PyDict_Contains(channels, key);
            if (in_wanted < 0 || in_channels < 0) {
                Py_DECREF(key);
                goto done;
            }
            k = K_SKIP;
            if (in_wanted == 1) {
                PyObject *tl = PyDict_GetItemWithError(times, key);
                PyObject *bl = tl == NULL ? NULL : PyDict_GetItemWithError(blobs, key);
                if (PyErr_Occurred()) {
                    Py_DECREF(key);
                    goto done;
                }
                if (tl == NULL || bl == NULL || !PyList_CheckExact(tl) || !PyList_CheckExact(bl) ||
                    n_slots == MAX_SLOTS) {
                    k = K_STOP;
                } else {
                    slot_times[n_slots] = tl; /* borrowed: the dicts keep them */
                    slot_blobs[n_slots] = bl;
                    k = K_SLOT + n_slots++;
                }
            } else if (in_channels == 0) {
                k = K_STOP; /* defined in a damaged chunk, perhaps: the Python walk keeps it */
            }
            Py_DECREF(key);
            kind[id] = (unsigned char)k;
        }
        if (k == K_STOP) break;
        if (k >= K_SLOT) {
            const unsigned char *body = rec + RECORD_HEAD;
            PyObject *t = PyLong_FromUnsignedLongLong(rd_u64(body + 6));
            if (t == NULL) goto done;
            int bad = PyList_Append(slot_times[k - K_SLOT], t);
            Py_DECREF(t);
            if (bad) goto done;
            PyObject *b = PyBytes_FromStringAndSize((const char *)body + MESSAGE_FIXED,
                                                    (Py_ssize_t)length - MESSAGE_FIXED);
            if (b == NULL) goto done;
            bad = PyList_Append(slot_blobs[k - K_SLOT], b);
            Py_DECREF(b);
            if (bad) goto done;
        }
        offset += RECORD_HEAD + (Py_ssize_t)length;
    }
    result = PyLong_FromSsize_t(offset < end ? offset : end);
done:
    PyMem_Free(kind);
    PyBuffer_Release(&buf);
    return result;
}

/* ---- numbers ------------------------------------------------------------------------------- */

/* w * 10^q exactly rounded (w != 0, POW5_Q_MIN <= q <= POW5_Q_MAX); 0 where this algorithm
   leaves the case to the slow path (a subnormal or infinite result, an inexact product). */
static int eisel_lemire(uint64_t w, int q, int negative, double *out)
{
    const int lz = __builtin_clzll(w);
    w <<= lz;
    const uint64_t *p5 = POW5[q - POW5_Q_MIN];
    unsigned __int128 first = (unsigned __int128)w * p5[0];
    uint64_t hi = (uint64_t)(first >> 64), lo = (uint64_t)first;
    if ((hi & 0x1FF) == 0x1FF) { /* 64 - (52 + 3) bits below the mantissa all ones: refine */
        const uint64_t second_hi = (uint64_t)(((unsigned __int128)w * p5[1]) >> 64);
        lo += second_hi;
        if (second_hi > lo) hi++;
    }
    if (lo == UINT64_MAX) return 0;
    const int upperbit = (int)(hi >> 63);
    const int shift = upperbit + 64 - 52 - 3;
    uint64_t mantissa = hi >> shift;
    /* floor(q * log2(10)) + 63 as (q * 217706) >> 16, exact over the table's range */
    int power2 = (int)(((int64_t)q * (152170 + 65536)) >> 16) + 63 + upperbit - lz + 1023;
    if (power2 <= 0) return 0;
    if (lo <= 1 && q >= -4 && q <= 23 && (mantissa & 3) == 1 && (mantissa << shift) == hi)
        mantissa &= ~(uint64_t)1; /* exactly halfway: round to even, i.e. down here */
    mantissa += mantissa & 1;
    mantissa >>= 1;
    if (mantissa >= ((uint64_t)2 << 52)) {
        mantissa = (uint64_t)1 << 52;
        power2++;
    }
    mantissa &= ~((uint64_t)1 << 52);
    if (power2 >= 0x7FF) return 0;
    const uint64_t bits = mantissa | ((uint64_t)power2 << 52) | ((uint64_t)negative << 63);
    memcpy(out, &bits, 8);
    return 1;
}

#define IS_DIGIT(c) ((unsigned char)((c) - '0') < 10)

/* Eight ASCII digits at once (SWAR, as in Lemire's paper, section 5): are the 8 bytes of v all
   '0'..'9', and their value. */
static inline int eight_digits(uint64_t v)
{
    return ((v & 0xF0F0F0F0F0F0F0F0u) | (((v + 0x0606060606060606u) & 0xF0F0F0F0F0F0F0F0u) >> 4)) ==
           0x3333333333333333u;
}

static inline uint64_t eight_digits_value(uint64_t v)
{
    v -= 0x3030303030303030u;
    v = v * 10 + (v >> 8); /* pairs of digits in every other byte */
    return (((v & 0x000000FF000000FFu) * (100 + (1000000ull << 32))) +
            (((v >> 16) & 0x000000FF000000FFu) * (1 + (10000ull << 32)))) >>
           32;
}

/* One JSON number at *pp (strict RFC 8259 grammar); 1 and *pp past it, or 0: not taken here. */
static int parse_number(const char **pp, const char *end, double *out)
{
    const char *p = *pp, *start = p;
    int negative = 0, digits = 0;
    uint64_t w = 0;
    int64_t q = 0;
    if (p < end && *p == '-') {
        negative = 1;
        p++;
    }
    if (p >= end) return 0;
    if (*p == '0') {
        p++;
    } else if (IS_DIGIT(*p)) {
        for (; p < end && IS_DIGIT(*p); p++) {
            if (digits == 19) return 0;
            w = 10 * w + (uint64_t)(*p - '0');
            digits++;
        }
    } else {
        return 0;
    }
    if (p < end && *p == '.') {
        p++;
        if (p >= end || !IS_DIGIT(*p)) return 0;
        while (p < end && IS_DIGIT(*p)) {
            uint64_t eight;
            if (w != 0 && digits <= 11 && end - p >= 8 && (memcpy(&eight, p, 8), eight_digits(eight))) {
                w = 100000000 * w + eight_digits_value(eight);
                digits += 8;
                q -= 8;
                p += 8;
                continue;
            }
            q--;
            if (w == 0 && *p == '0') { /* leading zero of the fraction: not a digit of w */
                p++;
                continue;
            }
            if (digits == 19) return 0;
            w = 10 * w + (uint64_t)(*p++ - '0');
            digits++;
        }
    }
    if (p < end && (*p == 'e' || *p == 'E')) {
        p++;
        int exp_negative = 0;
        int64_t e = 0;
        if (p < end && (*p == '+' || *p == '-')) exp_negative = *p++ == '-';
        if (p >= end || !IS_DIGIT(*p)) return 0;
        for (; p < end && IS_DIGIT(*p); p++)
            if (e < 100000) e = 10 * e + (*p - '0');
        q += exp_negative ? -e : e;
    }
    if (w == 0) {
        *out = negative ? -0.0 : 0.0;
    } else if (q < POW5_Q_MIN || q > POW5_Q_MAX || !eisel_lemire(w, (int)q, negative, out)) {
        char text[64]; /* the rare rest: CPython's correctly rounded conversion */
        const Py_ssize_t n = p - start;
        if (n >= (Py_ssize_t)sizeof text) return 0;
        memcpy(text, start, (size_t)n);
        text[n] = '\0';
        char *stop;
        double v = PyOS_string_to_double(text, &stop, NULL);
        if (v == -1.0 && PyErr_Occurred()) {
            PyErr_Clear();
            return 0;
        }
        if (stop != text + n || isinf(v)) return 0; /* orjson refuses an infinite number */
        *out = v;
    }
    *pp = p;
    return 1;
}

/* ---- parse_table --------------------------------------------------------------------------- */

static inline int starts(const char *p, const char *end, const char *text, Py_ssize_t n)
{
    if (end - p < n) return 0;
    for (; n >= 8; n -= 8, p += 8, text += 8) { /* keys are short: no call to memcmp */
        uint64_t a, b;
        memcpy(&a, p, 8);
        memcpy(&b, text, 8);
        if (a != b) return 0;
    }
    for (; n > 0; n--)
        if (*p++ != *text++) return 0;
    return 1;
}

/* One message into row i; 1, 0 (not the writer's shape), or -1 (a Python error). */
static int parse_row(const char *p, const char *end, Py_ssize_t i, Py_ssize_t n_rows,
                     Py_ssize_t n_fields, const char *const *key, const Py_ssize_t *key_len,
                     const char *kinds, double *columns, PyObject *const *str_lists)
{
    Py_ssize_t num = 0, str = 0;
    for (Py_ssize_t f = 0; f < n_fields; f++) {
        if (!starts(p, end, key[f], key_len[f])) return 0;
        p += key_len[f];
        double v;
        switch (kinds[f]) {
        case 'f':
            if (starts(p, end, "null", 4)) {
                v = NAN;
                p += 4;
            } else if (!parse_number(&p, end, &v)) {
                return 0;
            }
            columns[num++ * n_rows + i] = v;
            break;
        case 'b':
            if (starts(p, end, "true", 4)) {
                v = 1.0;
                p += 4;
            } else if (starts(p, end, "false", 5)) {
                v = 0.0;
                p += 5;
            } else {
                return 0;
            }
            columns[num++ * n_rows + i] = v;
            break;
        case 's': {
            if (p >= end || *p != '"') return 0;
            const char *s = ++p;
            while (p < end && *p != '"') {
                if (*p == '\\' || (unsigned char)*p < 0x20) return 0;
                p++;
            }
            if (p >= end) return 0;
            PyObject *u = PyUnicode_DecodeUTF8(s, p - s, NULL);
            if (u == NULL) {
                PyErr_Clear(); /* invalid UTF-8: orjson says so */
                return 0;
            }
            PyList_SET_ITEM(str_lists[str++], i, u);
            p++;
            break;
        }
        default:
            return 0;
        }
    }
    return p + 1 == end && *p == '}';
}

static PyObject *parse_table(PyObject *self, PyObject *args)
{
    PyObject *blobs, *keys;
    const char *kinds;
    Py_ssize_t n_kinds;
    if (!PyArg_ParseTuple(args, "O!O!s#", &PyList_Type, &blobs, &PyTuple_Type, &keys, &kinds,
                          &n_kinds))
        return NULL;
    const Py_ssize_t n_fields = PyTuple_GET_SIZE(keys), n_rows = PyList_GET_SIZE(blobs);
    if (n_kinds != n_fields) {
        PyErr_SetString(PyExc_ValueError, "one kind per key");
        return NULL;
    }
    Py_ssize_t n_num = 0, n_str = 0;
    for (Py_ssize_t f = 0; f < n_fields; f++) {
        if (!PyBytes_Check(PyTuple_GET_ITEM(keys, f)) || !strchr("fbs", kinds[f]) || !kinds[f]) {
            PyErr_SetString(PyExc_ValueError, "keys are bytes, kinds are 'f', 'b' or 's'");
            return NULL;
        }
        if (kinds[f] == 's') n_str++;
        else n_num++;
    }
    PyObject *result = NULL, *columns = NULL, *str_lists = NULL;
    const char **key = PyMem_Malloc(sizeof(char *) * (size_t)(n_fields + 1));
    Py_ssize_t *key_len = PyMem_Malloc(sizeof(Py_ssize_t) * (size_t)(n_fields + 1));
    if (key == NULL || key_len == NULL) {
        PyErr_NoMemory();
        goto done;
    }
    for (Py_ssize_t f = 0; f < n_fields; f++) {
        key[f] = PyBytes_AS_STRING(PyTuple_GET_ITEM(keys, f));
        key_len[f] = PyBytes_GET_SIZE(PyTuple_GET_ITEM(keys, f));
    }
    if (n_rows > PY_SSIZE_T_MAX / 8 / (n_num ? n_num : 1)) {
        PyErr_NoMemory();
        goto done;
    }
    columns = PyByteArray_FromStringAndSize(NULL, n_rows * n_num * 8);
    str_lists = PyList_New(n_str);
    if (columns == NULL || str_lists == NULL) goto done;
    for (Py_ssize_t s = 0; s < n_str; s++) {
        PyObject *list = PyList_New(n_rows); /* NULL items until filled: never handed out so */
        if (list == NULL) goto done;
        PyList_SET_ITEM(str_lists, s, list);
    }
    double *out = (double *)(void *)PyByteArray_AS_STRING(columns);
    PyObject *const *lists = ((PyListObject *)str_lists)->ob_item;
    for (Py_ssize_t i = 0; i < n_rows; i++) {
        PyObject *b = PyList_GET_ITEM(blobs, i);
        if (!PyBytes_Check(b)) {
            result = Py_None;
            goto done;
        }
        const char *p = PyBytes_AS_STRING(b);
        int ok = parse_row(p, p + PyBytes_GET_SIZE(b), i, n_rows, n_fields, key, key_len, kinds,
                           out, lists);
        if (ok < 0) goto done;
        if (ok == 0) {
            result = Py_None;
            goto done;
        }
    }
    result = PyTuple_Pack(2, columns, str_lists);
done:
    if (result == Py_None) Py_INCREF(result);
    Py_XDECREF(columns);
    Py_XDECREF(str_lists); /* a list with NULL items is freed safely (Py_XDECREF of each) */
    PyMem_Free(key);
    PyMem_Free(key_len);
    return result;
}

static PyMethodDef module_methods[] = {
    {"crc32", crc32, METH_VARARGS, "crc32(data, value=0): zlib.crc32's value"},
    {"walk", walk, METH_VARARGS, "the message records of one decompressed chunk"},
    {"parse_table", parse_table, METH_VARARGS, "JSON payloads of one table channel to columns"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef logread_module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "_logread",
    .m_doc = "Compiled record walk and table parser of the run-log reader (coordland/log/_logread.c)",
    .m_size = -1,
    .m_methods = module_methods,
};

PyMODINIT_FUNC PyInit__logread(void)
{
#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
    PyErr_SetString(PyExc_ImportError, "_logread reads MCAP fields in place: little-endian only");
    return NULL;
#endif
    crc_table_init();
#if HAVE_CLMUL_CODE
    __builtin_cpu_init();
    use_clmul = __builtin_cpu_supports("pclmul") && __builtin_cpu_supports("sse4.1");
#endif
    PyObject *mod = PyModule_Create(&logread_module);
    if (mod == NULL) return NULL;
    if (PyModule_AddIntConstant(mod, "KERNEL_VERSION", KERNEL_VERSION) < 0 ||
        PyModule_AddIntConstant(mod, "CRC32_FOLDED", use_clmul) < 0) {
        Py_DECREF(mod);
        return NULL;
    }
    return mod;
}
