/* The decoder's one per-sample loop, fused: read one channel of an interleaved float32 block,
 * filter it with the inverse coupling's FIR part and run the n running sums (DESIGN.md section 1;
 * accmocap/decode/dc_restore.py has the maths and the numpy fallback). One pass in double
 * precision instead of a strided copy, a conversion and a general recursive filter.
 *
 * inverse_coupling(block, channel, channels, out, taps, state, order)
 *   block:    C-contiguous float32 buffer of frames x channels
 *   out:      writable float64 buffer of frames
 *   taps:     float64 FIR taps (1 to 3), already scaled by the channel's polarity
 *   state:    writable float64 buffer: [last inputs (ntaps - 1)..., running sums (order)...]
 *   order:    0, 1 or 2 running sums
 *
 * demux_block(block, channel, channels, out, taps, state, order, sync_channel, sync_sign, sync_out)
 *   the same, and in the same pass the sync channel times sync_sign (+1 or -1: exact) into the
 *   float32 buffer sync_out; returns the largest |sample| of the block (the clipping check).
 *   One kernel call instead of numpy's passes over the block (issue 9 item 8).
 *
 * demux_block_i16(...)
 *   the same for an int16 block (a 16-bit PCM file as stored): each sample is first made the
 *   float32 libsndfile reads, sample * 2^-15 (exact), so every output is demux_block's to the bit
 *   on the float32 read of the same file; reading the shorts skips libsndfile's conversion pass.
 *
 * coarse_hits(sync, span, level, out) -> count
 *   sync.find_edges' coarse scan: the k with |sync[2 span + 2k] - sync[2k]| > level, in float32
 *   as numpy compares a float32 array with a Python float, written to the int64 buffer out
 *   (room for every k); one pass instead of five.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

static PyObject *inverse_coupling(PyObject *self, PyObject *args) {
    Py_buffer block, out, taps, state;
    int channel, channels, order;
    if (!PyArg_ParseTuple(args, "y*iiw*y*w*i", &block, &channel, &channels, &out, &taps, &state,
                          &order))
        return NULL;
    PyObject *result = NULL;
    Py_ssize_t ntaps = taps.len / (Py_ssize_t)sizeof(double);
    Py_ssize_t frames = out.len / (Py_ssize_t)sizeof(double);
    if (channels < 1 || channel < 0 || channel >= channels || ntaps < 1 || ntaps > 3 ||
        order < 0 || order > 2 || block.len < frames * channels * (Py_ssize_t)sizeof(float) ||
        state.len < (ntaps - 1 + order) * (Py_ssize_t)sizeof(double)) {
        PyErr_SetString(PyExc_ValueError, "inverse_coupling: inconsistent buffer sizes");
        goto done;
    }
    {
        const float *y = (const float *)block.buf;
        double *x = (double *)out.buf;
        const double *b = (const double *)taps.buf;
        double *st = (double *)state.buf;
        double b0 = b[0], b1 = ntaps > 1 ? b[1] : 0.0, b2 = ntaps > 2 ? b[2] : 0.0;
        double h1 = ntaps > 1 ? st[0] : 0.0, h2 = ntaps > 2 ? st[1] : 0.0;
        double *sums = st + (ntaps - 1);
        double s1 = order > 0 ? sums[0] : 0.0, s2 = order > 1 ? sums[1] : 0.0;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t i = 0; i < frames; i++) {
            double v = (double)y[i * channels + channel];
            double w = b0 * v + b1 * h1 + b2 * h2;
            h2 = h1;
            h1 = v;
            if (order == 0) {
                x[i] = w;
            } else {
                s1 += w;
                if (order == 1) {
                    x[i] = s1;
                } else {
                    s2 += s1;
                    x[i] = s2;
                }
            }
        }
        Py_END_ALLOW_THREADS
        if (ntaps > 1) st[0] = h1;
        if (ntaps > 2) st[1] = h2;
        if (order > 0) sums[0] = s1;
        if (order > 1) sums[1] = s2;
    }
    result = Py_None;
    Py_INCREF(result);
done:
    PyBuffer_Release(&block);
    PyBuffer_Release(&out);
    PyBuffer_Release(&taps);
    PyBuffer_Release(&state);
    return result;
}

/* The demux loop over one sample type: T the block's samples, TO_FLOAT(v) a sample as the
 * float32 libsndfile would have read (for int16: v * 2^-15, exact, as libsndfile's own
 * conversion), ABS_KEY(v) a key in the order of |sample| whose largest is the peak. */
#define DEMUX_LOOP(T, TO_FLOAT, ABS_KEY, KEY_T)                                                \
    {                                                                                          \
        const T *y = (const T *)block.buf;                                                     \
        double *x = (double *)out.buf;                                                         \
        float *sy = (float *)sync_out.buf;                                                     \
        const double *b = (const double *)taps.buf;                                            \
        double *st = (double *)state.buf;                                                      \
        double b0 = b[0], b1 = ntaps > 1 ? b[1] : 0.0, b2 = ntaps > 2 ? b[2] : 0.0;            \
        double h1 = ntaps > 1 ? st[0] : 0.0, h2 = ntaps > 2 ? st[1] : 0.0;                     \
        double *sums = st + (ntaps - 1);                                                       \
        double s1 = order > 0 ? sums[0] : 0.0, s2 = order > 1 ? sums[1] : 0.0;                 \
        const float sign = sync_sign < 0 ? -1.0f : 1.0f;                                       \
        KEY_T peak = 0;                                                                        \
        Py_BEGIN_ALLOW_THREADS                                                                 \
        Py_ssize_t values = frames * channels;                                                 \
        for (Py_ssize_t i = 0; i < values; i++) { /* a loop of its own: it vectorises */       \
            KEY_T a = ABS_KEY(y[i]);                                                           \
            peak = a > peak ? a : peak;                                                        \
        }                                                                                      \
        for (Py_ssize_t i = 0; i < frames; i++) {                                              \
            const T *frame = y + i * channels;                                                 \
            sy[i] = sign * TO_FLOAT(frame[sync_channel]);                                      \
            double v = (double)TO_FLOAT(frame[channel]);                                       \
            double w = b0 * v + b1 * h1 + b2 * h2;                                             \
            h2 = h1;                                                                           \
            h1 = v;                                                                            \
            if (order == 0) {                                                                  \
                x[i] = w;                                                                      \
            } else {                                                                           \
                s1 += w;                                                                       \
                if (order == 1) {                                                              \
                    x[i] = s1;                                                                 \
                } else {                                                                       \
                    s2 += s1;                                                                  \
                    x[i] = s2;                                                                 \
                }                                                                              \
            }                                                                                  \
        }                                                                                      \
        Py_END_ALLOW_THREADS                                                                   \
        if (ntaps > 1) st[0] = h1;                                                             \
        if (ntaps > 2) st[1] = h2;                                                             \
        if (order > 0) sums[0] = s1;                                                           \
        if (order > 1) sums[1] = s2;                                                           \
        peak_value = PEAK_TO_FLOAT(peak);                                                      \
    }

static inline uint32_t f32_abs_bits(float v) {
    uint32_t u;
    memcpy(&u, &v, sizeof u);
    return u & 0x7fffffffu;  // for floats >= 0 the same order as the value (NaN above all)
}
static inline float f32_from_bits(uint32_t u) {
    float v;
    memcpy(&v, &u, sizeof v);
    return v;
}
#define F32_SAME(v) (v)
#define I16_TO_F32(v) ((float)(v) * (1.0f / 32768.0f))
#define I16_ABS(v) ((int32_t)(v) < 0 ? -(int32_t)(v) : (int32_t)(v))

static PyObject *demux(PyObject *args, int sample_bytes) {
    Py_buffer block, out, taps, state, sync_out;
    int channel, channels, order, sync_channel;
    double sync_sign;
    if (!PyArg_ParseTuple(args, "y*iiw*y*w*iidw*", &block, &channel, &channels, &out, &taps,
                          &state, &order, &sync_channel, &sync_sign, &sync_out))
        return NULL;
    PyObject *result = NULL;
    Py_ssize_t ntaps = taps.len / (Py_ssize_t)sizeof(double);
    Py_ssize_t frames = out.len / (Py_ssize_t)sizeof(double);
    if (channels < 1 || channel < 0 || channel >= channels || sync_channel < 0 ||
        sync_channel >= channels || ntaps < 1 || ntaps > 3 || order < 0 || order > 2 ||
        block.len < frames * channels * (Py_ssize_t)sample_bytes ||
        sync_out.len < frames * (Py_ssize_t)sizeof(float) ||
        state.len < (ntaps - 1 + order) * (Py_ssize_t)sizeof(double)) {
        PyErr_SetString(PyExc_ValueError, "demux_block: inconsistent buffer sizes");
        goto done;
    }
    float peak_value;
    if (sample_bytes == 4) {
#define PEAK_TO_FLOAT(p) f32_from_bits(p)
        DEMUX_LOOP(float, F32_SAME, f32_abs_bits, uint32_t)
#undef PEAK_TO_FLOAT
    } else {
#define PEAK_TO_FLOAT(p) I16_TO_F32(p)
        DEMUX_LOOP(int16_t, I16_TO_F32, I16_ABS, int32_t)
#undef PEAK_TO_FLOAT
    }
    result = PyFloat_FromDouble((double)peak_value);
done:
    PyBuffer_Release(&block);
    PyBuffer_Release(&out);
    PyBuffer_Release(&taps);
    PyBuffer_Release(&state);
    PyBuffer_Release(&sync_out);
    return result;
}

static PyObject *demux_block(PyObject *self, PyObject *args) { return demux(args, 4); }

static PyObject *demux_block_i16(PyObject *self, PyObject *args) { return demux(args, 2); }

static PyObject *coarse_hits(PyObject *self, PyObject *args) {
    Py_buffer sync, out;
    Py_ssize_t span;
    double level;
    if (!PyArg_ParseTuple(args, "y*ndw*", &sync, &span, &level, &out)) return NULL;
    PyObject *result = NULL;
    Py_ssize_t n = sync.len / (Py_ssize_t)sizeof(float);
    Py_ssize_t m = n > 2 * span ? (n - 2 * span + 1) / 2 : 0;
    if (span < 0 || out.len < m * (Py_ssize_t)sizeof(int64_t)) {
        PyErr_SetString(PyExc_ValueError, "coarse_hits: inconsistent buffer sizes");
        goto done;
    }
    {
        const float *y = (const float *)sync.buf;
        int64_t *hits = (int64_t *)out.buf;
        const float lvl = (float)level;
        Py_ssize_t count = 0;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t k = 0; k < m; k++) {
            float d = y[2 * span + 2 * k] - y[2 * k];
            hits[count] = k;
            count += (d < 0 ? -d : d) > lvl;
        }
        Py_END_ALLOW_THREADS
        result = PyLong_FromSsize_t(count);
    }
done:
    PyBuffer_Release(&sync);
    PyBuffer_Release(&out);
    return result;
}


/* One number as Python's "%.6f" writes it, at p; returns the end. |x| * 10^6 rounded to an
 * integer, printed with a point before its last six digits: the product is one rounding away
 * from the exact one, so a number whose product lies within that of a half (and anything
 * non-finite or huge) is printed by snprintf, which rounds the exact binary value as Python
 * does (glibc's %f is exact); NaN is "nan" whatever its sign, as in Python. The same test as
 * result.format_rows (numpy), so the two give the same bytes. */
static char *put_f6(char *p, double x) {
    double ax = fabs(x);
    double y = ax * 1e6;
    double half = fabs(y - floor(y) - 0.5);
    if (!(ax < 1e9) || half <= y * 1e-15) {
        if (x != x) {
            memcpy(p, "nan", 3);
            return p + 3;
        }
        return p + snprintf(p, 400, "%.6f", x);  // |x| < 2^1024: at most 309 + 8 characters
    }
    int64_t r = (int64_t)rint(y);
    int64_t whole = r / 1000000, frac = r % 1000000;
    if (signbit(x)) *p++ = '-';
    char digits[20];
    int n = 0;
    do {
        digits[n++] = (char)('0' + whole % 10);
        whole /= 10;
    } while (whole);
    while (n) *p++ = digits[--n];
    *p++ = '.';
    for (int k = 5; k >= 0; k--) {
        p[k] = (char)('0' + frac % 10);
        frac /= 10;
    }
    return p + 6;
}

/* format_frames(t, values, flags, columns) -> bytes
 *   frames.csv rows "%.6f,...,%.6f,%d\n" of n frames: t float64 (n), values float64 (n x
 *   columns, C order), flags int64 (n). Without the GIL, so the writing thread formats while the
 *   decoder decodes. */
static PyObject *format_frames(PyObject *self, PyObject *args) {
    Py_buffer t, values, flags;
    Py_ssize_t columns;
    if (!PyArg_ParseTuple(args, "y*y*y*n", &t, &values, &flags, &columns)) return NULL;
    PyObject *result = NULL;
    Py_ssize_t n = t.len / (Py_ssize_t)sizeof(double);
    if (columns < 0 || values.len != n * columns * (Py_ssize_t)sizeof(double) ||
        flags.len != n * (Py_ssize_t)sizeof(int64_t)) {
        PyErr_SetString(PyExc_ValueError, "format_frames: inconsistent buffer sizes");
        goto done;
    }
    {
        // most numbers are short: size for those, and grow (rarely) for long ones
        size_t typical = (size_t)n * ((size_t)columns + 1) * 20 + (size_t)n * 22 + 400;
        char *buf = (char *)PyMem_RawMalloc(typical);
        if (!buf) {
            PyErr_NoMemory();
            goto done;
        }
        size_t size = typical;
        char *p = buf;
        const double *tv = (const double *)t.buf;
        const double *vv = (const double *)values.buf;
        const int64_t *fv = (const int64_t *)flags.buf;
        int failed = 0;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t i = 0; i < n; i++) {
            // the worst a row can take: every number long, and the flags
            size_t need = ((size_t)columns + 1) * 320 + 24;
            if ((size_t)(p - buf) + need > size) {
                size_t used = (size_t)(p - buf);
                size_t grown = size * 2 > used + need ? size * 2 : used + need;
                char *more = (char *)PyMem_RawRealloc(buf, grown);
                if (!more) {
                    failed = 1;
                    break;
                }
                buf = more;
                p = buf + used;
                size = grown;
            }
            p = put_f6(p, tv[i]);
            const double *row = vv + i * columns;
            for (Py_ssize_t j = 0; j < columns; j++) {
                *p++ = ',';
                p = put_f6(p, row[j]);
            }
            *p++ = ',';
            int64_t f = fv[i];
            uint64_t u = f < 0 ? (uint64_t)0 - (uint64_t)f : (uint64_t)f;
            if (f < 0) *p++ = '-';
            char digits[24];
            int k = 0;
            do {
                digits[k++] = (char)('0' + u % 10);
                u /= 10;
            } while (u);
            while (k) *p++ = digits[--k];
            *p++ = '\n';
        }
        Py_END_ALLOW_THREADS
        if (failed) {
            PyMem_RawFree(buf);
            PyErr_NoMemory();
            goto done;
        }
        result = PyBytes_FromStringAndSize(buf, p - buf);
        PyMem_RawFree(buf);
    }
done:
    PyBuffer_Release(&t);
    PyBuffer_Release(&values);
    PyBuffer_Release(&flags);
    return result;
}

static PyMethodDef methods[] = {
    {"inverse_coupling", inverse_coupling, METH_VARARGS,
     "Inverse coupling of one channel of an interleaved float32 block into a float64 buffer."},
    {"demux_block", demux_block, METH_VARARGS,
     "inverse_coupling, the signed sync channel and the block's peak |sample|, in one call."},
    {"demux_block_i16", demux_block_i16, METH_VARARGS,
     "demux_block for an int16 block (a 16-bit PCM file read as it is stored)."},
    {"coarse_hits", coarse_hits, METH_VARARGS,
     "find_edges' coarse scan: where the sync steps by more than a level, in one pass."},
    {"format_frames", format_frames, METH_VARARGS,
     "frames.csv rows of n frames, as \"%.6f,...,%d\\n\" writes them, without the GIL."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_kernels",
                                    "The decoder's fused per-sample loop.", -1, methods};

PyMODINIT_FUNC PyInit__kernels(void) { return PyModule_Create(&module); }
