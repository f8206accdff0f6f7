/* The exact conductor Fresnel reflectance of fresnel/_conductor.py, in C: the ceiling
 * that benchmarks/bench_fresnel.py compares JAX with (cc -O3 -ffast-math, one thread).
 * Same formula, same order of operations: t0 = n^2 - 1 + c^2 - k^2 from exact squares
 * (Veltkamp split) and a compensated sum (Ogita-Rump-Oishi Sum2), the larger of a, b by
 * a square root and the smaller by n k over it. -ffast-math lets the compiler reassociate,
 * which removes the compensation: the benchmark measures how much accuracy that costs. */
#include <math.h>
#include <stddef.h>

static inline void exact_square(float x, float *hi, float *lo) {
    const float splitter = 4097.0f; /* 2^12 + 1 for float32's 24-bit significand */
    float scaled = splitter * x;
    float high = scaled - (scaled - x);
    float low = x - high;
    float square = x * x;
    *hi = square;
    *lo = ((high * high - square) + 2.0f * high * low) + low * low;
}

static inline float compensated_sum(const float *terms, int count) {
    float total = terms[0], error = 0.0f;
    for (int i = 1; i < count; ++i) {
        float next = total + terms[i];
        float virtual_ = next - total;
        error += (total - (next - virtual_)) + (terms[i] - virtual_);
        total = next;
    }
    return total + error;
}

static inline float ratio(float numerator, float denominator, float if_zero) {
    return denominator > 0.0f ? numerator / denominator : if_zero;
}

void conductor_reflectance(const float *cos_theta, const float *n_in, const float *k_in,
                           float *out, size_t count) {
    for (size_t i = 0; i < count; ++i) {
        float c = fminf(fmaxf(cos_theta[i], 0.0f), 1.0f);
        float n = n_in[i], k = k_in[i];
        float s2 = (1.0f - c) * (1.0f + c);
        float nk = n * k;
        float n2, n2lo, c2, c2lo, k2, k2lo;
        exact_square(n, &n2, &n2lo);
        exact_square(c, &c2, &c2lo);
        exact_square(k, &k2, &k2lo);
        float terms[7] = {n2, c2, -1.0f, -k2, n2lo, c2lo, -k2lo};
        float t0 = compensated_sum(terms, 7);
        float s = sqrtf(t0 * t0 + 4.0f * nk * nk);
        float half = (s + fabsf(t0)) * 0.5f;
        float big = half > 0.0f ? sqrtf(half) : 0.0f;
        float small = ratio(nk, big, 0.0f);
        float a = t0 >= 0.0f ? big : small;
        float b = t0 >= 0.0f ? small : big;
        float b2 = b * b;
        float rs = ratio((a - c) * (a - c) + b2, (a + c) * (a + c) + b2, 0.0f);
        float bc2 = (b * c) * (b * c);
        float rp = rs * ratio((a * c - s2) * (a * c - s2) + bc2,
                              (a * c + s2) * (a * c + s2) + bc2, 1.0f);
        out[i] = 0.5f * (rs + rp);
    }
}
