// requires: sf_schlick
// F82 (Hoffman 2019; Kutz et al. 2021; OpenPBR): Lazanyi with alpha = 6, a set so the
// curve meets the exact value at c = 1/7. (1 - c)^6 by multiplication.
fn sf_f82(cos_theta: f32, f0: vec3<f32>, a: vec3<f32>) -> vec3<f32> {
    let c = clamp(cos_theta, 0.0, 1.0);
    let m = 1.0 - c;
    let m2 = m * m;
    return sf_schlick(c, f0) - a * (c * (m2 * m2 * m2));
}
