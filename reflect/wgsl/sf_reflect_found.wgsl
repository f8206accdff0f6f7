// requires: sf_reflect_finite
// The lookup direction of a search that settled on ray parameter d: x + r d, or the
// classical direction r (fallback code 1) where the search read an unusable distance
// or d is not finite. Returns vec4(direction, code).
fn sf_reflect_found(x: vec3<f32>, r: vec3<f32>, d: f32, ok: bool) -> vec4<f32> {
    let good = ok && sf_reflect_finite(d);
    let p = x + r * select(0.0, d, good);
    if (!good) {
        return vec4<f32>(r, 1.0);
    }
    if (length(p) < 1e-9) {
        return vec4<f32>(r, 0.0);
    }
    return vec4<f32>(p, 0.0);
}
