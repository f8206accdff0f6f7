// Exact unpolarised Fresnel reflectance for the complex IOR n + ik, per channel
// (DESIGN.md "I."; pbrt-v4 FrComplex, Mitsuba 3 fresnel_conductor, in real arithmetic):
// a + ib = sqrt((n + ik)^2 - sin^2), the smaller of a, b from ab = nk (no cancellation).
vec3 sf_conductor(float cos_theta, vec3 n, vec3 k) {
    float c = clamp(cos_theta, 0.0, 1.0);
    float s2 = (1.0 - c) * (1.0 + c);
    // t0 = n^2 - k^2 - sin^2 vanishes near a critical angle while its terms do not. Two
    // groupings, (n - k)(n + k) - sin^2 and (n - 1)(n + 1) + (c - k)(c + k), lose an ulp of
    // their larger term; take, per channel, the one whose terms are smaller.
    vec3 nk_diff = (n - k) * (n + k);
    vec3 n_shift = (n - 1.0) * (n + 1.0);
    vec3 ck_diff = (c - k) * (c + k);
    bvec3 first = lessThanEqual(max(abs(nk_diff), vec3(s2)), max(abs(n_shift), abs(ck_diff)));
    vec3 t0 = mix(n_shift + ck_diff, nk_diff - s2, first);
    vec3 nk = n * k;
    vec3 big = sqrt(max(0.5 * (sqrt(t0 * t0 + 4.0 * nk * nk) + abs(t0)), 0.0));
    vec3 small = mix(vec3(0.0), nk / max(big, 1.17549435e-38), greaterThan(big, vec3(0.0)));
    bvec3 positive = greaterThanEqual(t0, vec3(0.0));
    vec3 a = mix(small, big, positive);
    vec3 b = mix(big, small, positive);
    vec3 b2 = b * b;
    vec3 rs_den = (a + c) * (a + c) + b2;
    vec3 rs = mix(vec3(0.0), ((a - c) * (a - c) + b2) / max(rs_den, 1.17549435e-38),
                  greaterThan(rs_den, vec3(0.0)));
    vec3 bc2 = (b * c) * (b * c);
    vec3 rp_den = (a * c + s2) * (a * c + s2) + bc2;
    vec3 ratio = mix(vec3(1.0), ((a * c - s2) * (a * c - s2) + bc2) / max(rp_den, 1.17549435e-38),
                     greaterThan(rp_den, vec3(0.0)));
    return 0.5 * rs * (1.0 + ratio);
}
