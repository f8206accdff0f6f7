// Normalised Phong (Lafortune and Willems 1994): (e+2)/(2 pi) max(0, r.l)^e n.l omega,
// r the mirror of v, the exponent widened by the lights' size, the solid angle `spread` (1/e' = 1/e + 0.36 omega,
// clustering/_lobes.py). Returns vec2(weight, n.v for Fresnel).
fn sf_lobe_phong(n: vec3<f32>, v: vec3<f32>, l: vec3<f32>, omega: f32, exponent: f32,
                 spread: f32) -> vec2<f32> {
    let cos_light = max(dot(n, l), 0.0);
    let cos_view = max(dot(n, v), 1e-4);
    let mirror = 2.0 * dot(n, v) * n - v;
    let e = 1.0 / (1.0 / max(exponent, 1e-30) + 0.36 * spread);
    let lobe = (e + 2.0) / 6.28318530717958648 * pow(max(dot(mirror, l), 0.0), e);
    return vec2<f32>(lobe * cos_light * omega, cos_view);
}
