/* The planning step's compositing in one pass (vmpc_predictors/native.py builds and calls it).
 *
 * out = sum_i M_i * candidate_i over phase frames (B, planes, padded_h, padded_w) whose interior (h x w, a
 * border of r = shift * (k/2) all round) holds the pixels. A candidate is a phase frame as it is, or a phase
 * frame through per-pixel kernels: sum_t frame[y + dy_t, x + dx_t] * kernel_t[y, x] over the k*k taps.
 * The order of operations and their rounding are those of the torch code it replaces (kernels.py:
 * `PhaseFrames.pixel_kernels` and `composite`, as torch runs them on a CPU with AVX2 and FMA): the first
 * tap and the first candidate a product, every later one a fused multiply-add. So the result is the same to
 * the bit; what it saves is the passes over memory, one per tap and candidate there.
 *
 * A candidate's kernels may also come as the 1x1 head's features and weight rows: their logits are then
 * computed here, as torch's batched matmul computes them, and never stored (`head_rows`, also called alone
 * for the masks' logits).
 */
#include <immintrin.h>
#include <omp.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#define PLANES 4 /* planes computed together, so that a kernel or mask row loaded once serves four */

typedef struct {
    int64_t count;               /* candidates */
    const float *const *frames;  /* per candidate: its phase frame (planes, padded_h, padded_w) at batch 0 */
    const int64_t *frame_stride; /* per candidate: floats from one sample's frame to the next (0: shared) */
    const float *const *kernels; /* per candidate: its kernels (k*k, h, w) at batch 0, or NULL: as it is */
    const int64_t *kernel_stride;
    const int64_t *logits;       /* per candidate: 1 where its kernels are logits, normalised here (softmax);
                                  * 2 where the logits are computed here too: `kernels` is then its k*k rows of
                                  * the head's weight (k*k, features) and `bias` its k*k biases */
    void (*exp)(int, const float *, float *); /* torch's exp (MKL's vsExp), for the softmax */
    const float *masks;          /* (M >= count, h, w) at batch 0 */
    int64_t mask_stride, mask_plane;
    float *out;                  /* (planes, padded_h, padded_w) at batch 0; its border is written with zeros */
    int64_t out_stride, planes, padded_h, padded_w, h, w, k, shift;
    const float *const *bias;    /* per candidate whose logits are computed here: its biases */
    const float *features;       /* the head's input (features, h, w) at batch 0, strided as below */
    int64_t feature_count, feature_stride, channel_stride, row_stride, column_stride;
} Composite;

typedef struct {                 /* `head`: rows of the 1x1 head's output, as torch computes them */
    const float *features;
    int64_t feature_count, feature_stride, channel_stride, row_stride, column_stride, h, w;
    const float *weight, *bias;  /* (rows, feature_count), (rows) */
    int64_t rows;
    float *out;                  /* (rows, h, w) at batch 0 */
    int64_t out_stride;
    __m256 (*exp)(__m256);       /* or NULL; else the rows' softmax too, with this exponential (Sleef's) */
} Head;

/* Rows x0 .. x0+8*nx of the logits of rows r0 .. r0+nr (nr * nx independent chains of multiply-adds: enough
 * to hide their latency). Called with constant nr and nx, which the compiler unrolls into registers. */
static inline __attribute__((always_inline)) void head_block(const int64_t nr, const int64_t nx, const float *row,
                                                             int64_t nf, int64_t w, const float *weight,
                                                             const float *bias, int64_t r0, int64_t x0,
                                                             float *out, int64_t plane)
{
    __m256 acc[4][4];
    for (int64_t r = 0; r < nr; r++) {
        const __m256 w0 = _mm256_set1_ps(weight[(r0 + r) * nf]);
        for (int64_t e = 0; e < nx; e++) acc[r][e] = _mm256_mul_ps(w0, _mm256_loadu_ps(row + x0 + 8 * e));
    }
    for (int64_t f = 1; f < nf; f++)
        for (int64_t r = 0; r < nr; r++) {
            const __m256 wf = _mm256_set1_ps(weight[(r0 + r) * nf + f]);
            for (int64_t e = 0; e < nx; e++)
                acc[r][e] = _mm256_fmadd_ps(wf, _mm256_loadu_ps(row + f * w + x0 + 8 * e), acc[r][e]);
        }
    for (int64_t r = 0; r < nr; r++) {
        const __m256 b = _mm256_set1_ps(bias[r0 + r]);
        for (int64_t e = 0; e < nx; e++)
            _mm256_storeu_ps(out + (r0 + r) * plane + x0 + 8 * e, _mm256_add_ps(acc[r][e], b));
    }
}

/* 8 pixels' 8 features (8 rows `stride` floats apart) into feature-major rows of `w` floats. */
static inline void transpose8(const float *in, int64_t stride, float *out, int64_t w)
{
    __m256 r[8], t[8];
    for (int i = 0; i < 8; i++) r[i] = _mm256_loadu_ps(in + i * stride);
    for (int i = 0; i < 8; i += 2) {
        t[i] = _mm256_unpacklo_ps(r[i], r[i + 1]);
        t[i + 1] = _mm256_unpackhi_ps(r[i], r[i + 1]);
    }
    for (int i = 0; i < 8; i += 4) {
        r[i] = _mm256_shuffle_ps(t[i], t[i + 2], 0x44);
        r[i + 1] = _mm256_shuffle_ps(t[i], t[i + 2], 0xEE);
        r[i + 2] = _mm256_shuffle_ps(t[i + 1], t[i + 3], 0x44);
        r[i + 3] = _mm256_shuffle_ps(t[i + 1], t[i + 3], 0xEE);
    }
    for (int i = 0; i < 4; i++) {
        _mm256_storeu_ps(out + i * w, _mm256_permute2f128_ps(r[i], r[i + 4], 0x20));
        _mm256_storeu_ps(out + (i + 4) * w, _mm256_permute2f128_ps(r[i], r[i + 4], 0x31));
    }
}

/* Sample b's logits of `rows` outputs of the 1x1 head, as the planes (rows, h, w) of out, `plane` floats
 * apart: weight[r] . features[:, y, x] as one chain of fused multiply-adds over the features in order, then
 * the bias added (rounded apart). That is what torch computes (`PointwiseConv`: a batched matmul, MKL's, then
 * the bias in place); native.py compares the two on random features of each shape and uses this only where
 * they agree. Requires w % 8 == 0. */
static void head_rows(const float *features, int64_t nf, int64_t cs, int64_t ys, int64_t xs, int64_t h,
                      int64_t w, const float *weight, const float *bias, int64_t rows, float *out, int64_t plane)
{
    float row[nf * w]; /* one row of features, feature-major: 8 pixels of a feature in one load */
    for (int64_t y = 0; y < h; y++) {
        const float *in = features + y * ys;
        if (cs == 1 && nf % 8 == 0) /* channels last: 8 x 8 blocks transposed in registers */
            for (int64_t x = 0; x < w; x += 8)
                for (int64_t f = 0; f < nf; f += 8) transpose8(in + x * xs + f, xs, row + f * w + x, w);
        else
            for (int64_t f = 0; f < nf; f++)
                for (int64_t x = 0; x < w; x++) row[f * w + x] = in[x * xs + f * cs];
        float *o = out + y * w;
        int64_t r = 0;
        for (; r + 2 <= rows; r += 2) {
            int64_t x = 0;
            for (; x + 32 <= w; x += 32) head_block(2, 4, row, nf, w, weight, bias, r, x, o, plane);
            for (; x < w; x += 8) head_block(2, 1, row, nf, w, weight, bias, r, x, o, plane);
        }
        for (; r < rows; r++) {
            int64_t x = 0;
            for (; x + 32 <= w; x += 32) head_block(1, 4, row, nf, w, weight, bias, r, x, o, plane);
            for (; x < w; x += 8) head_block(1, 1, row, nf, w, weight, bias, r, x, o, plane);
        }
    }
}

/* np planes from p0 and nx groups of 8 pixels from x of row y, sample b; kbuf and mbuf hold the row's
 * kernels and masks. Called with constant np and nx, which the compiler unrolls into registers. */
static inline __attribute__((always_inline)) void rows(const Composite *c, const int64_t np, const int64_t nx,
                                                       int64_t b, int64_t y, int64_t p0, int64_t x,
                                                       const float *kbuf, const float *mbuf,
                                                       const int64_t *offsets)
{
    const int64_t src_plane = c->padded_h * c->padded_w, taps = c->k * c->k, w = c->w;
    const int64_t r = c->shift * (c->k / 2);
    __m256 v[PLANES][2] = {{_mm256_setzero_ps()}}, cand[PLANES][2];  /* (count >= 1: all written) */
    for (int64_t i = 0, j = 0; i < c->count; i++) {
        const float *f = c->frames[i] + b * c->frame_stride[i] + p0 * src_plane + y * c->padded_w + x;
        if (c->kernels[i]) {
            const float *kt = kbuf + j * taps * w + x;
            for (int64_t e = 0; e < nx; e++) {
                __m256 k0 = _mm256_loadu_ps(kt + 8 * e);
                for (int64_t q = 0; q < np; q++)
                    cand[q][e] = _mm256_mul_ps(_mm256_loadu_ps(f + q * src_plane + 8 * e), k0);
            }
            for (int64_t t = 1; t < taps; t++) {
                const float *ft = f + offsets[t];
                for (int64_t e = 0; e < nx; e++) {
                    __m256 kv = _mm256_loadu_ps(kt + t * w + 8 * e);
                    for (int64_t q = 0; q < np; q++)
                        cand[q][e] = _mm256_fmadd_ps(_mm256_loadu_ps(ft + q * src_plane + 8 * e), kv, cand[q][e]);
                }
            }
            j++;
        } else {
            for (int64_t q = 0; q < np; q++)
                for (int64_t e = 0; e < nx; e++)
                    cand[q][e] = _mm256_loadu_ps(f + r * c->padded_w + r + q * src_plane + 8 * e);
        }
        for (int64_t e = 0; e < nx; e++) {
            __m256 m = _mm256_loadu_ps(mbuf + i * w + x + 8 * e);
            for (int64_t q = 0; q < np; q++)
                v[q][e] = i == 0 ? _mm256_mul_ps(cand[q][e], m) : _mm256_fmadd_ps(cand[q][e], m, v[q][e]);
        }
    }
    float *o = c->out + b * c->out_stride + p0 * src_plane + (y + r) * c->padded_w + r + x;
    for (int64_t q = 0; q < np; q++)
        for (int64_t e = 0; e < nx; e++) _mm256_storeu_ps(o + q * src_plane + 8 * e, v[q][e]);
}

#define CHUNK 256 /* pixels of a plane taken together by the softmax: its 25 taps' rows then fit in L1 */

/* sum[x] = the sum over n rows (`stride` floats apart) of row[x], x < len, in torch's order for a sum over a
 * dimension that is not the innermost (`multi_row_sum` in ATen's SumKernel.cpp): rows summed in runs of 2^p,
 * p = max(4, ceil(log2 n) / 4), the runs cascaded through four levels of partial sums. */
static void torch_sum(const float *rows, int64_t n, int64_t stride, int64_t len, float *sum)
{
    int64_t ceil_log2 = 1;
    if (n > 2)
        for (ceil_log2 = 0; (INT64_C(1) << ceil_log2) < n; ceil_log2++) {}
    const int64_t levels = 4, power = ceil_log2 / levels > 4 ? ceil_log2 / levels : 4, step = INT64_C(1) << power;
    float acc[4][CHUNK];
    memset(acc, 0, sizeof(acc));
    int64_t i = 0;
    while (i + step <= n) {
        for (int64_t j = 0; j < step; j++, i++)
            for (int64_t x = 0; x < len; x++) acc[0][x] += rows[i * stride + x];
        for (int64_t j = 1; j < levels; j++) {
            for (int64_t x = 0; x < len; x++) {
                acc[j][x] += acc[j - 1][x];
                acc[j - 1][x] = 0.0f;
            }
            if ((i & ((step - 1) << (j * power))) != 0) break;
        }
    }
    for (; i < n; i++)
        for (int64_t x = 0; x < len; x++) acc[0][x] += rows[i * stride + x];
    for (int64_t x = 0; x < len; x++) sum[x] = ((acc[0][x] + acc[1][x]) + acc[2][x]) + acc[3][x];
}

/* One sample's logits (k*k planes of h x w, `stride` floats apart) as torch's written-out softmax over the
 * taps (kernels.py, `tap_softmax`): shifted by their maximum, exponentiated, divided by their sum; into out
 * (k*k, h, w), which may be the logits themselves. One call of the exponential for the whole sample: its cost
 * is much per call. */
static void softmax_sample(const Composite *c, const float *logits, int64_t stride, float *out)
{
    const int64_t taps = c->k * c->k, plane = c->h * c->w;
    float top[CHUNK];
    for (int64_t x0 = 0; x0 < plane; x0 += CHUNK) {
        const int64_t len = plane - x0 < CHUNK ? plane - x0 : CHUNK;
        memcpy(top, logits + x0, len * sizeof(float));
        for (int64_t t = 1; t < taps; t++)
            for (int64_t x = 0; x < len; x++) {
                const float v = logits[t * stride + x0 + x];
                top[x] = v > top[x] ? v : top[x];
            }
        for (int64_t t = 0; t < taps; t++)
            for (int64_t x = 0; x < len; x++) out[t * plane + x0 + x] = logits[t * stride + x0 + x] - top[x];
    }
    c->exp((int)(taps * plane), out, out);
    for (int64_t x0 = 0; x0 < plane; x0 += CHUNK) {
        const int64_t len = plane - x0 < CHUNK ? plane - x0 : CHUNK;
        torch_sum(out + x0, taps, plane, len, top);
        for (int64_t t = 0; t < taps; t++)
            for (int64_t x = 0; x < len; x++) out[t * plane + x0 + x] /= top[x];
    }
}

/* The border of sample b's output frame: zeros, as the kernels' zero padding reads it. */
static void zero_border(const Composite *c, int64_t b)
{
    const int64_t r = c->shift * (c->k / 2), pw = c->padded_w, src_plane = c->padded_h * pw;
    for (int64_t p = 0; p < c->planes; p++) {
        float *f = c->out + b * c->out_stride + p * src_plane;
        memset(f, 0, r * pw * sizeof(float));
        memset(f + (r + c->h) * pw, 0, (c->padded_h - r - c->h) * pw * sizeof(float));
        for (int64_t y = r; y < r + c->h; y++) {
            memset(f + y * pw, 0, r * sizeof(float));
            memset(f + y * pw + r + c->w, 0, (pw - r - c->w) * sizeof(float));
        }
    }
}

/* Samples b0 .. b1-1 (0, or 1: out of memory). Requires w % 8 == 0. */
static int samples(const Composite *c, int64_t b0, int64_t b1)
{
    const int64_t taps = c->k * c->k, w = c->w, plane = c->h * w;
    int64_t transformed = 0;
    for (int64_t i = 0; i < c->count; i++) transformed += c->kernels[i] != NULL;
    float kbuf[(transformed ? transformed : 1) * taps * w], mbuf[c->count * w];
    int64_t offsets[taps];
    for (int64_t t = 0; t < taps; t++) offsets[t] = c->shift * ((t / c->k) * c->padded_w + t % c->k);
    int64_t normalised_count = 0; /* candidates whose kernels are logits: this sample's kernels, normalised */
    for (int64_t i = 0; i < c->count; i++) normalised_count += c->kernels[i] && c->logits[i];
    float *normalised = normalised_count ? malloc(normalised_count * taps * plane * sizeof(float)) : NULL;
    if (normalised_count && !normalised) return 1; /* out of memory */
    for (int64_t b = b0; b < b1; b++) {
        for (int64_t i = 0, l = 0; i < c->count; i++) {
            if (!c->kernels[i] || !c->logits[i]) continue;
            float *kernels = normalised + (l++) * taps * plane;
            if (c->logits[i] == 2) { /* the logits from the head's features, then normalised where they are */
                head_rows(c->features + b * c->feature_stride, c->feature_count, c->channel_stride, c->row_stride,
                          c->column_stride, c->h, w, c->kernels[i], c->bias[i], taps, kernels, plane);
                softmax_sample(c, kernels, plane, kernels);
            } else {
                softmax_sample(c, c->kernels[i] + b * c->kernel_stride[i], plane, kernels);
            }
        }
        for (int64_t y = 0; y < c->h; y++) {
            /* this row's kernels and masks, copied together: each kernel tap is a plane of its own */
            for (int64_t i = 0, j = 0, l = 0; i < c->count; i++) {
                memcpy(mbuf + i * w, c->masks + b * c->mask_stride + i * c->mask_plane + y * w, w * sizeof(float));
                if (c->kernels[i]) {
                    const float *row = c->logits[i] ? normalised + (l++) * taps * plane + y * w
                                                    : c->kernels[i] + b * c->kernel_stride[i] + y * w;
                    for (int64_t t = 0; t < taps; t++)
                        memcpy(kbuf + (j * taps + t) * w, row + t * plane, w * sizeof(float));
                    j++;
                }
            }
            int64_t p = 0;
            for (; p + PLANES <= c->planes; p += PLANES) {
                int64_t x = 0;
                for (; x + 16 <= w; x += 16) rows(c, PLANES, 2, b, y, p, x, kbuf, mbuf, offsets);
                for (; x < w; x += 8) rows(c, PLANES, 1, b, y, p, x, kbuf, mbuf, offsets);
            }
            for (; p < c->planes; p++)
                for (int64_t x = 0; x < w; x += 8) rows(c, 1, 1, b, y, p, x, kbuf, mbuf, offsets);
        }
        zero_border(c, b);
    }
    free(normalised);
    return 0;
}

/* The whole batch, split between `threads` threads of the OpenMP runtime torch itself runs on.
 * Returns 0, or 1 where a thread could not allocate its buffer (the output is then incomplete). One thread
 * runs outside a parallel region: inside a team of one, which OpenMP counts as not parallel, MKL's
 * exponential starts threads of its own at every call (measured: a batch-1 roll-out 2.5 x slower). */
int composite(const Composite *c, int64_t batch, int threads)
{
    if (threads <= 1) return samples(c, 0, batch);
    int failed = 0;
#pragma omp parallel num_threads(threads) reduction(| : failed)
    {
        const int64_t n = omp_get_num_threads(), i = omp_get_thread_num();
        failed |= samples(c, batch * i / n, batch * (i + 1) / n);
    }
    return failed;
}

/* Rows of the 1x1 head's output for the whole batch (see head_rows), split between `threads` threads. */
void head(const Head *a, int64_t batch, int threads)
{
    const int64_t plane = a->h * a->w;
#pragma omp parallel for num_threads(threads) schedule(static) if (threads > 1)
    for (int64_t b = 0; b < batch; b++) {
        float *out = a->out + b * a->out_stride;
        head_rows(a->features + b * a->feature_stride, a->feature_count, a->channel_stride, a->row_stride,
                  a->column_stride, a->h, a->w, a->weight, a->bias, a->rows, out, plane);
        if (a->exp) /* torch.softmax over the rows, as its vectorised kernel for a dimension not the innermost */
            for (int64_t j = 0; j < plane; j += 8) {
                __m256 top = _mm256_loadu_ps(out + j), sum = _mm256_setzero_ps();
                for (int64_t r = 1; r < a->rows; r++) top = _mm256_max_ps(top, _mm256_loadu_ps(out + r * plane + j));
                for (int64_t r = 0; r < a->rows; r++) {
                    const __m256 e = a->exp(_mm256_sub_ps(_mm256_loadu_ps(out + r * plane + j), top));
                    _mm256_storeu_ps(out + r * plane + j, e);
                    sum = _mm256_add_ps(sum, e);
                }
                for (int64_t r = 0; r < a->rows; r++)
                    _mm256_storeu_ps(out + r * plane + j, _mm256_div_ps(_mm256_loadu_ps(out + r * plane + j), sum));
            }
    }
}
