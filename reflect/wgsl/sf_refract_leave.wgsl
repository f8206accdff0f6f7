// The ray t inside a glass of relative index eta meets its surface of outward unit
// normal n: vec4(the direction out by Snell's law, the cosine outside), or past the
// critical angle vec4(the mirror direction inside, -1.0).
fn sf_refract_leave(t: vec3<f32>, n: vec3<f32>, eta: f32) -> vec4<f32> {
    let c = clamp(dot(n, t), 0.0, 1.0);
    let k = 1.0 - eta * eta * (1.0 - c * c);
    if (k <= 0.0) {
        return vec4<f32>(t - 2.0 * c * n, -1.0);
    }
    let root = sqrt(k);
    return vec4<f32>(normalize(eta * t + (root - eta * c) * n), root);
}
