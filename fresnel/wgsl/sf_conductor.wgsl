// Exact unpolarised Fresnel reflectance for the complex IOR n + ik, per channel
// (DESIGN.md "I."; pbrt-v4 FrComplex, Mitsuba 3 fresnel_conductor, in real arithmetic):
// a + ib = sqrt((n + ik)^2 - sin^2), the smaller of a, b from ab = nk (no cancellation).
fn sf_conductor(cos_theta: f32, n: vec3<f32>, k: vec3<f32>) -> vec3<f32> {
    let c = clamp(cos_theta, 0.0, 1.0);
    let s2 = (1.0 - c) * (1.0 + c);
    // t0 = n^2 - k^2 - sin^2 vanishes near a critical angle while its terms do not: of the
    // groupings (n - k)(n + k) - sin^2 and (n - 1)(n + 1) + (c - k)(c + k) take, per
    // channel, the one whose terms are smaller.
    let nk_diff = (n - k) * (n + k);
    let n_shift = (n - 1.0) * (n + 1.0);
    let ck_diff = (c - k) * (c + k);
    let first = max(abs(nk_diff), vec3<f32>(s2)) <= max(abs(n_shift), abs(ck_diff));
    let t0 = select(n_shift + ck_diff, nk_diff - s2, first);
    let nk = n * k;
    let zero = vec3<f32>(0.0);
    let tiny = vec3<f32>(1.17549435e-38);
    let big = sqrt(max(0.5 * (sqrt(t0 * t0 + 4.0 * nk * nk) + abs(t0)), zero));
    let small = select(zero, nk / max(big, tiny), big > zero);
    let positive = t0 >= zero;
    let a = select(small, big, positive);
    let b = select(big, small, positive);
    let b2 = b * b;
    let rs_den = (a + c) * (a + c) + b2;
    let rs = select(zero, ((a - c) * (a - c) + b2) / max(rs_den, tiny), rs_den > zero);
    let bc2 = (b * c) * (b * c);
    let rp_den = (a * c + s2) * (a * c + s2) + bc2;
    let ratio = select(vec3<f32>(1.0), ((a * c - s2) * (a * c - s2) + bc2) / max(rp_den, tiny),
                       rp_den > zero);
    return 0.5 * rs * (1.0 + ratio);
}
