// Thesis III, diffuse: a light of solid angle omega in unit direction l weighs
// max(0, n.l) omega (the sum is the irradiance). Returns vec2(weight, Fresnel cosine).
fn sf_lobe_diffuse(n: vec3<f32>, v: vec3<f32>, l: vec3<f32>, omega: f32) -> vec2<f32> {
    return vec2<f32>(max(dot(n, l), 0.0) * omega, 1.0);
}
