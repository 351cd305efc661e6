/* Copies between the planning layout's pixel phases and pixels (vmpc_predictors/native.py builds and calls
 * them): the trunk's space-to-depth patches straight from the phases, and the phases back to full frames
 * (kernels.py, `PhaseFrames.patches` and `PhaseFrames._full`). Torch copies these permutations element by
 * element along strided rows; here every row is read once and split or interleaved in registers. Pure
 * copies: the same numbers.
 */
#include <immintrin.h>
#include <omp.h>
#include <stdint.h>
#include <string.h>

typedef struct {
    const float *in;      /* phases: (C, s*s, ...) at batch 0 and the first interior pixel */
    int64_t in_sample, in_channel, in_phase, in_row;
    float *out;
    int64_t out_sample, out_channel, out_row;
    int64_t channels, s, h, w; /* phase planes of h x w */
    int64_t m;            /* patches: phases' blocks per patch side (lstm_stride / s) */
} Phases;

/* row[x * m + j] -> outs[j][x]: a row split into its m interleaved columns. */
static void split(const float *row, int64_t m, int64_t n, float *const *outs)
{
    int64_t x = 0;
    if (m == 2)
        for (; x + 8 <= n; x += 8) {
            const __m256 a = _mm256_loadu_ps(row + 2 * x), b = _mm256_loadu_ps(row + 2 * x + 8);
            /* a = x0 y0 x1 y1 | x2 y2 x3 y3, b = x4 y4 x5 y5 | x6 y6 x7 y7 */
            const __m256 even = _mm256_shuffle_ps(a, b, 0x88), odd = _mm256_shuffle_ps(a, b, 0xDD);
            /* even = x0 x1 x4 x5 | x2 x3 x6 x7: lanes 0 2 1 3 of 64 bits */
            _mm256_storeu_ps(outs[0] + x, _mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(even), 0xD8)));
            _mm256_storeu_ps(outs[1] + x, _mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(odd), 0xD8)));
        }
    if (m == 1) {
        memcpy(outs[0], row, n * sizeof(float));
        return;
    }
    for (; x < n; x++)
        for (int64_t j = 0; j < m; j++) outs[j][x] = row[x * m + j];
}

/* out[2x] = a[x], out[2x + 1] = b[x] */
static void interleave(const float *a, const float *b, int64_t n, float *out)
{
    int64_t x = 0;
    for (; x + 8 <= n; x += 8) {
        const __m256 va = _mm256_loadu_ps(a + x), vb = _mm256_loadu_ps(b + x);
        const __m256 lo = _mm256_unpacklo_ps(va, vb), hi = _mm256_unpackhi_ps(va, vb);
        _mm256_storeu_ps(out + 2 * x, _mm256_permute2f128_ps(lo, hi, 0x20));
        _mm256_storeu_ps(out + 2 * x + 8, _mm256_permute2f128_ps(lo, hi, 0x31));
    }
    for (; x < n; x++) {
        out[2 * x] = a[x];
        out[2 * x + 1] = b[x];
    }
}

/* Sample b's space-to-depth patches (C * (m*s)^2, h/m, w/m): channel ((c*m + a)*s + oy)*m*s + j*s + ox,
 * pixel (Y, X) is phase (oy, ox)'s pixel (Y*m + a, X*m + j). */
static void patches_sample(const Phases *p, int64_t b)
{
    const int64_t s = p->s, m = p->m, side = m * s;
    float *outs[m];
    for (int64_t c = 0; c < p->channels; c++)
        for (int64_t oy = 0; oy < s; oy++)
            for (int64_t ox = 0; ox < s; ox++)
                for (int64_t a = 0; a < m; a++)
                    for (int64_t y = 0; y < p->h / m; y++) {
                        const float *row = p->in + b * p->in_sample + c * p->in_channel
                                           + (oy * s + ox) * p->in_phase + (y * m + a) * p->in_row;
                        for (int64_t j = 0; j < m; j++)
                            outs[j] = p->out + b * p->out_sample + y * p->out_row
                                      + (((c * m + a) * s + oy) * side + j * s + ox) * p->out_channel;
                        split(row, m, p->w / m, outs);
                    }
}

/* Sample b's phases as full frames (C, h*s, w*s): pixel (y*s + oy, x*s + ox) is phase (oy, ox)'s (y, x). */
static void full_sample(const Phases *p, int64_t b)
{
    const int64_t s = p->s;
    for (int64_t c = 0; c < p->channels; c++)
        for (int64_t y = 0; y < p->h; y++)
            for (int64_t oy = 0; oy < s; oy++) {
                const float *phase = p->in + b * p->in_sample + c * p->in_channel + oy * s * p->in_phase
                                     + y * p->in_row;
                float *row = p->out + b * p->out_sample + c * p->out_channel + (y * s + oy) * p->out_row;
                if (s == 2) {
                    interleave(phase, phase + p->in_phase, p->w, row);
                } else {
                    for (int64_t ox = 0; ox < s; ox++)
                        for (int64_t x = 0; x < p->w; x++) row[x * s + ox] = phase[ox * p->in_phase + x];
                }
            }
}

/* The whole batch on `threads` threads of torch's OpenMP runtime; full: 1 full frames, 0 patches. */
void phases(const Phases *p, int64_t batch, int full, int threads)
{
#pragma omp parallel for num_threads(threads) schedule(static) if (threads > 1)
    for (int64_t b = 0; b < batch; b++) {
        if (full)
            full_sample(p, b);
        else
            patches_sample(p, b);
    }
}
