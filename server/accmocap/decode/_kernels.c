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
        return p + snprintf(p, 320, "%.6f", x);  // |x| < 2^1024: at most 317 characters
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
            // the worst a row can take: every number long (320 with its comma and the NUL
            // snprintf writes after it), and the flags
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

/* find_edges(sync, span, thr, level, min_sep, pos, rising, step, peaks, peak_d) -> count
 *   sync.find_edges on a float32 sync, in one pass and to the bit (the numpy path is the
 *   reference): the coarse scan (|sync[2 span + 2k] - sync[2k]| > level in float32, the sample
 *   between), the full-rate difference in float64 within 2 samples of every coarse hit, the
 *   first maximum of each run above thr, the minimum separation, the ends, and each edge's
 *   sub-sample 50 % crossing. pos, step (float64), rising (uint8), peaks (int64) and peak_d
 *   (float64, scratch) each have room for (len(sync) - 2 span + 1) / 2 + 1 edges. */
static PyObject *find_edges(PyObject *self, PyObject *args) {
    Py_buffer sync, pos_b, rising_b, step_b, peaks_b, peakd_b;
    Py_ssize_t span, min_sep;
    double thr, level;
    if (!PyArg_ParseTuple(args, "y*nddnw*w*w*w*w*", &sync, &span, &thr, &level, &min_sep, &pos_b,
                          &rising_b, &step_b, &peaks_b, &peakd_b))
        return NULL;
    PyObject *result = NULL;
    const Py_ssize_t n = sync.len / (Py_ssize_t)sizeof(float);
    const Py_ssize_t s = span;
    const Py_ssize_t m = n > 2 * s ? (n - 2 * s + 1) / 2 : 0;  // coarse differences
    const Py_ssize_t cap = m + 1;
    if (s < 1 || pos_b.len < cap * (Py_ssize_t)sizeof(double) ||
        step_b.len < cap * (Py_ssize_t)sizeof(double) || rising_b.len < cap ||
        peaks_b.len < cap * (Py_ssize_t)sizeof(int64_t) ||
        peakd_b.len < cap * (Py_ssize_t)sizeof(double)) {
        PyErr_SetString(PyExc_ValueError, "find_edges: inconsistent buffer sizes");
        goto done;
    }
    {
        const float *y = (const float *)sync.buf;
        double *pos = (double *)pos_b.buf, *step = (double *)step_b.buf;
        uint8_t *rising = (uint8_t *)rising_b.buf;
        int64_t *peaks = (int64_t *)peaks_b.buf;
        double *peak_d = (double *)peakd_b.buf;
        const float lvl = (float)level;
        Py_ssize_t count = 0;
        Py_BEGIN_ALLOW_THREADS
        /* 1. runs of samples whose full-rate difference is above thr, among the samples within
         * 2 of a coarse hit (in order, each once); the first maximum of each run */
        Py_ssize_t last_q = -1;            // the last sample looked at
        Py_ssize_t run_end = -2;           // the last sample of the open run
        int64_t run_peak = 0;
        double run_max = 0.0;
        int open = 0;
        for (Py_ssize_t k = 0; k < m; k++) {
            float d = y[2 * s + 2 * k] - y[2 * k];
            if (!((d < 0 ? -d : d) > lvl)) continue;
            Py_ssize_t h = 2 * k + s;
            Py_ssize_t q0 = h - 2 > last_q + 1 ? h - 2 : last_q + 1;
            for (Py_ssize_t q = q0; q <= h + 2; q++) {
                if (q < s || q >= n - s) continue;
                double dd = fabs((double)y[q + s] - (double)y[q - s]);
                if (!(dd > thr)) continue;
                if (open && q == run_end + 1) {
                    if (dd > run_max) {
                        run_max = dd;
                        run_peak = q;
                    }
                } else {
                    if (open) {
                        peaks[count] = run_peak;
                        peak_d[count] = run_max;
                        count++;
                    }
                    open = 1;
                    run_max = dd;
                    run_peak = q;
                }
                run_end = q;
            }
            last_q = h + 2;
        }
        if (open) {
            peaks[count] = run_peak;
            peak_d[count] = run_max;
            count++;
        }
        /* 2. the minimum separation: of two peaks closer than min_sep the larger stays (the
         * pairs in order, as the numpy loop takes them); kept marks in rising[] for now */
        for (Py_ssize_t i = 0; i < count; i++) rising[i] = 1;
        for (Py_ssize_t i = 0; i + 1 < count; i++) {
            if (peaks[i + 1] - peaks[i] < min_sep && rising[i] && rising[i + 1]) {
                if (peak_d[i + 1] > peak_d[i])
                    rising[i] = 0;
                else
                    rising[i + 1] = 0;
            }
        }
        /* 3. away from the ends, and each edge's sub-sample 50 % crossing */
        const Py_ssize_t w = 3 * s + 2;
        Py_ssize_t out = 0;
        for (Py_ssize_t i = 0; i < count; i++) {
            if (!rising[i]) continue;
            int64_t p = peaks[i];
            if (p < w || p >= n - w - 1) continue;
            double lo = (double)y[p - w], hi = (double)y[p + w];
            double mid = 0.5 * (lo + hi);
            int up = hi > lo;
            double sgn = up ? 1.0 : -1.0;
            double value = (double)p;
            int prev_below = ((double)y[p - 2 * s] - mid) * sgn < 0;
            for (Py_ssize_t j = 0; j < 4 * s; j++) {
                double a = (double)y[p - 2 * s + j] - mid;
                double b = (double)y[p - 2 * s + j + 1] - mid;
                int below_next = b * sgn < 0;
                if (prev_below && !below_next) {
                    double frac = b != a ? -a / (b - a) : 0.5;
                    value = (double)(p - 2 * s + j) + frac;
                    break;
                }
                prev_below = below_next;
            }
            pos[out] = value;
            step[out] = hi - lo;
            rising[out] = (uint8_t)up;
            out++;
        }
        count = out;
        Py_END_ALLOW_THREADS
        result = PyLong_FromSsize_t(count);
    }
done:
    PyBuffer_Release(&sync);
    PyBuffer_Release(&pos_b);
    PyBuffer_Release(&rising_b);
    PyBuffer_Release(&step_b);
    PyBuffer_Release(&peaks_b);
    PyBuffer_Release(&peakd_b);
    return result;
}

/* numpy's pairwise summation of n doubles (numpy/_core/src/umath/loops_utils.h.src), so a sum
 * here is np.add.reduce's to the bit: under 8 terms in order from -0.0, up to 128 in eight
 * interleaved partial sums, above that in halves (rounded down to a multiple of 8). */
static double np_pairwise_sum(const double *a, Py_ssize_t n) {
    if (n < 8) {
        double res = -0.0;
        for (Py_ssize_t i = 0; i < n; i++) res += a[i];
        return res;
    }
    if (n <= 128) {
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
    return np_pairwise_sum(a, n2) + np_pairwise_sum(a + n2, n - n2);
}

/* np.add.reduce over a[0..n): the first term, then numpy's pairwise sum of the rest */
static inline double np_sum(const double *a, Py_ssize_t n) {
    return a[0] + np_pairwise_sum(a + 1, n - 1);
}

/* slot_levels(x, fall, rise, next_fall, settle_from, settle_to, levels, centers)
 *   slots.slot_levels(x, sync.slot_bounds(cycles)) to the bit (the numpy path is the
 *   reference): each cycle's 17 boundaries (each half spaced by its own length), each slot's
 *   settled window [a, b), the whole samples inside it summed as numpy sums and the covered
 *   fraction of the two at its ends; levels and centers (c x 16 float64) are written.
 *   An empty x writes only the centers. */
static PyObject *slot_levels(PyObject *self, PyObject *args) {
    Py_buffer xb, fb, rb, nb, lb, cb;
    double from, to;
    if (!PyArg_ParseTuple(args, "y*y*y*y*ddw*w*", &xb, &fb, &rb, &nb, &from, &to, &lb, &cb))
        return NULL;
    PyObject *result = NULL;
    const Py_ssize_t n = xb.len / (Py_ssize_t)sizeof(double);
    const Py_ssize_t c = fb.len / (Py_ssize_t)sizeof(double);
    if (rb.len != fb.len || nb.len != fb.len || cb.len != c * 16 * (Py_ssize_t)sizeof(double) ||
        (n > 0 && lb.len != c * 16 * (Py_ssize_t)sizeof(double))) {
        PyErr_SetString(PyExc_ValueError, "slot_levels: inconsistent buffer sizes");
        goto done;
    }
    {
        const double *x = (const double *)xb.buf;
        const double *fall = (const double *)fb.buf, *rise = (const double *)rb.buf;
        const double *next = (const double *)nb.buf;
        double *levels = (double *)lb.buf, *centers = (double *)cb.buf;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t i = 0; i < c; i++) {
            double bounds[17];
            for (int k = 0; k <= 8; k++) bounds[k] = fall[i] + (rise[i] - fall[i]) * (k / 8.0);
            for (int k = 1; k <= 8; k++)
                bounds[8 + k] = rise[i] + (next[i] - rise[i]) * (k / 8.0);
            for (int k = 0; k < 16; k++) {
                double start = bounds[k], length = bounds[k + 1] - start;
                double a = start + from * length, b = start + to * length;
                centers[i * 16 + k] = 0.5 * (a + b);
                if (n == 0) continue;
                int64_t first = (int64_t)ceil(a + 0.5);  // first sample wholly inside
                int64_t last = (int64_t)floor(b - 0.5);  // last sample wholly inside
                if (last < first - 1) last = first - 1;
                double inner = 0.0;
                if (last >= first) {
                    // numpy sums x[first .. last] (reduceat, or a slice's sum at the end)
                    Py_ssize_t lo = first < 0 ? 0 : (Py_ssize_t)first;
                    Py_ssize_t hi = last + 1 > n ? n : (Py_ssize_t)(last + 1);
                    if (last + 1 < n) {
                        inner = np_sum(x + lo, (Py_ssize_t)(last + 1) - lo);
                    } else {
                        inner = hi > lo ? np_sum(x + lo, hi - lo) : 0.0;
                    }
                }
                double wl = ((double)first - 0.5) - a;
                wl = wl < 0.0 ? 0.0 : (wl > 1.0 ? 1.0 : wl);
                double wr = b - ((double)last + 0.5);
                wr = wr < 0.0 ? 0.0 : (wr > 1.0 ? 1.0 : wr);
                int64_t li = first - 1, ri = last + 1;
                li = li < 0 ? 0 : (li > n - 1 ? n - 1 : li);
                ri = ri < 0 ? 0 : (ri > n - 1 ? n - 1 : ri);
                double total = inner + wl * x[li] + wr * x[ri];
                levels[i * 16 + k] = total / (b - a);
            }
        }
        Py_END_ALLOW_THREADS
    }
    result = Py_None;
    Py_INCREF(result);
done:
    PyBuffer_Release(&xb);
    PyBuffer_Release(&fb);
    PyBuffer_Release(&rb);
    PyBuffer_Release(&nb);
    PyBuffer_Release(&lb);
    PyBuffer_Release(&cb);
    return result;
}

/* reanchor(levels, centers, contiguous, order, ref, values, has_prev, relocking)
 *   slots.reanchor to the bit (the numpy path is the reference): each cycle's data slots minus
 *   the line through the reference of the cycle before and its own, or for order 2 the
 *   parabola through the references of the two before and its own where both are contiguous.
 *   levels, centers: c x 16 float64; contiguous: c bytes; values: c x 15 float64 (NaN where
 *   nothing comes before); has_prev, relocking: c bytes. */
static PyObject *reanchor(PyObject *self, PyObject *args) {
    Py_buffer lb, cb, gb, vb, hb, rb;
    int order, ref;
    if (!PyArg_ParseTuple(args, "y*y*y*iiw*w*w*", &lb, &cb, &gb, &order, &ref, &vb, &hb, &rb))
        return NULL;
    PyObject *result = NULL;
    const Py_ssize_t c = gb.len;
    if (lb.len != c * 16 * (Py_ssize_t)sizeof(double) || cb.len != lb.len ||
        vb.len != c * 15 * (Py_ssize_t)sizeof(double) || hb.len != c || rb.len != c || ref < 0 ||
        ref > 15) {
        PyErr_SetString(PyExc_ValueError, "reanchor: inconsistent buffer sizes");
        goto done;
    }
    {
        const double *lv = (const double *)lb.buf, *ce = (const double *)cb.buf;
        const uint8_t *contiguous = (const uint8_t *)gb.buf;
        double *values = (double *)vb.buf;
        uint8_t *has_prev = (uint8_t *)hb.buf, *relocking = (uint8_t *)rb.buf;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t i = 0; i < c; i++) {
            int hp = i >= 1 && contiguous[i];
            int hp2 = i >= 2 && contiguous[i] && contiguous[i - 1];
            has_prev[i] = (uint8_t)hp;
            relocking[i] = (uint8_t)(order == 2 && hp && !hp2);
            Py_ssize_t ip = i >= 1 ? i - 1 : i, iq = i >= 2 ? i - 2 : i;
            double rc = lv[i * 16 + ref], tc = ce[i * 16 + ref];
            double rp = lv[ip * 16 + ref], tp = ce[ip * 16 + ref];
            double rq = lv[iq * 16 + ref], tq = ce[iq * 16 + ref];
            int j = 0;
            for (int k = 0; k < 16; k++) {
                if (k == ref) continue;
                double value;
                if (!hp) {
                    value = NAN;
                } else {
                    double t = ce[i * 16 + k];
                    double base;
                    if (order == 2 && hp2) {
                        double lq = (t - tp) * (t - tc) / ((tq - tp) * (tq - tc));
                        double lp = (t - tq) * (t - tc) / ((tp - tq) * (tp - tc));
                        double lc = (t - tq) * (t - tp) / ((tc - tq) * (tc - tp));
                        base = rq * lq + rp * lp + rc * lc;
                    } else {
                        base = rp + (rc - rp) * (t - tp) / (tc - tp);
                    }
                    value = lv[i * 16 + k] - base;
                }
                values[i * 15 + j++] = value;
            }
        }
        Py_END_ALLOW_THREADS
    }
    result = Py_None;
    Py_INCREF(result);
done:
    PyBuffer_Release(&lb);
    PyBuffer_Release(&cb);
    PyBuffer_Release(&gb);
    PyBuffer_Release(&vb);
    PyBuffer_Release(&hb);
    PyBuffer_Release(&rb);
    return result;
}

/* window_medians(padded, k, start, out)
 *   out[i] = np.median(padded[i : i + k]) for start <= i < len(out) (NaN if the window holds
 *   one), as assemble_cycles' sliding median of the periods; the rest of out is left alone. */
static PyObject *window_medians(PyObject *self, PyObject *args) {
    Py_buffer pb, ob;
    Py_ssize_t k, start;
    if (!PyArg_ParseTuple(args, "y*nnw*", &pb, &k, &start, &ob)) return NULL;
    PyObject *result = NULL;
    const Py_ssize_t np_ = pb.len / (Py_ssize_t)sizeof(double);
    const Py_ssize_t count = ob.len / (Py_ssize_t)sizeof(double);
    if (k < 1 || k > 64 || start < 0 || (count > 0 && count - 1 + k > np_)) {
        PyErr_SetString(PyExc_ValueError, "window_medians: inconsistent buffer sizes");
        goto done;
    }
    {
        const double *p = (const double *)pb.buf;
        double *out = (double *)ob.buf;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t i = start; i < count; i++) {
            double v[64];
            int nan = 0;
            for (Py_ssize_t a = 0; a < k; a++) {  // insertion sort of the window
                double x = p[i + a];
                nan |= x != x;
                Py_ssize_t b = a;
                while (b > 0 && v[b - 1] > x) {
                    v[b] = v[b - 1];
                    b--;
                }
                v[b] = x;
            }
            out[i] = nan ? NAN : (k % 2 ? v[k / 2] : (v[k / 2 - 1] + v[k / 2]) / 2.0);
        }
        Py_END_ALLOW_THREADS
    }
    result = Py_None;
    Py_INCREF(result);
done:
    PyBuffer_Release(&pb);
    PyBuffer_Release(&ob);
    return result;
}

static PyMethodDef methods[] = {
    {"inverse_coupling", inverse_coupling, METH_VARARGS,
     "Inverse coupling of one channel of an interleaved float32 block into a float64 buffer."},
    {"demux_block", demux_block, METH_VARARGS,
     "inverse_coupling, the signed sync channel and the block's peak |sample|, in one call."},
    {"demux_block_i16", demux_block_i16, METH_VARARGS,
     "demux_block for an int16 block (a 16-bit PCM file read as it is stored)."},
    {"format_frames", format_frames, METH_VARARGS,
     "frames.csv rows of n frames, as \"%.6f,...,%d\\n\" writes them, without the GIL."},
    {"find_edges", find_edges, METH_VARARGS,
     "sync.find_edges on a float32 sync in one pass: the edges' positions, polarity, steps."},
    {"slot_levels", slot_levels, METH_VARARGS,
     "slots.slot_levels of whole cycles: each slot's settled mean and centre."},
    {"reanchor", reanchor, METH_VARARGS,
     "slots.reanchor: data slots minus the reference's line or parabola."},
    {"window_medians", window_medians, METH_VARARGS,
     "The median of each window of k consecutive values."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_kernels",
                                    "The decoder's fused per-sample loop.", -1, methods};

PyMODINIT_FUNC PyInit__kernels(void) { return PyModule_Create(&module); }
