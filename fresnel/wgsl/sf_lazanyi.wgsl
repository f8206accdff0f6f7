// requires: sf_schlick
// Lazanyi and Szirmay-Kalos 2005 (thesis I): Schlick - a c (1 - c)^alpha, real alpha > 0.
// (1 - c)^alpha is exp2(alpha log2(1 - c)) for 1 - c > 0 and 0 at c = 1: pow(0, alpha)
// and log2(0) are never evaluated.
fn sf_lazanyi(cos_theta: f32, f0: vec3<f32>, a: vec3<f32>, alpha: vec3<f32>) -> vec3<f32> {
    let c = clamp(cos_theta, 0.0, 1.0);
    let m = 1.0 - c;
    let power = select(vec3<f32>(0.0), exp2(alpha * log2(max(m, 1.17549435e-38))), m > 0.0);
    return sf_schlick(c, f0) - a * (c * power);
}
