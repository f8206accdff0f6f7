// requires: sf_reflect_box_exit, sf_reflect_finite
// Parallax-corrected cube map (Lagarde and Zanuttini 2012): the ray's exit from the box
// proxy, looked up from the reference point; r (code 3) where x is outside the box.
fn sf_reflect_box(x: vec3<f32>, r: vec3<f32>, low: vec3<f32>, high: vec3<f32>) -> vec4<f32> {
    let d = sf_reflect_box_exit(x, r, low, high);
    if (d < 0.0 || !sf_reflect_finite(d)) {
        return vec4<f32>(r, 3.0);
    }
    let p = x + r * d;
    return select(vec4<f32>(p, 0.0), vec4<f32>(r, 0.0), length(p) < 1e-9);
}
