// Schlick 1994 with F0 the exact reflectance at normal incidence (thesis I):
// F0 + (1 - F0)(1 - c)^5, the fifth power by multiplication.
fn sf_schlick(cos_theta: f32, f0: vec3<f32>) -> vec3<f32> {
    let m = 1.0 - clamp(cos_theta, 0.0, 1.0);
    let m2 = m * m;
    return f0 + (1.0 - f0) * (m2 * m2 * m);
}
