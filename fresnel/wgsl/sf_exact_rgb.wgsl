// requires: sf_conductor
// Exact Fresnel with one (n, k) per channel: itself an approximation of the spectral truth.
fn sf_exact_rgb(cos_theta: f32, n: vec3<f32>, k: vec3<f32>) -> vec3<f32> {
    return sf_conductor(cos_theta, n, k);
}
