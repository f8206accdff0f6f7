// Exact unpolarised Fresnel reflectance for the complex IOR n + ik, per channel
// (DESIGN.md "I."; pbrt-v4 FrComplex, Mitsuba 3 fresnel_conductor, in real arithmetic):
// a + ib = sqrt((n + ik)^2 - sin^2), the smaller of a, b from ab = nk (no cancellation).
float3 sf_conductor(float cos_theta, float3 n, float3 k) {
    float c = clamp(cos_theta, 0.0, 1.0);
    float s2 = (1.0 - c) * (1.0 + c);
    // t0 = n^2 - k^2 - sin^2 vanishes near a critical angle while its terms do not: of the
    // groupings (n - k)(n + k) - sin^2 and (n - 1)(n + 1) + (c - k)(c + k) take, per
    // channel, the one whose terms are smaller.
    float3 nk_diff = (n - k) * (n + k);
    float3 n_shift = (n - 1.0) * (n + 1.0);
    float3 ck_diff = (c - k) * (c + k);
    bool3 first = max(abs(nk_diff), (float3)s2) <= max(abs(n_shift), abs(ck_diff));
    float3 t0 = first ? nk_diff - s2 : n_shift + ck_diff;
    float3 nk = n * k;
    float3 big = sqrt(max(0.5 * (sqrt(t0 * t0 + 4.0 * nk * nk) + abs(t0)), 0.0));
    float3 small = big > 0.0 ? nk / max(big, 1.17549435e-38) : (float3)0.0;
    bool3 positive = t0 >= 0.0;
    float3 a = positive ? big : small;
    float3 b = positive ? small : big;
    float3 b2 = b * b;
    float3 rs_den = (a + c) * (a + c) + b2;
    float3 rs = rs_den > 0.0 ? ((a - c) * (a - c) + b2) / max(rs_den, 1.17549435e-38)
                             : (float3)0.0;
    float3 bc2 = (b * c) * (b * c);
    float3 rp_den = (a * c + s2) * (a * c + s2) + bc2;
    float3 ratio = rp_den > 0.0 ? ((a * c - s2) * (a * c - s2) + bc2) / max(rp_den, 1.17549435e-38)
                                : (float3)1.0;
    return 0.5 * rs * (1.0 + ratio);
}
