// requires: sf_conductor
// Gulbrandsen 2014, "Artist friendly metallic Fresnel", JCGT 3(4): reflectivity r in
// [0, 1) and edge tint g in [0, 1] to (n, k), then exact Fresnel.
fn sf_gulbrandsen(cos_theta: f32, r: vec3<f32>, g: vec3<f32>) -> vec3<f32> {
    let root = sqrt(r);
    let n = g * (1.0 - r) / (1.0 + r) + (1.0 - g) * (1.0 + root) / (1.0 - root);
    let k2 = (r * (n + 1.0) * (n + 1.0) - (n - 1.0) * (n - 1.0)) / (1.0 - r);
    return sf_conductor(cos_theta, n, sqrt(max(k2, vec3<f32>(0.0))));
}
